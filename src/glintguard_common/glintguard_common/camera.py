"""Nadir frame-camera geometry: footprint on the water plane and ground sampling distance.

GSD = pixel pitch · h / f; footprint = (sensor width · h / f) × (sensor height · h / f),
its long side across the flight direction.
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

    def footprint_grid(self, position: np.ndarray, yaw: np.ndarray, n_across: int = 32,
                       n_along: int = 24) -> tuple[np.ndarray, np.ndarray]:
        """Cell centres (T, n, 2) covering the footprint of T poses, and each cell's area (T,).

        ``position`` (T, 3) with z the height above the water; ``yaw`` (T,) the
        flight heading, the image's long side across it.
        """
        pos = np.atleast_2d(position)
        yaw = np.atleast_1d(yaw)
        swath, length = self.footprint_size_m(np.maximum(pos[:, 2], 0.0))
        u = (np.arange(n_across) + 0.5) / n_across - 0.5  # across-track fraction
        v = (np.arange(n_along) + 0.5) / n_along - 0.5  # along-track fraction
        uu, vv = (g.ravel() for g in np.meshgrid(u, v))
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
