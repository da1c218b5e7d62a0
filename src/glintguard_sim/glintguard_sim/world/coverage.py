"""Effective coverage: camera footprint ∩ water ∩ not-shadow, per control step.

The footprint is sampled on a regular grid of cells (docs/metrics.md); a cell
counts when its centre lies over water (a raster of the river built once per
scenario) and outside every true shadow, the horizontal section
|x'/a|^{2p} + |y'/b|^{2q} ≤ 1 of each obstacle at that time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glintguard_common.camera import Camera
from glintguard_common.river import River
from glintguard_common.section_kernel import clear_water_counts, paint_sections, row_discs
from glintguard_common.superellipsoid import ObstacleArrays, section_value
from glintguard_sim.world.physical import PhysicalWorld


@dataclass(frozen=True)
class WaterRaster:
    origin: np.ndarray  # (2,) lower-left corner [m]
    cell: float
    mask: np.ndarray  # (ny, nx) bool

    @classmethod
    def from_river(cls, river: River, cell: float = 2.0, pad: float = 150.0) -> WaterRaster:
        lo = river.centerline.min(axis=0) - pad
        hi = river.centerline.max(axis=0) + pad
        nx, ny = (np.ceil((hi - lo) / cell).astype(int))
        xs = lo[0] + (np.arange(nx) + 0.5) * cell
        ys = lo[1] + (np.arange(ny) + 0.5) * cell
        gx, gy = np.meshgrid(xs, ys)
        mask = river.contains(np.stack((gx, gy), axis=-1))
        return cls(lo, cell, mask)

    def lookup(self, xy: np.ndarray) -> np.ndarray:
        ij = np.floor((xy - self.origin) / self.cell).astype(int)
        ny, nx = self.mask.shape
        ok = (ij[..., 0] >= 0) & (ij[..., 0] < nx) & (ij[..., 1] >= 0) & (ij[..., 1] < ny)
        return ok & self.mask[np.clip(ij[..., 1], 0, ny - 1), np.clip(ij[..., 0], 0, nx - 1)]


def shadow_mask(xy: np.ndarray, times: np.ndarray, obs: ObstacleArrays, compiled: bool = True) -> np.ndarray:
    """(T, n) True where the cell centre lies in a true shadow at that step's time.

    Each obstacle is evaluated only at the steps where its section can reach the footprint: a point
    inside it has |x'| ≤ a and |y'| ≤ b, so it lies within √(a² + b²) of the centre; the other steps
    are outside for certain, and the result is the same as evaluating every cell at every step.
    ``compiled``: the cells tested by ``glintguard_common.section_kernel``, else by numpy (the reference)."""
    out = np.zeros(xy.shape[:2], dtype=bool)
    if len(obs) == 0:
        return out
    xy, times = np.ascontiguousarray(xy, dtype=float), np.ascontiguousarray(times, dtype=float)
    centers, axes = obs.at(times)  # (T, K, 3)
    mid, reach = row_discs(xy)  # (T, 2) footprint centre, (T,) its radius
    near = (np.linalg.norm(centers[..., :2] - mid[:, None], axis=-1)
            <= reach[:, None] + np.hypot(axes[..., 0], axes[..., 1]) + 1e-6)  # (T, K)
    if compiled:
        paint_sections(xy, out, True, times, near, obs)
        return out
    for k in np.flatnonzero(near.any(axis=0)):  # one obstacle at a time bounds the memory
        steps = np.flatnonzero(near[:, k])
        out[steps] |= section_value(xy[steps], centers[steps, None, k], axes[steps, None, k], obs.exponents[k],
                                    obs.yaw[k]) <= 1.0
    return out


def coverage(positions: np.ndarray, yaws: np.ndarray, times: np.ndarray, camera: Camera,
             water: WaterRaster, obs: ObstacleArrays, world: PhysicalWorld | None = None,
             compiled: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Effective area [m²] and ratio to the footprint area, per step; against the raster
    truth of a ``physical`` world (shadow and glint) when one is given. ``compiled``: the clear cells
    of the super-ellipsoid truth counted by ``section_kernel.clear_water_counts`` without storing the
    grid; else the grid, its water lookup and the shadow mask by numpy (the reference)."""
    if world is None and compiled:
        return _compiled_coverage(np.atleast_2d(positions), np.atleast_1d(yaws), times, camera, water, obs)
    cells, cell_area = camera.footprint_grid(positions, yaws)
    if world is not None:  # raster truth; high-glint pixels are not valid data either
        valid = np.array([world.on_water(c) & ~world.in_shadow(c, t) & ~world.glinted(c, p)
                          for c, t, p in zip(cells, times, positions, strict=True)])
    else:
        valid = water.lookup(cells) & ~shadow_mask(cells, times, obs, compiled=False)
    n = cells.shape[1]
    ratio = valid.sum(axis=1) / n
    return ratio * cell_area * n, ratio


def _compiled_coverage(positions: np.ndarray, yaws: np.ndarray, times: np.ndarray, camera: Camera,
                       water: WaterRaster, obs: ObstacleArrays) -> tuple[np.ndarray, np.ndarray]:
    offsets = camera.footprint_offsets()
    swath, length = camera.footprint_size_m(np.maximum(positions[:, 2], 0.0))
    pose = np.column_stack((positions[:, :2], np.cos(yaws), np.sin(yaws), -np.sin(yaws), np.cos(yaws), length, swath))
    times = np.ascontiguousarray(times, dtype=float)
    candidate = np.zeros((len(times), len(obs)), dtype=bool)
    if len(obs):  # the cells lie within half the footprint's diagonal of the UAV
        centers, axes = obs.at(times)
        candidate = (np.linalg.norm(centers[..., :2] - positions[:, None, :2], axis=-1)
                     <= 0.5 * np.hypot(length, swath)[:, None] * (1 + 1e-9) + np.hypot(axes[..., 0], axes[..., 1])
                     + 1e-6)
    counts = clear_water_counts(pose, offsets, water.origin, water.cell, water.mask, times, candidate, obs)
    n = len(offsets)
    ratio = counts / n
    return ratio * (swath * length / n) * n, ratio
