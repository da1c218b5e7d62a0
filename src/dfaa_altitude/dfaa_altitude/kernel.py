"""DFAA's cross-sections and clear-sample test compiled with numba (``width.effective_width``).

The same arithmetic as the numpy reference (``width.effective_width``'s cross-sections, ``width._blocked``
with ``superellipsoid.section_value``, ``ObstacleArrays.at``) as scalar loops over stations × obstacles ×
samples, so that no temporary array is made; only the (station, obstacle) pairs whose bounding circle
meets the cross-section are sampled. Compiled on first use and cached on disk (``cache=True``);
``warm_up`` loads it before a flight. The two agree bit for bit on every recorded flight
(``test_width.py``), up to the last bit of exp/log, which numpy and LLVM compute differently.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from glintguard_common.river import River
from glintguard_common.superellipsoid import MIN_SEMI_AXIS_M, ObstacleArrays

TINY = 1e-150  # |q/s| floor of superellipsoid.section_value
_WARM: list[float] = []


@njit(cache=True, nogil=True)
def sample_clear(points, clear, times, stations, tangent, half, center0, semi0, expansion, exponents, yaw,
                 velocity, growth):
    """Clear ``clear`` (S, M) in place where a sample of ``points`` (S, M, 2) lies in an obstacle's
    section at the station's time ``times`` (S,); ``stations`` (S, 2) the centerline points,
    ``tangent`` (S, 2) unit, ``half`` (S,) half-widths; the obstacles as ObstacleArrays' arrays."""
    for si in range(points.shape[0]):
        t = times[si]
        for k in range(center0.shape[0]):
            cx = center0[k, 0] + velocity[k, 0] * t
            cy = center0[k, 1] + velocity[k, 1] * t
            ax = max(semi0[k, 0] + growth[k, 0] * t, MIN_SEMI_AXIS_M) * expansion[k, 0]
            ay = max(semi0[k, 1] + growth[k, 1] * t, MIN_SEMI_AXIS_M) * expansion[k, 1]
            # |x/a|^{2p} + |y/b|^{2p} = 1 reaches at most max(a, b)·2^{1/2 − 1/(2p)} from the centre
            radius = max(ax, ay) * 2.0 ** (0.5 - 0.5 / max(exponents[k, 0], exponents[k, 1]))
            dx, dy = cx - stations[si, 0], cy - stations[si, 1]
            along = abs(dx * tangent[si, 0] + dy * tangent[si, 1])
            across = abs(dx * tangent[si, 1] - dy * tangent[si, 0])
            if not (along < radius and across < half[si] + radius):
                continue
            c, s = math.cos(yaw[k]), math.sin(yaw[k])
            two_p, two_q = 2.0 * exponents[k, 0], 2.0 * exponents[k, 1]
            for m in range(points.shape[1]):
                if not clear[si, m]:
                    continue
                ex, ey = points[si, m, 0] - cx, points[si, m, 1] - cy
                u = max(abs((c * ex + s * ey) / ax), TINY)
                w = max(abs((c * ey - s * ex) / ay), TINY)
                if math.exp(two_p * math.log(u)) + math.exp(two_q * math.log(w)) <= 1.0:
                    clear[si, m] = False


@njit(cache=True, nogil=True)
def cross_sections(stations, s0, arc, centerline, half_width, sample_spacing, cruise_speed, center0, semi0,
                   expansion, exponents, yaw, velocity, growth):
    """The cross-sections at arc lengths ``stations`` (S,) of ``width.effective_width``: their samples
    (S, M, 2), which are clear (S, M: over water and outside every obstacle's section) and the times
    (S,) the UAV at s0 reaches them at cruise speed."""
    n_st, m = len(stations), len(arc)
    centre = np.empty((n_st, 2))
    tangent = np.empty((n_st, 2))
    clipped = np.minimum(np.maximum(stations, arc[0]), arc[-1])  # River.point_at clips
    centre[:, 0] = np.interp(clipped, arc, centerline[:, 0])
    centre[:, 1] = np.interp(clipped, arc, centerline[:, 1])
    half = np.interp(stations, arc, half_width)
    seg = np.minimum(np.maximum(np.searchsorted(arc, stations, side="right") - 1, 0), m - 2)
    for i in range(n_st):
        tx = centerline[seg[i] + 1, 0] - centerline[seg[i], 0]
        ty = centerline[seg[i] + 1, 1] - centerline[seg[i], 1]
        norm = np.sqrt(tx * tx + ty * ty)
        tangent[i, 0], tangent[i, 1] = tx / norm, ty / norm
    n_side = int(np.ceil(half.max() / sample_spacing))
    offsets = (np.arange(-n_side, n_side) + 0.5) * sample_spacing
    points = np.empty((n_st, len(offsets), 2))
    clear = np.empty((n_st, len(offsets)), dtype=np.bool_)
    for i in range(n_st):
        for j in range(len(offsets)):  # the normal is (−t_y, t_x)
            points[i, j, 0] = centre[i, 0] + offsets[j] * -tangent[i, 1]
            points[i, j, 1] = centre[i, 1] + offsets[j] * tangent[i, 0]
            clear[i, j] = abs(offsets[j]) <= half[i]
    times = (stations - s0) / cruise_speed
    sample_clear(points, clear, times, centre, tangent, half, center0, semi0, expansion, exponents, yaw,
                 velocity, growth)
    return points, clear, times


def clear_cross_sections(river: River, obstacles: ObstacleArrays, stations: np.ndarray, s0: float,
                         sample_spacing: float, cruise_speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``cross_sections`` for a river and obstacles: (points, clear, times)."""
    o = obstacles
    return cross_sections(stations, s0, river.arc_length, river.centerline, river.half_width, sample_spacing,
                          cruise_speed, o.center, o.semi_axes, o.expansion, o.exponents, o.yaw, o.velocity,
                          o.growth)


def warm_up() -> float:
    """Compile (or load from numba's cache) the kernel before a flight's first W_eff; the seconds it
    took, the first time in this process (later calls return that at once)."""
    if _WARM:
        return _WARM[0]
    t0 = time.perf_counter()
    one = np.zeros((1, 3))
    x = np.arange(0.0, 30.0, 10.0)
    clear_cross_sections(River(np.stack((x, 0.0 * x), axis=1), np.full(3, 5.0)),
                         ObstacleArrays(one, one + 1.0, one + 1.0, one + 1.0, np.zeros(1), one, one, np.zeros(1, int)),
                         np.array([0.0, 10.0]), 0.0, 2.0, 10.0)
    _WARM.append(time.perf_counter() - t0)
    return _WARM[0]
