"""The altitude guidance: eq. 3-23 convergence (Lyapunov), envelope, hysteresis, bad input."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dfaa_altitude.core import DfaaCore
from dfaa_altitude.guidance import AltitudeGuidance, DfaaConfig
from glintguard_common.camera import PAPER_CAMERA, SEQUOIA
from glintguard_common.river import River
from glintguard_common.state import AltitudeCommand, UAVState
from glintguard_common.superellipsoid import ObstacleArrays


@given(h0=st.floats(40.0, 120.0), target=st.floats(40.0, 120.0))
def test_closed_loop_converges_monotonically_with_v_non_increasing(h0, target):
    # Section 3.6: V = (h² − H²)², dV/dt = −2 k_h h² (h² − H²)² · 2 ≤ 0; here in discrete time at ΔT
    cmd = AltitudeCommand(0.0, target, True)
    h, dt = h0, 0.1
    v_prev = (h * h - target * target) ** 2
    for _ in range(600):
        h_next = h + dt * float(cmd.vertical_speed(h))
        assert min(h, target) - 1e-9 <= h_next <= max(h, target) + 1e-9  # no overshoot
        v = (h_next * h_next - target * target) ** 2
        assert v <= v_prev + 1e-9
        h, v_prev = h_next, v
    assert h == pytest.approx(target, abs=0.05)


def test_vertical_term_sign_and_saturation():
    cmd = AltitudeCommand(0.0, 55.0, True, max_rate=3.0)
    assert cmd.vertical_speed(100.0) == pytest.approx(-3.0)  # far above: saturated descent
    assert cmd.vertical_speed(40.0) > 0  # below: climb
    assert cmd.vertical_speed(55.0) == 0.0
    assert cmd.vertical_speed(56.0) == pytest.approx(-2e-4 * 56.0 * (56.0**2 - 55.0**2))  # eq. 3-23 unsaturated


def test_target_fits_the_channel_within_the_envelope():
    g = AltitudeGuidance(PAPER_CAMERA)  # swath = 1.2 h
    assert g.fit_altitude(60.0) == pytest.approx(50.0)
    assert g.fit_altitude(10.0) == 40.0  # h_min
    assert g.fit_altitude(500.0) == 100.0  # never above the survey altitude
    cmd = g.update(0.0, 60.0, 100.0)
    assert not cmd.active  # 60 m ≥ τ = 30 m
    cmd = g.update(0.1, 27.0, 100.0)
    assert cmd.active and cmd.target_altitude == pytest.approx(40.0)
    assert cmd.gsd_m == pytest.approx(PAPER_CAMERA.gsd_m(40.0))
    assert AltitudeGuidance(SEQUOIA).update(0.0, 29.0, 100.0).gsd_m == pytest.approx(0.09375 * 0.4)


def test_no_chatter_around_the_threshold_and_release_after_the_delay():
    g = AltitudeGuidance(PAPER_CAMERA, DfaaConfig(threshold_m=30.0, hysteresis_m=6.0, release_delay_s=2.0))
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 60.0, 0.1)
    widths = 30.0 + rng.uniform(-3.0, 3.0, len(t))  # noise around τ, never above τ + hysteresis
    cmds = [g.update(ti, wi, 100.0) for ti, wi in zip(t, widths, strict=True)]
    active = np.array([c.active for c in cmds])
    assert np.count_nonzero(np.diff(active.astype(int))) == 1  # switched on once, never off
    targets = np.array([c.target_altitude for c in cmds])
    assert np.all(np.diff(targets[active]) <= 0)  # while active the target only moves down
    # channel opens: released only after the delay above τ + hysteresis
    out = [g.update(60.0 + k * 0.1, 45.0, 40.0) for k in range(25)]
    assert out[15].active and not out[-1].active and out[-1].target_altitude == 100.0


def test_unsafe_flight_and_undefined_width_hold_the_target():
    g = AltitudeGuidance(PAPER_CAMERA)
    assert not g.update(0.0, 20.0, 100.0, safe=False).active  # no descent while the planner is in fallback
    assert g.update(0.1, 20.0, 100.0).active
    held = g.update(0.2, math.nan, 80.0)  # off the river: hold
    assert held.active and held.target_altitude == 40.0
    for bad in (math.nan, -5.0, 0.0):
        with pytest.raises(ValueError):
            g.update(0.3, 20.0, bad)
    with pytest.raises(ValueError):
        DfaaConfig(min_altitude_m=130.0)


def test_core_holds_on_bad_state_and_never_raises():
    river = River(np.array([[0.0, 0.0], [500.0, 0.0]]), np.array([10.0, 10.0]))  # a 20 m wide river
    core = DfaaCore(river, PAPER_CAMERA)
    assert core.tick(0.0) is None  # nothing known yet
    core.on_obstacles(ObstacleArrays.from_obstacles([]), 0.0)
    core.on_state(UAVState(0.0, np.array([50.0, 0.0, 100.0])))
    cmd = core.tick(0.0)
    assert cmd.active and cmd.effective_width_m == pytest.approx(20.0, abs=2.0)
    core.on_state(UAVState(0.1, np.array([50.0, 0.0, -3.0])))  # below the water: hold
    assert core.tick(0.1).target_altitude == cmd.target_altitude
    core.on_state(UAVState(0.2, np.array([50.0, 50.0, 80.0])))  # off the river: W_eff undefined, hold
    held = core.tick(0.2)
    assert math.isnan(held.effective_width_m) and held.active
