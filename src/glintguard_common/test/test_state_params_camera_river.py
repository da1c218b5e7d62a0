"""Envelope, state validation, parameter files, camera geometry and river projection."""

import os
import signal
import time

import numpy as np
import pytest

from glintguard_common import node_params
from glintguard_common.camera import PAPER_CAMERA, SEQUOIA, Camera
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


def test_footprint_polygon_nadir_and_tilted_against_hand_calculation():
    pos = np.array([10.0, 20.0, 100.0])
    nadir = PAPER_CAMERA.footprint_polygon(pos, np.pi / 2)  # heading north: the long side runs east-west
    np.testing.assert_allclose(np.ptp(nadir, axis=0), [120.0, 90.0], atol=1e-9)
    np.testing.assert_allclose(nadir.mean(axis=0), pos[:2], atol=1e-9)
    tilt = 0.3
    poly = PAPER_CAMERA.footprint_polygon(np.array([0.0, 0.0, 100.0]), 0.0, tilt)
    half_v = np.arctan(3.6 / 8.0)  # half the vertical FoV: atan(sensor height / 2f)
    assert poly[:, 0].max() == pytest.approx(100.0 * np.tan(tilt + half_v))
    assert poly[:, 0].min() == pytest.approx(100.0 * np.tan(tilt - half_v))
    # the far edge is wider than the near one: slant range / cos of the ray's elevation
    far = poly[poly[:, 0] > 50.0, 1]
    assert np.ptp(far) == pytest.approx(2 * 100.0 * 0.6 / (np.cos(tilt) - 0.45 * np.sin(tilt)))
    with pytest.raises(ValueError, match="horizon"):
        PAPER_CAMERA.footprint_polygon(np.array([0.0, 0.0, 100.0]), 0.0, 1.3)
    with pytest.raises(ValueError, match="height"):
        PAPER_CAMERA.footprint_polygon(np.array([0.0, 0.0, np.nan]), 0.0)


def test_camera_from_field_of_view_and_bad_geometry():
    cam = Camera.from_fov("fov", 1280, 960, 2 * np.arctan(0.6), 2 * np.arctan(0.45), 4.0)
    assert cam.gsd_m(100.0) == pytest.approx(SEQUOIA.gsd_m(100.0))
    np.testing.assert_allclose(cam.fov_rad, SEQUOIA.fov_rad)
    with pytest.raises(ValueError):
        Camera.from_fov("zero", 1280, 960, 0.0, 0.5, 4.0)
    with pytest.raises(ValueError):
        Camera("bad", 1280, 960, 0.0, 3.6, 4.0)


def test_river_projection_on_straight_and_bent_river():
    river = River(np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]]), np.array([20.0, 20.0, 30.0]))
    proj = river.project(np.array([[50.0, 7.0], [50.0, -3.0], [110.0, 50.0]]))
    np.testing.assert_allclose(proj.s, [50.0, 50.0, 150.0])
    np.testing.assert_allclose(proj.lateral, [7.0, -3.0, -10.0])
    np.testing.assert_allclose(river.contains(np.array([[50.0, 19.0], [50.0, 21.0]])), [True, False])
    with pytest.raises(ValueError):
        River(np.array([[0.0, 0.0], [0.0, 0.0]]), np.array([1.0, 1.0]))


def test_one_point_projects_exactly_as_in_a_batch():
    """River.project takes a scalar path for one point on a long river (a vehicle's position); it must
    give the same bits as the vectorised path, searched by the k-d tree or from a segment hint, on a
    meandering river with points on vertices, on bisectors of bends and off the water."""
    x = np.arange(0.0, 600.0, 2.0)  # 300 vertices: beyond the whole-polyline search
    river = River(np.stack((x, 30.0 * np.sin(x / 40.0)), axis=1), np.full(len(x), 40.0))
    rng = np.random.default_rng(3)
    points = np.vstack((np.column_stack((rng.uniform(-20, 620, 300), rng.uniform(-90, 90, 300))),
                        river.centerline[::7], river.banks()[0][::11]))
    batch = river.project(points)
    hinted = river.project(points + 0.4, near=batch.segment)
    for i, p in enumerate(points):
        for one, many in ((river.project(p), batch), (river.project(p + 0.4, near=batch.segment[i]), hinted)):
            for name in ("s", "lateral", "tangent", "half_width", "segment"):
                assert np.array_equal(getattr(one, name), getattr(many, name)[i]), (i, name)
    assert river.project(points[0]).s.shape == () and river.project(points[:1]).tangent.shape == (1, 2)


def test_the_sigint_flag_records_the_signal_and_raises_nothing():
    """A real SIGINT to this process: no KeyboardInterrupt (rclpy's handler ends the spin), the
    flag set. Python runs the handler between bytecodes of the main thread, within the sleeps."""
    previous = signal.getsignal(signal.SIGINT)
    try:
        flag = node_params.SigintFlag.install()
        assert not flag.received
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(1000):
            if flag.received:
                break
            time.sleep(0.001)
        assert flag.received
    finally:
        signal.signal(signal.SIGINT, previous)
