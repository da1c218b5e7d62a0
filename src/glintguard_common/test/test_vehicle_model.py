"""The autopilot response model: its limits as invariants, its delay, the analytic steady state, the envelope
it implies; and the calibrated models against the SITL recordings they must predict."""

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from glintguard_common.state import FlightEnvelope
from glintguard_common.vehicle_model import CALIBRATED, ModelVehicle, ResponseModel, matched_envelope, replay

DATA = Path(__file__).resolve().parents[2] / "glintguard_sim" / "glintguard_sim" / "data" / "sitl"


def _fly(model: ResponseModel, target_v, seconds: float, accel=(0.0, 0.0, 0.0)):
    """A target moving at ``target_v`` from the origin, sent at 20 Hz; the vehicle's (t, p, v, a) at 50 Hz."""
    veh = ModelVehicle(model, 0.0, (0.0, 0.0, 0.0))
    tv = np.asarray(target_v, float)
    out = []
    for k in range(int(seconds * 50)):
        t = k * 0.02
        if k % 2 == 0:
            veh.command(t, tv * t, tv, accel)
        veh.advance(t + 0.02)
        out.append((veh.t, veh.position, veh.velocity, np.array(veh.a)))
    return out


def test_a_constant_velocity_target_is_followed_one_delay_behind():
    # proportional loops with feed-forward: no steady-state error of a ramp target but the pure delay
    model = ResponseModel(delay_s=0.1, k_pos=0.8, k_vel=1.5, max_accel_xy=4.0, max_jerk=30.0)
    trace = _fly(model, (6.0, 2.0, 0.5), 40.0)
    t, p, v, _ = trace[-1]
    np.testing.assert_allclose(v, [6.0, 2.0, 0.5], atol=1e-3)
    np.testing.assert_allclose(p, np.array([6.0, 2.0, 0.5]) * (t - 0.1), atol=1e-2)


def test_nothing_moves_before_the_delay():
    model = ResponseModel(delay_s=0.3)
    trace = _fly(model, (5.0, 0.0, 0.0), 1.0)
    before = [p for t, p, _, _ in trace if t <= 0.3 + 1e-9]
    after = [p for t, p, _, _ in trace if t >= 0.4]
    assert all(np.all(p == 0.0) for p in before) and np.linalg.norm(after[0]) > 0.0


@settings(max_examples=25)
@given(st.floats(2.0, 15.0), st.floats(1.0, 6.0), st.floats(2.0, 40.0), st.floats(-3.0, 3.0))
@example(8.0, 5.0, 2.0, 1.0)  # low jerk: the velocity loop limit-cycled before its sqrt-controller bound
@example(5.0, 6.0, 2.0, 1.0)
def test_speed_acceleration_jerk_and_climb_limits_hold(v_max, a_max, j_max, vz):
    model = ResponseModel(max_speed_xy=v_max, max_accel_xy=a_max, max_jerk=j_max, max_climb=2.0, max_descent=1.0)
    trace = _fly(model, (20.0, 5.0, vz), 10.0, accel=(3.0, 0.0, 0.0))
    v = np.array([tr[2] for tr in trace])
    a = np.array([tr[3] for tr in trace])
    speed = np.hypot(v[:, 0], v[:, 1])
    # the command is clipped; the jerk-limited acceleration can only ramp down, adding at most a²/(2j)
    assert np.all(speed <= v_max + a_max ** 2 / (2 * j_max) + 0.05) and speed[-50:].max() <= v_max + 0.05
    assert np.all(np.hypot(a[:, 0], a[:, 1]) <= a_max + 1e-9)
    assert np.all(np.linalg.norm(np.diff(a, axis=0), axis=1) <= j_max * 0.02 + 1e-9)
    over_z = model.max_accel_z ** 2 / (2 * j_max) + 0.05
    assert np.all(v[:, 2] <= 2.0 + over_z) and np.all(v[:, 2] >= -1.0 - over_z)
    assert v[-50:, 2].min() >= -1.0 - 0.05 and v[-50:, 2].max() <= 2.0 + 0.05


@settings(max_examples=50)
@given(st.floats(3.0, 20.0), st.floats(0.5, 12.0), st.floats(0.5, 3.0), st.floats(0.5, 5.0))
def test_the_matched_envelope_never_loosens_and_is_idempotent(v_top, a_top, climb, descent):
    model = ResponseModel(max_speed_xy=v_top, max_accel_xy=a_top, max_climb=climb, max_descent=descent)
    env = FlightEnvelope()
    m = matched_envelope(env, model)
    assert m == matched_envelope(m, model)
    assert m.cruise_speed <= env.cruise_speed and m.max_speed <= env.max_speed
    assert m.max_acceleration <= env.max_acceleration and m.max_turn_rate <= env.max_turn_rate
    # the vehicle can follow it: headroom above cruise, a turn's centripetal acceleration within its limit
    assert m.cruise_speed <= 0.8 * v_top + 1e-9
    assert m.max_turn_rate * m.cruise_speed <= 0.8 * a_top + 1e-9
    assert m.cruise_speed * math.tan(-m.min_flight_path_angle) <= 0.8 * descent + 1e-9


@pytest.mark.parametrize("autopilot, rms_limit_m", [("ardupilot", 1.0), ("px4", 1.5)])
def test_the_calibrated_models_predict_their_sitl_recordings(autopilot, rms_limit_m):
    """The SITL's own positions (glintguard calibrate, the manoeuvre schedule at the matched envelope)
    against the model driven by the same recorded target stream."""
    folder = DATA / autopilot
    targets = np.loadtxt(folder / "targets.csv", delimiter=",", skiprows=1)
    tel = np.loadtxt(folder / "telemetry.csv", delimiter=",", skiprows=1)
    err = np.linalg.norm(replay(CALIBRATED[autopilot], targets, tel[:, 0], tel[0, 2:5], tel[0, 5:8]) - tel[:, 2:5],
                         axis=1)
    assert np.sqrt(np.mean(err ** 2)) < rms_limit_m


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_an_ideal_vehicle_model_predicts_them_worse(autopilot):
    # the calibration carries information: the old point-mass limits (no delay, stiff loops) miss by more
    folder = DATA / autopilot
    targets = np.loadtxt(folder / "targets.csv", delimiter=",", skiprows=1)
    tel = np.loadtxt(folder / "telemetry.csv", delimiter=",", skiprows=1)

    def rms(model):
        pred = replay(model, targets, tel[:, 0], tel[0, 2:5], tel[0, 5:8])
        return float(np.sqrt(np.mean(np.sum((pred - tel[:, 2:5]) ** 2, axis=1))))

    ideal = ResponseModel(delay_s=0.0, k_pos=1.0, k_vel=20.0, max_speed_xy=12.0, max_accel_xy=4.0, max_jerk=100.0)
    assert rms(CALIBRATED[autopilot]) < 0.8 * rms(ideal)
