"""DFAA's cross-sections compiled with numba (``width.effective_width``).

The same arithmetic as the numpy reference (``width._cross_sections`` and ``width._blocked``) as scalar
loops, so that no temporary array is made; only the (station, obstacle) pairs whose bounding circle meets
the cross-section are sampled (by ``glintguard_common.section_kernel``). Compiled on first use and
cached on disk (``cache=True``); ``warm_up`` loads it before a flight. The two give the same widths
(``test_width.py``); they could differ only for a sample within the last bit of exp/log (numpy's and
LLVM's) of a section's boundary.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from glintguard_common.river import River
from glintguard_common.section_kernel import paint_sections
from glintguard_common.superellipsoid import MIN_SEMI_AXIS_M, ObstacleArrays

_WARM: list[float] = []


@njit(cache=True, nogil=True)
def _candidates(times, stations, tangent, half, center0, semi0, expansion, exponents, velocity, growth):
    """(S, K) True where obstacle k's bounding circle meets station s's cross-section (a segment of
    half-length ``half`` across ``tangent``) when the UAV reaches it (``width._blocked``)."""
    out = np.zeros((len(times), center0.shape[0]), dtype=np.bool_)
    for si in range(len(times)):
        t = times[si]
        for k in range(center0.shape[0]):
            ax = max(semi0[k, 0] + growth[k, 0] * t, MIN_SEMI_AXIS_M) * expansion[k, 0]
            ay = max(semi0[k, 1] + growth[k, 1] * t, MIN_SEMI_AXIS_M) * expansion[k, 1]
            # |x/a|^{2p} + |y/b|^{2p} = 1 reaches at most max(a, b)·2^{1/2 − 1/(2p)} from the centre
            radius = max(ax, ay) * 2.0 ** (0.5 - 0.5 / max(exponents[k, 0], exponents[k, 1]))
            dx = center0[k, 0] + velocity[k, 0] * t - stations[si, 0]
            dy = center0[k, 1] + velocity[k, 1] * t - stations[si, 1]
            along = abs(dx * tangent[si, 0] + dy * tangent[si, 1])
            across = abs(dx * tangent[si, 1] - dy * tangent[si, 0])
            out[si, k] = along < radius and across < half[si] + radius
    return out


@njit(cache=True, nogil=True)
def cross_sections(stations, s0, arc, centerline, half_width, sample_spacing, cruise_speed, center0, semi0,
                   expansion, exponents, velocity, growth):
    """The cross-sections at arc lengths ``stations`` (S,) of ``width.effective_width``: their samples
    (S, M, 2), which lie over water (S, M), the times (S,) the UAV at s0 reaches them at cruise speed,
    and which obstacles may block each (S, K)."""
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
    return points, clear, times, _candidates(times, centre, tangent, half, center0, semi0, expansion, exponents,
                                             velocity, growth)


def clear_cross_sections(river: River, obstacles: ObstacleArrays, stations: np.ndarray, s0: float,
                         sample_spacing: float, cruise_speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cross-sections' samples (S, M, 2), which are clear (over water, outside every obstacle's
    section: S, M) and their times (S,)."""
    o = obstacles
    points, clear, times, candidate = cross_sections(stations, s0, river.arc_length, river.centerline,
                                                     river.half_width, sample_spacing, cruise_speed, o.center,
                                                     o.semi_axes, o.expansion, o.exponents, o.velocity, o.growth)
    paint_sections(points, clear, False, times, candidate, obstacles)
    return points, clear, times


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
