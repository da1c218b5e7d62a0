"""The simulated shadow camera's frames against independent geometry: the footprint rectangle, the
super-ellipsoid sections, the predictor's grid, and the rates of its optional defects."""

import numpy as np
import pytest

from glintguard_common.camera import PAPER_CAMERA
from glintguard_common.superellipsoid import SuperEllipsoid
from glintguard_sim.perception.shadow_camera import FREE, SHADOW, UNKNOWN, ShadowCamera, ShadowCameraConfig
from glintguard_sim.world.scenario import generate
from shadow_predictor.core import PredictorNodeConfig, build_predictor_core


def _cells(camera: ShadowCamera, frame: np.ndarray, value: int) -> np.ndarray:
    iy, ix = np.nonzero(frame == value)
    xs, ys = camera.grid.centres()
    return np.column_stack((xs[ix], ys[iy]))


def test_the_frame_is_the_footprint_on_the_predictors_grid(straight_scenario):
    scenario = straight_scenario()
    cam = ShadowCamera(scenario, ShadowCameraConfig(grid_cell_m=2.0))
    predictor = build_predictor_core(PredictorNodeConfig(grid_cell_m=2.0), scenario.river)
    assert cam.grid.same_grid(predictor.water)  # the predictor accepts the frames
    frame = cam.frame(0.0, np.array([300.0, 0.0, 100.0]), 0.0)
    seen = _cells(cam, frame, FREE)
    # nadir at 100 m: 120 m across track (y) × 90 m along it (x), centred under the UAV
    assert np.all(np.abs(seen[:, 0] - 300.0) <= 45.0) and np.all(np.abs(seen[:, 1]) <= 60.0)
    assert len(seen) * 4.0 == pytest.approx(120.0 * 90.0, rel=0.03)
    assert set(np.unique(frame)) == {UNKNOWN, FREE}  # no shadow in this river


def test_shadow_cells_are_the_true_sections_inside_the_footprint(straight_scenario):
    o = SuperEllipsoid(center=[320.0, 10.0, 50.0], semi_axes=[12.0, 8.0, 60.0], exponents=[1.0, 1.0, 1.0],
                       velocity=[2.0, 0.0, 0.0])
    cam = ShadowCamera(straight_scenario([o]), ShadowCameraConfig())
    for t in (0.0, 5.0):  # the column drifts 2 m/s east
        shadow = _cells(cam, cam.frame(t, np.array([300.0, 0.0, 100.0]), 0.0), SHADOW)
        centre = np.array([320.0 + 2.0 * t, 10.0])
        assert np.all(((shadow - centre) ** 2 / [144.0, 64.0]).sum(axis=1) <= 1.0)  # inside the ellipse
        assert len(shadow) * 4.0 == pytest.approx(np.pi * 12.0 * 8.0, rel=0.1)  # and all of it
    far = cam.frame(0.0, np.array([100.0, 0.0, 100.0]), 0.0)  # the shadow is out of view
    assert not np.any(far == SHADOW) and far[cam.grid.shape[0] // 2, -1] == UNKNOWN


def test_defects_come_at_their_configured_rates_and_are_seeded():
    scenario = generate("dense", 3)
    pose = np.array([*scenario.start[:2], 100.0])
    cam = ShadowCamera(scenario, ShadowCameraConfig(flip_probability=0.1, drop_probability=0.3, seed=7))
    clean = ShadowCamera(scenario, ShadowCameraConfig()).frame(0.0, pose, 0.0)
    frames = [cam.frame(0.0, pose, 0.0) for _ in range(200)]
    kept = [f for f in frames if f is not None]
    assert len(kept) / len(frames) == pytest.approx(0.7, abs=0.08)  # binomial: 3.1 σ
    seen = clean != UNKNOWN
    flipped = np.mean([np.mean(f[seen] != clean[seen]) for f in kept])
    assert flipped == pytest.approx(0.1, abs=0.01)
    assert all(np.array_equal(f != UNKNOWN, seen) for f in kept)  # defects never leave the footprint
    again = ShadowCamera(scenario, ShadowCameraConfig(flip_probability=0.1, drop_probability=0.3, seed=7))
    assert all((a is None and b is None) or np.array_equal(a, b)
               for a, b in zip(frames[:20], [again.frame(0.0, pose, 0.0) for _ in range(20)], strict=True))


def test_bad_poses_and_settings_are_errors(straight_scenario):
    cam = ShadowCamera(straight_scenario(), ShadowCameraConfig())
    with pytest.raises(ValueError):
        cam.frame(0.0, np.array([300.0, np.nan, 100.0]), 0.0)
    with pytest.raises(ValueError):
        cam.frame(0.0, np.array([300.0, 0.0, 0.0]), 0.0)  # on the water: no footprint
    for bad in ({"flip_probability": 1.5}, {"camera": "nope"}, {"clock_start": "later"}, {"rate_hz": 0.0}):
        with pytest.raises(ValueError):
            ShadowCameraConfig(**bad)
    assert PAPER_CAMERA.footprint_size_m(100.0) == pytest.approx((120.0, 90.0))


def test_the_mission_clock_starts_at_this_uavs_bridge_commanding_and_frames_need_a_recent_pose(straight_scenario):
    from glintguard_common.state import UAVState
    from glintguard_sim.perception.camera_runtime import CameraRuntime

    runtime = CameraRuntime(straight_scenario(), ShadowCameraConfig(pose_timeout_s=0.5), now=100.0,
                            namespace="/uav1")
    assert runtime.tick(100.0) is None  # no pose yet
    runtime.on_pose(UAVState(100.0, [300.0, 0.0, 100.0], [10.0, 0.0, 0.0], 0.0))
    assert runtime.mission_time(120.0) == 0.0  # the shadows wait at t = 0 for the engagement
    assert not runtime.on_bridge_status("/uav2/sim_bridge: MAVLink bridge", "commanding", 105.0)  # another UAV
    assert not runtime.on_bridge_status("/uav1/sim_bridge: MAVLink bridge", "takeoff", 106.0)
    assert runtime.on_bridge_status("/uav1/sim_bridge: MAVLink bridge", "commanding", 107.0)
    assert not runtime.on_bridge_status("/uav1/sim_bridge: MAVLink bridge", "commanding", 110.0)  # started once
    assert runtime.mission_time(117.5) == 10.5
    shot = runtime.tick(100.4)
    assert shot.image is None and (shot.mask == FREE).any()
    assert runtime.tick(100.6) is None  # the pose is older than pose_timeout_s
    runtime.on_pose(UAVState(101.0, [300.0, 0.0, -5.0], [10.0, 0.0, 0.0], 0.0))
    with pytest.raises(ValueError):  # below the water
        runtime.tick(101.0)


def test_a_startup_clock_starts_with_the_node(straight_scenario):
    from glintguard_sim.perception.camera_runtime import CameraRuntime

    runtime = CameraRuntime(straight_scenario(), ShadowCameraConfig(clock_start="startup"), now=50.0)
    assert runtime.mission_time(52.0) == 2.0
    assert not runtime.on_bridge_status("/sim_bridge: MAVLink bridge", "commanding", 51.0)


def test_an_image_camera_s_shot_is_a_frame_with_the_pinhole_it_was_taken_through(straight_scenario):
    from glintguard_common.state import UAVState
    from glintguard_sim.perception.camera_runtime import CameraRuntime

    runtime = CameraRuntime(straight_scenario(), ShadowCameraConfig(output="image", clock_start="startup"), now=0.0)
    runtime.on_pose(UAVState(0.0, [300.0, 0.0, 100.0], [10.0, 0.0, 0.0], 0.0))
    shot = runtime.tick(0.1)
    assert shot.mask is None and shot.pinhole is not None
    assert shot.image.shape[:2] == (shot.pinhole.height, shot.pinhole.width) and shot.image.shape[2] == 4
