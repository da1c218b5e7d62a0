"""The tracking-error budget on flights whose error, speed and turn rate are known by construction."""

import numpy as np
import pytest

from glintguard_sim.live import tracking_budget as tb
from glintguard_sim.live.calibrate import save


def circle(speed: float, radius: float, lag_m: float, duration: float = 40.0):
    """Targets at 20 Hz on a circle flown at ``speed`` (turn rate speed/radius), and telemetry at 10 Hz
    a fixed ``lag_m`` behind them along the circle (targets.csv / telemetry.csv columns). The vehicle
    reports no speed for the first 3 s (still accelerating), and the last 2 s of targets hold still."""
    omega = speed / radius
    t = np.arange(0.0, duration, 0.05)
    ang = omega * t
    targets = np.zeros((len(t), 10))
    targets[:, 0] = t
    targets[:, 1:3] = radius * np.column_stack((np.sin(ang), 1 - np.cos(ang)))
    targets[:, 4:6] = speed * np.column_stack((np.cos(ang), np.sin(ang)))
    ts = t[:-1:2] + 1e-9  # just after every other target: the latest target is the vehicle's own instant
    back = omega * ts - lag_m / radius
    tel = np.zeros((len(ts), 8))
    tel[:, 0] = ts
    tel[:, 2:4] = radius * np.column_stack((np.sin(back), 1 - np.cos(back)))
    tel[:, 5:7] = np.where(ts[:, None] >= 3.0, speed * np.column_stack((np.cos(back), np.sin(back))), 0.0)
    targets[t >= duration - 2.0, 4:7] = 0.0
    return targets, tel, omega


@pytest.mark.parametrize("speed, radius, lag", [(6.0, 30.0, 2.0), (8.5, 17.0, 4.7), (3.0, 1e6, 1.0)])
def test_a_vehicle_a_fixed_arc_behind_has_that_chord_as_its_error(speed, radius, lag):
    """The chord of the lag's arc θ = lag/r, at θ/2 to the target's velocity: across it, chord·sin(θ/2)."""
    targets, tel, omega = circle(speed, radius, lag)
    s = tb.samples(targets, tel)
    chord = 2 * radius * np.sin(lag / (2 * radius))
    assert np.allclose(s.cross, chord * np.sin(lag / (2 * radius)), atol=1e-6)
    last_moving = targets[np.flatnonzero(targets[:, 4])[-1], 0]
    assert len(s.error) == np.sum((tel[:, 0] >= 3.0) & (tel[:, 0] <= last_moving))  # the survey at speed
    assert np.allclose(s.error, chord, atol=1e-6)
    assert np.allclose(s.speed, speed) and np.allclose(s.turn_rate, omega, rtol=1e-3)


def test_the_budget_bins_by_speed_and_turn_rate_and_the_margin_adds_the_quantile():
    slow = tb.samples(*circle(2.0, 40.0, 0.5)[:2])  # 0.05 rad/s
    fast = tb.samples(*circle(8.0, 16.0, 3.0)[:2])  # 0.5 rad/s
    s = tb.Samples.concat([slow, fast])
    rows = {(r["speed_bin"], r["turn_bin"]): r for r in tb.table("x", s)}
    assert set(rows) == {("0–3", "0–0.1"), ("6–9", "≥ 0.3"), ("all", "all")}
    assert rows[("0–3", "0–0.1")]["samples"] == len(slow.error)
    chord, half_angle = 2 * 16 * np.sin(3 / 32), 3 / 32
    assert rows[("6–9", "≥ 0.3")]["max_m"] == pytest.approx(chord, abs=0.01)
    m = tb.margins(s, clearance_m=4.0, quantile=0.99)
    assert m["safety_margin_m"] == pytest.approx(4.0 + m["cross_track_m"])
    assert m["replan_distance_m"] == m["cross_track_m"]
    assert m["error_m"] == pytest.approx(chord, abs=0.01)  # half the samples: the fast flight's
    assert m["cross_track_m"] == pytest.approx(chord * np.sin(half_angle), abs=0.01)


def test_campaign_folders_are_grouped_by_autopilot_and_condition_with_the_model_beside(tmp_path):
    for name, lag in (("dense_ardupilot_calm_1", 1.0), ("physical_ardupilot_calm_4", 2.0), ("dense_px4_calm_1", 3.0)):
        (tmp_path / name).mkdir()
        targets, tel, _ = circle(6.0, 30.0, lag)
        save(tmp_path / name, list(targets), list(tel))
    result = tb.run(sorted(tmp_path.iterdir()), tmp_path / "out", clearance_m=4.0, quantile=0.5)
    assert set(result) == {"ardupilot calm", "px4 calm", "ardupilot model", "px4 model"}
    assert result["px4 calm"]["error_m"] == pytest.approx(2 * 30 * np.sin(3.0 / 60), abs=0.01)
    assert result["ardupilot calm"]["error_m"] < result["px4 calm"]["error_m"]
    assert (tmp_path / "out" / "budget.md").read_text().count("\n") > 4
