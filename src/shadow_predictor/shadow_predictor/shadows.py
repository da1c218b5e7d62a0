"""Shadows on the water surface: cast by a DSM (terrain, trees, buildings), by drifting clouds,
or observed in imagery; only the part over water matters.

* Terrain: the DSM as a continuous (bilinear) surface, swept from the sun's side a line of cells at
  a time with sub-cell steps in between (``cast_shadows``); a cell is in shadow when the surface
  rises above its ray to the sun somewhere. Terrain outside the raster casts nothing.
* Clouds: a cloud at base height h drifting with the wind casts its outline
  displaced h·tan(θs) away from the sun's azimuth (θs the zenith angle).
* Night (sun at or below the horizon): everything is shadow, and the result
  says so (``night``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from glintguard_common.river import River
from shadow_predictor.raster import Raster
from shadow_predictor.sun import SunPosition


@dataclass(frozen=True)
class ShadowField:
    mask: Raster  # bool, True in shadow
    night: bool


def cast_shadows(dsm: Raster, sun: SunPosition) -> ShadowField:
    """Cells of ``dsm`` shadowed by the DSM itself for the sun direction.

    The terrain is continuous: the bilinear surface Z through the cell centres (nothing outside them). A
    centre p at height z(p) is in shadow when Z(p + d·ŝ) > z(p) + d·tan e for some d > 0 (ŝ the sun's
    horizontal direction, e its elevation). One sweep from the sun's side of the raster, a line of cells
    across the sun at a time, vectorised along the line, carries the shadow height H, the highest ray
    toward the sun that leaves the terrain:

        H(p) = max(z(p), C(p)),  C(p) = max(H(q) − Δ·tan e,  max over 0 < t < 1 of Z(p + tΔŝ) − tΔ·tan e)

    with q = p + Δŝ where the ray meets the next line toward the sun (Δ ≤ √2 cells), H linear between that
    line's centres, and the middle term exact: between two lines the ray stays in one cell, where Z is
    quadratic in t. p is in shadow when C(p) > z(p). The only approximation is H's linear interpolation
    across the sun (``test_sun_shadows`` measures it against a fine ray march); the cost is O(cells)
    whatever the sun's elevation.
    """
    z = np.asarray(dsm.data, dtype=float)
    if not np.all(np.isfinite(z)):
        raise ValueError("the DSM contains NaN or inf: fill its no-data cells first")
    if sun.below_horizon:
        return ShadowField(dsm.like(np.ones(z.shape, dtype=bool)), True)
    east, north = sun.direction_enu[:2]
    along_rows = abs(north) > abs(east)  # the sweep steps from row to row (else column to column)
    lines = z.T if along_rows else z  # lines[:, j]: the j-th line across the sun
    toward = north if along_rows else east
    if toward < 0:
        lines = lines[:, ::-1]  # the sun toward the last line
    slope = (east if along_rows else north) / abs(toward)  # cells across per line toward the sun, |·| ≤ 1
    drop = dsm.cell * math.hypot(1.0, slope) * math.tan(math.radians(sun.elevation_deg))
    shadow = _sweep(lines, slope, drop)
    if toward < 0:
        shadow = shadow[:, ::-1]
    return ShadowField(dsm.like(np.ascontiguousarray(shadow.T if along_rows else shadow)), False)


def _sweep(lines: np.ndarray, slope: float, drop: float) -> np.ndarray:
    """``cast_shadows`` on lines (across, along) with the sun toward the last line, ``slope`` cells across
    per line, the ray rising ``drop`` per line."""
    n = lines.shape[0]
    s = abs(slope)
    rows, nbrs = (slice(0, n - 1), slice(1, n)) if slope > 0 else (slice(1, n), slice(0, n - 1))
    shadow = np.zeros(lines.shape, dtype=bool)
    height = lines[:, -1].copy()
    for j in range(lines.shape[1] - 2, -1, -1):
        here, ahead = lines[:, j], lines[:, j + 1]
        if s == 0.0:  # the ray runs along a row: Z is linear on the way, its maximum at q
            cast = height - drop
        else:  # rows whose ray leaves toward a neighbouring row; the others' rays leave the raster
            cast = np.full(n, -np.inf)
            cast[rows] = (1.0 - s) * height[rows] + s * height[nbrs] - drop
            # Z(t) − t·drop = a00 + b·t + a·t² in the cell between the two lines (u = s·t across, v = t along)
            a00, a10, a01, a11 = here[rows], here[nbrs], ahead[rows], ahead[nbrs]
            b = s * (a10 - a00) + (a01 - a00) - drop
            a = s * (a00 - a10 - a01 + a11)
            with np.errstate(divide="ignore", invalid="ignore"):
                t = -b / (2.0 * a)
                top = np.where((a < 0) & (t > 0) & (t < 1), a00 - b * b / (4.0 * a), -np.inf)
            np.maximum(cast[rows], top, out=cast[rows])
        shadow[:, j] = cast > here
        height = np.maximum(here, cast)
    return shadow


def march_shadows(dsm: Raster, sun: SunPosition, per_cell: int = 32) -> np.ndarray:
    """``cast_shadows``'s definition by brute force, its reference: every centre's ray marched toward the
    sun in steps of 1/``per_cell`` of a cell over the bilinear terrain, in shadow where the terrain rises
    above the ray. O(cells · reach · per_cell): for tests and reports, not for flight."""
    z = np.asarray(dsm.data, dtype=float)
    east, north = sun.direction_enu[:2] / math.cos(math.radians(sun.elevation_deg))
    tan_el = math.tan(math.radians(sun.elevation_deg))
    ii, jj = np.meshgrid(np.arange(z.shape[0], dtype=float), np.arange(z.shape[1], dtype=float), indexing="ij")
    shadow = np.zeros(z.shape, dtype=bool)
    for k in range(1, int((z.max() - z.min()) / tan_el / dsm.cell * per_cell) + 1):
        d = k / per_cell  # cells along the ray
        shadow |= _bilinear(z, ii + d * north, jj + d * east) > z + d * dsm.cell * tan_el
    return shadow


def _bilinear(z: np.ndarray, fi: np.ndarray, fj: np.ndarray) -> np.ndarray:
    """The continuous terrain at fractional (row, column) indices; −inf beyond the cell centres."""
    ny, nx = z.shape
    inside = (fi >= 0) & (fi <= ny - 1) & (fj >= 0) & (fj <= nx - 1)
    i0, j0 = np.clip(np.floor(fi).astype(int), 0, ny - 2), np.clip(np.floor(fj).astype(int), 0, nx - 2)
    a, b = fi - i0, fj - j0
    value = ((1 - a) * (1 - b) * z[i0, j0] + a * (1 - b) * z[i0 + 1, j0] + (1 - a) * b * z[i0, j0 + 1]
             + a * b * z[i0 + 1, j0 + 1])
    return np.where(inside, value, -np.inf)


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
        mask |= shapely.intersects_xy(shapely.Polygon(cloud.shadow_outline(sun, t)), pts[:, 0], pts[:, 1])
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
