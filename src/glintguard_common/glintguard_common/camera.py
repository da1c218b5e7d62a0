"""Frame-camera geometry: footprint on the water plane and ground sampling distance.

Nadir: GSD = pixel pitch · h / f; footprint = (sensor width · h / f) ×
(sensor height · h / f), its long side across the flight direction. A camera
tilted forward by t sees a trapezoid whose near and far edges lie
h·tan(t ∓ FoV_v/2) ahead (``footprint_polygon``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Camera:
    name: str
    width_px: int
    height_px: int
    sensor_width_mm: float
    sensor_height_mm: float
    focal_length_mm: float

    def __post_init__(self) -> None:
        vals = (self.width_px, self.height_px, self.sensor_width_mm, self.sensor_height_mm, self.focal_length_mm)
        if not all(np.isfinite(v) and v > 0 for v in vals):
            raise ValueError(f"camera {self.name}: every dimension must be positive and finite")

    @classmethod
    def from_fov(cls, name: str, width_px: int, height_px: int, hfov_rad: float, vfov_rad: float,
                 focal_length_mm: float) -> Camera:
        """From full fields of view and focal length (the sensor size follows)."""
        if not (0 < hfov_rad < np.pi and 0 < vfov_rad < np.pi):
            raise ValueError(f"camera {name}: fields of view must lie in (0, π), got {hfov_rad}, {vfov_rad}")
        return cls(name, width_px, height_px, 2 * focal_length_mm * np.tan(hfov_rad / 2),
                   2 * focal_length_mm * np.tan(vfov_rad / 2), focal_length_mm)

    @property
    def pixel_pitch_mm(self) -> float:
        return self.sensor_width_mm / self.width_px

    @property
    def fov_rad(self) -> tuple[float, float]:
        """Full horizontal and vertical field of view."""
        f = self.focal_length_mm
        return 2 * np.arctan(self.sensor_width_mm / (2 * f)), 2 * np.arctan(self.sensor_height_mm / (2 * f))

    def gsd_m(self, altitude_m: float | np.ndarray) -> np.ndarray:
        return self.pixel_pitch_mm * np.asarray(altitude_m, dtype=float) / self.focal_length_mm

    def footprint_size_m(self, altitude_m: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(across-track swath, along-track length) at altitude h above the water."""
        h = np.asarray(altitude_m, dtype=float)
        return self.sensor_width_mm * h / self.focal_length_mm, self.sensor_height_mm * h / self.focal_length_mm

    def footprint_polygon(self, position: np.ndarray, yaw: float, tilt_rad: float = 0.0) -> np.ndarray:
        """Image corners (4, 2) on the water plane z = 0, counter-clockwise from rear-right.

        ``position`` (3,) with z the height above the water, ``yaw`` the heading,
        ``tilt_rad`` the optical axis pitched forward from nadir. A corner ray
        that does not reach the water (at or above the horizon) is an error.
        """
        h = float(position[2])
        if not (np.isfinite(h) and h > 0):
            raise ValueError(f"footprint needs a positive finite height above the water, got {h}")
        f = self.focal_length_mm
        u = np.array([-1.0, -1.0, 1.0, 1.0]) * self.sensor_width_mm / (2 * f)  # left (+) / right (−)
        v = np.array([-1.0, 1.0, 1.0, -1.0]) * self.sensor_height_mm / (2 * f)  # forward (+) / back (−)
        c, s = np.cos(tilt_rad), np.sin(tilt_rad)
        down = c - v * s  # −z of the tilted ray (0, 0, −1) + (v, u, 0)
        if np.any(down <= 1e-9):
            raise ValueError(f"tilt {tilt_rad:.3f} rad puts part of the image above the horizon")
        fwd_d, left_d = h * (v * c + s) / down, h * u / down
        heading, left = np.array([np.cos(yaw), np.sin(yaw)]), np.array([-np.sin(yaw), np.cos(yaw)])
        return np.asarray(position[:2], dtype=float) + fwd_d[:, None] * heading + left_d[:, None] * left

    @staticmethod
    def footprint_offsets(n_across: int = 32, n_along: int = 24) -> np.ndarray:
        """(n_along·n_across, 2) the grid cells' centres as (along-track, across-track) fractions of the
        footprint, in −0.5 … 0.5, across-track fastest."""
        u = (np.arange(n_across) + 0.5) / n_across - 0.5
        v = (np.arange(n_along) + 0.5) / n_along - 0.5
        uu, vv = (g.ravel() for g in np.meshgrid(u, v))
        return np.column_stack((vv, uu))

    def footprint_grid(self, position: np.ndarray, yaw: np.ndarray, n_across: int = 32,
                       n_along: int = 24) -> tuple[np.ndarray, np.ndarray]:
        """Cell centres (T, n, 2) covering the footprint of T poses, and each cell's area (T,).

        ``position`` (T, 3) with z the height above the water; ``yaw`` (T,) the
        flight heading, the image's long side across it.
        """
        pos = np.atleast_2d(position)
        yaw = np.atleast_1d(yaw)
        swath, length = self.footprint_size_m(np.maximum(pos[:, 2], 0.0))
        vv, uu = self.footprint_offsets(n_across, n_along).T
        fwd = np.stack((np.cos(yaw), np.sin(yaw)), axis=-1)  # (T, 2)
        left = np.stack((-np.sin(yaw), np.cos(yaw)), axis=-1)
        cells = (pos[:, None, :2] + (vv[None, :, None] * length[:, None, None]) * fwd[:, None]
                 + (uu[None, :, None] * swath[:, None, None]) * left[:, None])
        return cells, swath * length / (n_across * n_along)


# The paper gives only GSD 15 cm/px at 100 m; 800×600 px of 6 µm behind f = 4 mm
# reproduces it with a 120 m × 90 m footprint at 100 m.
PAPER_CAMERA = Camera("paper", 800, 600, 4.8, 3.6, 4.0)
# Parrot Sequoia multispectral bands (vendor sheet): 1280×960 px, 4.8×3.6 mm, f = 4.0 mm.
SEQUOIA = Camera("sequoia", 1280, 960, 4.8, 3.6, 4.0)
CAMERAS = {c.name: c for c in (PAPER_CAMERA, SEQUOIA)}
