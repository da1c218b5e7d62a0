"""Envelope, state validation, parameter files, camera geometry and river projection."""

import numpy as np
import pytest

from glintguard_common.camera import PAPER_CAMERA, SEQUOIA
from glintguard_common.params import from_params, load_node_params, to_params
from glintguard_common.river import River
from glintguard_common.state import FlightEnvelope, Setpoint, UAVState, wrap_angle


def test_envelope_defaults_are_table_1():
    env = FlightEnvelope()
    assert (env.dt, env.cruise_speed, env.max_turn_rate) == (0.1, 10.0, 0.5)
    assert (env.min_altitude, env.max_altitude) == (40.0, 120.0)


@pytest.mark.parametrize("kw", [dict(cruise_speed=-1), dict(max_turn_rate=0), dict(min_altitude=130),
                                dict(max_flight_path_angle=np.nan), dict(cruise_speed=20)])
def test_envelope_rejects_bad_values(kw):
    with pytest.raises(ValueError):
        FlightEnvelope(**kw)


def test_clamp_velocity_limits_speed_and_climb():
    env = FlightEnvelope()
    v = env.clamp_velocity(np.array([0.0, 30.0, 30.0]))
    assert np.linalg.norm(v) == pytest.approx(env.max_speed)
    assert np.arctan2(v[2], np.hypot(v[0], v[1])) == pytest.approx(env.max_flight_path_angle)


@pytest.mark.parametrize("bad", [[np.nan, 0, 0], [0, np.inf, 0], [1, 2]])
def test_state_and_setpoint_reject_non_finite(bad):
    with pytest.raises(ValueError):
        UAVState(0.0, bad)
    with pytest.raises(ValueError):
        Setpoint(0.0, bad, [0, 0, 0], 0.0)


def test_wrap_angle():
    np.testing.assert_allclose(wrap_angle(np.array([3 * np.pi, -3 * np.pi / 2, 0.1])), [np.pi, np.pi / 2, 0.1])


def test_params_round_trip_and_errors(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("/uav1/planner:\n  ros__parameters:\n    cruise_speed: 8\n    max_altitude: 110.0\n")
    params = load_node_params(f, "planner")
    env = from_params(FlightEnvelope, params)
    assert env.cruise_speed == 8.0 and env.max_altitude == 110.0
    assert from_params(FlightEnvelope, to_params(env)) == env
    with pytest.raises(ValueError, match="unknown"):
        from_params(FlightEnvelope, {"cruise_sped": 8.0})
    with pytest.raises(ValueError, match="number"):
        from_params(FlightEnvelope, {"cruise_speed": "fast"})


def test_camera_presets_against_hand_calculation():
    # paper: 6 µm pixels behind f = 4 mm → 0.15 m at 100 m; footprint 4.8 mm·100/4 × 3.6 mm·100/4
    assert PAPER_CAMERA.gsd_m(100.0) == pytest.approx(0.15)
    assert SEQUOIA.gsd_m(100.0) == pytest.approx(0.09375)
    swath, length = PAPER_CAMERA.footprint_size_m(100.0)
    assert (swath, length) == pytest.approx((120.0, 90.0))
    cells, area = PAPER_CAMERA.footprint_grid(np.array([[0.0, 0.0, 100.0]]), np.array([0.0]))
    assert area[0] * cells.shape[1] == pytest.approx(120.0 * 90.0)
    # heading east: the long side runs north-south
    assert np.ptp(cells[0, :, 1]) > np.ptp(cells[0, :, 0])


def test_river_projection_on_straight_and_bent_river():
    river = River(np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]]), np.array([20.0, 20.0, 30.0]))
    proj = river.project(np.array([[50.0, 7.0], [50.0, -3.0], [110.0, 50.0]]))
    np.testing.assert_allclose(proj.s, [50.0, 50.0, 150.0])
    np.testing.assert_allclose(proj.lateral, [7.0, -3.0, -10.0])
    np.testing.assert_allclose(river.contains(np.array([[50.0, 19.0], [50.0, 21.0]])), [True, False])
    with pytest.raises(ValueError):
        River(np.array([[0.0, 0.0], [0.0, 0.0]]), np.array([1.0, 1.0]))
