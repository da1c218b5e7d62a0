"""Which points lie in obstacles' horizontal sections, compiled with numba: DFAA's clear samples
(``dfaa_altitude.kernel``), the simulation's shadow mask and its clear water under the camera
(``glintguard_sim.world.coverage``).

The same arithmetic as ``superellipsoid.section_value`` (|x'/a|^{2p} + |y'/b|^{2q} ≤ 1 with the powers
as exp(2e·log|·|)) and ``ObstacleArrays.at``, as scalar loops over rows × candidate obstacles × points:
no temporary array, and no power where |x'/a| or |y'/b| exceeds 1 (outside for certain). Called from
Python only, never from another module's compiled function, so that numba's disk cache
(``cache=True``) never holds a stale copy of it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from glintguard_common.superellipsoid import MIN_SEMI_AXIS_M, ObstacleArrays

TINY = 1e-150  # |q/s| floor of superellipsoid.section_value


@njit(cache=True, nogil=True)
def _section_at(k, t, center0, semi0, expansion, exponents, yaw, velocity, growth, out):
    """Obstacle k's horizontal section at time t into ``out``: cx, cy, λa, λb, cos ψ, sin ψ, 2p, 2q."""
    out[0] = center0[k, 0] + velocity[k, 0] * t
    out[1] = center0[k, 1] + velocity[k, 1] * t
    out[2] = max(semi0[k, 0] + growth[k, 0] * t, MIN_SEMI_AXIS_M) * expansion[k, 0]
    out[3] = max(semi0[k, 1] + growth[k, 1] * t, MIN_SEMI_AXIS_M) * expansion[k, 1]
    out[4], out[5] = math.cos(yaw[k]), math.sin(yaw[k])
    out[6], out[7] = 2.0 * exponents[k, 0], 2.0 * exponents[k, 1]


@njit(cache=True, nogil=True)
def _inside(x, y, sec):
    """Does (x, y) lie in the section ``sec`` (``_section_at``)?"""
    dx, dy = x - sec[0], y - sec[1]
    u = max(abs((sec[4] * dx + sec[5] * dy) / sec[2]), TINY)
    w = max(abs((sec[4] * dy - sec[5] * dx) / sec[3]), TINY)
    if u > 1.0 or w > 1.0:  # a term above 1: outside, without the powers
        return False
    return math.exp(sec[6] * math.log(u)) + math.exp(sec[7] * math.log(w)) <= 1.0


@njit(cache=True, nogil=True)
def _paint(points, grid, value, times, candidate, center0, semi0, expansion, exponents, yaw, velocity, growth):
    sec = np.empty(8)
    for i in range(points.shape[0]):
        for k in range(center0.shape[0]):
            if not candidate[i, k]:
                continue
            _section_at(k, times[i], center0, semi0, expansion, exponents, yaw, velocity, growth, sec)
            for j in range(points.shape[1]):
                if grid[i, j] != value and _inside(points[i, j, 0], points[i, j, 1], sec):
                    grid[i, j] = value


@njit(cache=True, nogil=True)
def _clear_water(pose, offsets, origin, cell, water, times, candidate, center0, semi0, expansion, exponents, yaw,
                 velocity, growth):
    counts = np.zeros(pose.shape[0], dtype=np.int64)
    ny, nx = water.shape
    secs = np.empty((center0.shape[0], 8))
    for i in range(pose.shape[0]):
        ks = np.flatnonzero(candidate[i])
        for k in ks:
            _section_at(k, times[i], center0, semi0, expansion, exponents, yaw, velocity, growth, secs[k])
        px, py, fx, fy, lx, ly, length, swath = pose[i]
        for j in range(offsets.shape[0]):
            along, across = offsets[j, 0] * length, offsets[j, 1] * swath
            x, y = px + along * fx + across * lx, py + along * fy + across * ly
            ix, iy = int(math.floor((x - origin[0]) / cell)), int(math.floor((y - origin[1]) / cell))
            if not (0 <= ix < nx and 0 <= iy < ny and water[iy, ix]):
                continue
            shaded = False
            for k in ks:
                if _inside(x, y, secs[k]):
                    shaded = True
                    break
            counts[i] += not shaded
    return counts


@njit(cache=True, nogil=True)
def row_discs(points):
    """Centre (R, 2) and radius (R,) of a disc around each row of points (R, M, 2): their mean and the
    largest distance from it (a bound for culling: rounding is covered by the caller's margin)."""
    n_rows, m = points.shape[0], points.shape[1]
    mid = np.zeros((n_rows, 2))
    reach = np.zeros(n_rows)
    for i in range(n_rows):
        for j in range(m):
            mid[i, 0] += points[i, j, 0]
            mid[i, 1] += points[i, j, 1]
        mid[i] /= m
        for j in range(m):
            reach[i] = max(reach[i], math.hypot(points[i, j, 0] - mid[i, 0], points[i, j, 1] - mid[i, 1]))
    return mid, reach


def paint_sections(points, grid, value: bool, times, candidate, obstacles: ObstacleArrays) -> None:
    """Set ``grid`` (R, M) to ``value`` where point (R, M, 2) lies in the section of an obstacle k with
    ``candidate`` (R, K) true, the obstacles at the row's time ``times`` (R,)."""
    o = obstacles
    _paint(points, grid, value, times, candidate, o.center, o.semi_axes, o.expansion, o.exponents, o.yaw,
           o.velocity, o.growth)


def clear_water_counts(pose: np.ndarray, offsets: np.ndarray, origin: np.ndarray, cell: float, water: np.ndarray,
                       times: np.ndarray, candidate: np.ndarray, obstacles: ObstacleArrays) -> np.ndarray:
    """Per row i of ``pose`` (T, 8: x, y, forward (2), left (2), footprint length and swath) the number of
    footprint cells x + o_along·length·forward + o_across·swath·left (``offsets`` (n, 2)) that lie on
    the ``water`` raster (cells of size ``cell`` from ``origin``) and outside the section of every
    obstacle with ``candidate`` (T, K) true at time ``times[i]``: the same cells, in the same arithmetic,
    as ``Camera.footprint_grid``, ``WaterRaster.lookup`` and the shadow mask, never stored."""
    o = obstacles
    return _clear_water(pose, offsets, origin, float(cell), water, times, candidate, o.center, o.semi_axes,
                        o.expansion, o.exponents, o.yaw, o.velocity, o.growth)
