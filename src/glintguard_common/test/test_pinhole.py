"""The pinhole camera over the water plane against hand calculations and the footprint polygon."""

import numpy as np
import pytest

from glintguard_common.camera import PAPER_CAMERA
from glintguard_common.pinhole import Pinhole, cos4_falloff, mount_rotation, water_points


def _edges(cam: Pinhole) -> np.ndarray:
    """Rays through the image's four outer corners (pixel edges), in footprint_polygon's order:
    rear-right, front-right, front-left, rear-left."""
    u = np.array([cam.width - 0.5, cam.width - 0.5, -0.5, -0.5])
    v = np.array([cam.height - 0.5, -0.5, -0.5, cam.height - 0.5])
    return np.column_stack(((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones(4)))


def test_the_paper_camera_binned_by_4_has_a_60_cm_pixel_at_100_m():
    cam = Pinhole.from_camera(PAPER_CAMERA, 4)
    assert (cam.width, cam.height) == (200, 150)
    xy, down = water_points(cam.pixel_rays(), np.array([0.0, 0.0, 100.0]), 0.0)
    assert down.all()
    # 6 µm · 4 behind f = 4 mm at 100 m: 0.6 m; the image's top row lies ahead (+x), its right side right (−y)
    np.testing.assert_allclose(np.diff(xy[75, :, 1]), -0.6, atol=1e-9)
    np.testing.assert_allclose(np.diff(xy[:, 100, 0]), -0.6, atol=1e-9)


@pytest.mark.parametrize("yaw, tilt", [(0.0, 0.0), (np.pi / 2, 0.0), (0.7, 0.3), (-2.0, 0.5)])
def test_the_image_corners_land_on_the_footprint_polygon(yaw, tilt):
    cam = Pinhole.from_camera(PAPER_CAMERA)
    pos = np.array([12.0, -40.0, 80.0])
    corners, down = water_points(_edges(cam), pos, yaw, tilt)
    assert down.all()
    np.testing.assert_allclose(corners, PAPER_CAMERA.footprint_polygon(pos, yaw, tilt), atol=1e-9)


def test_the_mount_is_a_rotation_looking_down_with_the_image_top_ahead():
    r = mount_rotation(0.4, 0.2)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    heading = np.array([np.cos(0.4), np.sin(0.4), 0.0])
    assert r[:, 2] @ np.array([0, 0, -1.0]) == pytest.approx(np.cos(0.2))  # the optical axis, tilted by 0.2
    assert r[:, 1] @ heading < 0  # image y (down the image) points backward


def test_projecting_water_points_gives_back_their_pixels_with_distortion():
    cam = Pinhole(64, 48, 50.0, 52.0, 31.2, 24.1, (-0.2, 0.05, 0.001, -0.002, 0.01))
    rays = cam.pixel_rays()
    pos, yaw, tilt = np.array([5.0, 6.0, 60.0]), 1.1, 0.25
    xy, _ = water_points(rays, pos, yaw, tilt)
    world = np.concatenate((xy, np.zeros(xy.shape[:-1] + (1,))), axis=-1) - pos
    pixels, front = cam.project(world @ mount_rotation(yaw, tilt))
    assert front.all()
    u, v = np.meshgrid(np.arange(64.0), np.arange(48.0))
    np.testing.assert_allclose(pixels, np.stack((u, v), axis=-1), atol=1e-6)


def test_radial_distortion_is_brown_conrady_and_undistort_inverts_it():
    cam = Pinhole(10, 10, 5.0, 5.0, 4.5, 4.5, (-0.1,))
    xd, yd = cam.distort(np.array([0.3]), np.array([0.4]))  # r = 0.5: scale 1 − 0.1 · 0.25
    np.testing.assert_allclose((xd, yd), ([0.3 * 0.975], [0.4 * 0.975]))
    xn, yn = cam.undistort(xd, yd)
    np.testing.assert_allclose((xn, yn), ([0.3], [0.4]), atol=1e-10)


def test_vignetting_is_cos4_of_the_off_axis_angle():
    rays = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]])
    np.testing.assert_allclose(cos4_falloff(rays), [1.0, 0.25])


@pytest.mark.parametrize("kw", [dict(width=0), dict(fx=-1.0), dict(cy=np.nan), dict(distortion=(0.0,) * 6)])
def test_bad_intrinsics_are_refused(kw):
    args = dict(width=10, height=10, fx=5.0, fy=5.0, cx=4.5, cy=4.5) | kw
    with pytest.raises(ValueError):
        Pinhole(**args)
    with pytest.raises(ValueError):
        Pinhole.from_camera(PAPER_CAMERA, 3)  # 800 × 600 is not divisible by 3 along 800
