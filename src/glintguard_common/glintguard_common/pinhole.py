"""A pinhole camera on the UAV, as sensor_msgs/CameraInfo describes it: pixels ⇄ the water plane.

Intrinsics: K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] with OpenCV's pixel convention (the centre of
pixel (0, 0) is at (0, 0)), and the ``plumb_bob`` distortion D = (k1, k2, p1, p2, k3) of
normalised coordinates (Brown–Conrady). The optical frame is REP-103's ``*_optical``: z along the
optical axis, x to the image's right, y down the image. Mount: the camera looks down, the top of
the image toward the heading, pitched forward from nadir by ``tilt`` (the footprint of
``Camera.footprint_polygon``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glintguard_common.camera import Camera


@dataclass(frozen=True)
class Pinhole:
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple[float, ...] = ()  # plumb_bob (k1, k2, p1, p2, k3); shorter = trailing zeros

    def __post_init__(self) -> None:
        if self.width < 1 or self.height < 1:
            raise ValueError(f"image size must be positive, got {self.width} x {self.height}")
        if not all(np.isfinite(v) for v in (self.fx, self.fy, self.cx, self.cy)) or self.fx <= 0 or self.fy <= 0:
            raise ValueError("fx, fy must be positive and cx, cy finite")
        if len(self.distortion) > 5 or not np.all(np.isfinite(self.distortion)):
            raise ValueError("plumb_bob distortion has at most 5 finite coefficients")

    @classmethod
    def from_camera(cls, camera: Camera, downsample: int = 1) -> Pinhole:
        """The ideal (undistorted) pinhole of a frame camera, its image binned by ``downsample``."""
        if downsample < 1 or camera.width_px % downsample or camera.height_px % downsample:
            raise ValueError(f"downsample {downsample} must divide {camera.width_px} x {camera.height_px}")
        w, h = camera.width_px // downsample, camera.height_px // downsample
        pitch_x, pitch_y = camera.sensor_width_mm / w, camera.sensor_height_mm / h
        return cls(w, h, camera.focal_length_mm / pitch_x, camera.focal_length_mm / pitch_y, (w - 1) / 2.0,
                   (h - 1) / 2.0)

    @property
    def k(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def _coefficients(self) -> np.ndarray:
        return np.pad(np.asarray(self.distortion, dtype=float), (0, 5 - len(self.distortion)))

    def distort(self, xn: np.ndarray, yn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normalised ideal → normalised distorted coordinates (plumb_bob)."""
        k1, k2, p1, p2, k3 = self._coefficients()
        r2 = xn * xn + yn * yn
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        return (xn * radial + 2 * p1 * xn * yn + p2 * (r2 + 2 * xn * xn),
                yn * radial + p1 * (r2 + 2 * yn * yn) + 2 * p2 * xn * yn)

    def undistort(self, xd: np.ndarray, yd: np.ndarray, iterations: int = 20) -> tuple[np.ndarray, np.ndarray]:
        """The inverse of ``distort`` by fixed-point iteration (OpenCV's undistortPoints method)."""
        if not np.any(self._coefficients()):
            return xd, yd
        xn, yn = xd, yd
        for _ in range(iterations):
            dx, dy = self.distort(xn, yn)
            xn, yn = xn + (xd - dx), yn + (yd - dy)
        return xn, yn

    def pixel_rays(self) -> np.ndarray:
        """(height, width, 3) each pixel centre's ray in the optical frame, z = 1."""
        u, v = np.meshgrid(np.arange(self.width, dtype=float), np.arange(self.height, dtype=float))
        xn, yn = self.undistort((u - self.cx) / self.fx, (v - self.cy) / self.fy)
        return np.stack((xn, yn, np.ones_like(xn)), axis=-1)

    def project(self, points_cam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(..., 3) points in the optical frame → (..., 2) pixel coordinates and in front (z > 0)."""
        z = points_cam[..., 2]
        front = z > 1e-9
        zs = np.where(front, z, 1.0)
        xd, yd = self.distort(points_cam[..., 0] / zs, points_cam[..., 1] / zs)
        return np.stack((self.fx * xd + self.cx, self.fy * yd + self.cy), axis=-1), front


def mount_rotation(yaw: float, tilt_rad: float = 0.0) -> np.ndarray:
    """R (3, 3): optical-frame vectors → ENU (columns: the optical x, y, z axes in ENU)."""
    heading = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    left = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    down = np.array([0.0, 0.0, -1.0])
    c, s = np.cos(tilt_rad), np.sin(tilt_rad)
    return np.column_stack((-left, s * down - c * heading, c * down + s * heading))


def water_points(rays_cam: np.ndarray, position: np.ndarray, yaw: float,
                 tilt_rad: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Where optical-frame rays (..., 3) from the camera at ``position`` (z: height above the water)
    meet the water plane: (..., 2) ENU points and whether the ray goes down to it at all."""
    rays = rays_cam @ mount_rotation(yaw, tilt_rad).T
    down = rays[..., 2] < -1e-9
    scale = np.where(down, float(position[2]) / np.where(down, -rays[..., 2], 1.0), 0.0)
    return np.asarray(position[:2], dtype=float) + scale[..., None] * rays[..., :2], down


def cos4_falloff(rays_cam: np.ndarray) -> np.ndarray:
    """Natural vignetting of each pixel: cos⁴ of its ray's angle to the optical axis."""
    return (rays_cam[..., 2] / np.linalg.norm(rays_cam, axis=-1)) ** 4
