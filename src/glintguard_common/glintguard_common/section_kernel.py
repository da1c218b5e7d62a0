"""Which points lie in obstacles' horizontal sections, compiled with numba: DFAA's clear samples
(``dfaa_altitude.kernel``) and the simulation's shadow mask (``glintguard_sim.coverage``).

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
def _paint(points, grid, value, times, candidate, center0, semi0, expansion, exponents, yaw, velocity, growth):
    for i in range(points.shape[0]):
        t = times[i]
        for k in range(center0.shape[0]):
            if not candidate[i, k]:
                continue
            cx = center0[k, 0] + velocity[k, 0] * t
            cy = center0[k, 1] + velocity[k, 1] * t
            ax = max(semi0[k, 0] + growth[k, 0] * t, MIN_SEMI_AXIS_M) * expansion[k, 0]
            ay = max(semi0[k, 1] + growth[k, 1] * t, MIN_SEMI_AXIS_M) * expansion[k, 1]
            c, s = math.cos(yaw[k]), math.sin(yaw[k])
            two_p, two_q = 2.0 * exponents[k, 0], 2.0 * exponents[k, 1]
            for j in range(points.shape[1]):
                if grid[i, j] == value:
                    continue
                dx, dy = points[i, j, 0] - cx, points[i, j, 1] - cy
                u = max(abs((c * dx + s * dy) / ax), TINY)
                w = max(abs((c * dy - s * dx) / ay), TINY)
                if u > 1.0 or w > 1.0:  # a term above 1: outside, without the powers
                    continue
                if math.exp(two_p * math.log(u)) + math.exp(two_q * math.log(w)) <= 1.0:
                    grid[i, j] = value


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
