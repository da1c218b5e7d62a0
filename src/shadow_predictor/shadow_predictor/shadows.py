"""Shadows on the water surface: cast by a DSM (terrain, trees, buildings), by drifting clouds,
or observed in imagery; only the part over water matters.

* Terrain: ray marching toward the sun over the DSM, one cell per step, the
  whole raster at once per step (``cast_shadows``); a cell is in shadow when
  some DSM cell along its ray to the sun rises above the ray. Terrain outside
  the raster casts nothing.
* Clouds: a cloud at base height h drifting with the wind casts its outline
  displaced h·tan(θs) away from the sun's azimuth (θs the zenith angle).
* Night (sun at or below the horizon): everything is shadow, and the result
  says so (``night``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.path import Path

from glintguard_common.river import River
from shadow_predictor.raster import Raster
from shadow_predictor.sun import SunPosition


@dataclass(frozen=True)
class ShadowField:
    mask: Raster  # bool, True in shadow
    night: bool


def cast_shadows(dsm: Raster, sun: SunPosition, max_distance_m: float | None = None) -> ShadowField:
    """Cells of ``dsm`` shadowed by the DSM itself for the sun direction."""
    z = np.asarray(dsm.data, dtype=float)
    if not np.all(np.isfinite(z)):
        raise ValueError("the DSM contains NaN or inf: fill its no-data cells first")
    if sun.below_horizon:
        return ShadowField(dsm.like(np.ones(z.shape, dtype=bool)), True)
    tan_el = math.tan(math.radians(sun.elevation_deg))
    east, north = sun.direction_enu[:2] / math.cos(math.radians(sun.elevation_deg))
    reach = (z.max() - z.min()) / tan_el
    if max_distance_m is not None:
        reach = min(reach, max_distance_m)
    shadow = np.zeros(z.shape, dtype=bool)
    ny, nx = z.shape
    seen = set()
    for k in range(1, int(math.ceil(reach / dsm.cell)) + 1):
        dj, di = int(round(east * k)), int(round(north * k))  # index shift toward the sun
        if (di, dj) in seen or abs(di) >= ny or abs(dj) >= nx:
            continue
        seen.add((di, dj))
        rise = tan_el * dsm.cell * math.hypot(di, dj)
        dst = (slice(max(-di, 0), ny - max(di, 0)), slice(max(-dj, 0), nx - max(dj, 0)))
        src = (slice(max(di, 0), ny + min(di, 0)), slice(max(dj, 0), nx + min(dj, 0)))
        shadow[dst] |= z[src] > z[dst] + rise
    return ShadowField(dsm.like(shadow), False)


@dataclass(frozen=True)
class Cloud:
    outline: np.ndarray  # (M, 2) polygon at t = 0 [m, ENU]
    base_height_m: float
    velocity: np.ndarray  # (2,) drift with the wind [m/s]

    def __post_init__(self) -> None:
        outline = np.asarray(self.outline, dtype=float)
        if outline.ndim != 2 or outline.shape[1] != 2 or len(outline) < 3 or not np.all(np.isfinite(outline)):
            raise ValueError("a cloud outline needs at least 3 finite (x, y) vertices")
        if not (np.isfinite(self.base_height_m) and self.base_height_m > 0):
            raise ValueError("cloud base height must be positive")
        object.__setattr__(self, "outline", outline)
        object.__setattr__(self, "velocity", np.asarray(self.velocity, dtype=float).reshape(2))

    def shadow_outline(self, sun: SunPosition, t: float = 0.0) -> np.ndarray:
        """The outline of its shadow on the water at time t (sun above the horizon)."""
        away = -sun.direction_enu[:2] / max(np.linalg.norm(sun.direction_enu[:2]), 1e-12)
        return self.outline + self.velocity * t + away * self.base_height_m * math.tan(sun.zenith_rad)


def cloud_shadows(grid: Raster, clouds: list[Cloud], sun: SunPosition, t: float = 0.0) -> ShadowField:
    """Cells of ``grid`` whose centre lies in some cloud's shadow at time t."""
    if sun.below_horizon:
        return ShadowField(grid.like(np.ones(grid.shape, dtype=bool)), True)
    xs, ys = grid.centres()
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack((gx.ravel(), gy.ravel()))
    mask = np.zeros(len(pts), dtype=bool)
    for cloud in clouds:
        mask |= Path(cloud.shadow_outline(sun, t)).contains_points(pts)
    return ShadowField(grid.like(mask.reshape(grid.shape)), False)


def water_mask(grid: Raster, river: River) -> Raster:
    """True where the cell centre lies over the river."""
    xs, ys = grid.centres()
    gx, gy = np.meshgrid(xs, ys)
    return grid.like(river.contains(np.stack((gx, gy), axis=-1)))


def shadows_on_water(water: Raster, *fields: ShadowField | Raster) -> ShadowField:
    """Union of shadow fields (computed or observed masks) restricted to the water."""
    mask = np.zeros(water.shape, dtype=bool)
    night = False
    for f in fields:
        raster = f.mask if isinstance(f, ShadowField) else f
        if not raster.same_grid(water):
            raise ValueError(f"mismatched rasters: {raster.shape} at {raster.origin} vs {water.shape} at "
                             f"{water.origin} (cell {raster.cell} vs {water.cell})")
        mask |= np.asarray(raster.data, dtype=bool)
        night |= isinstance(f, ShadowField) and f.night
    return ShadowField(water.like(mask & np.asarray(water.data, dtype=bool)), night)
