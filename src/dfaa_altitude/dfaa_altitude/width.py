"""Effective observable width W_eff ahead of the UAV (paper §3.3, eq. 3-10).

Cross-sections of the river are laid every ``station_spacing_m`` over the
look-ahead, from the UAV's foot point downstream; each is sampled every
``sample_spacing_m`` across the water, bank to bank. A sample is clear when it
lies outside the horizontal section of every (predicted) obstacle at the time
the UAV reaches the station at cruise speed, and outside any extra invalid
mask (glint, a measured shadow mask). The width at a station is its widest run
of clear samples; W_eff is the narrowest station width over the look-ahead, so
a narrow channel ahead is seen before the UAV enters it and until it has left.

No obstacles → W_eff is the narrowest river width ahead. W_eff is undefined
(NaN) when the UAV is not over the river. The sample test runs compiled
(``dfaa_altitude.kernel``); ``_blocked`` below is its numpy reference,
vectorised over stations × samples × obstacles.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dfaa_altitude.kernel import clear_cross_sections
from glintguard_common.river import River
from glintguard_common.superellipsoid import ObstacleArrays, section_value

InvalidMask = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (S, M, 2) points, (S,) times → (S, M) bool


@dataclass(frozen=True)
class WidthConfig:
    lookahead_m: float = 200.0
    station_spacing_m: float = 10.0
    sample_spacing_m: float = 2.0  # W_eff resolution; 1 m doubles the cost (make bench)
    cruise_speed: float = 10.0  # V0: the time at which each station is reached
    compiled: bool = True  # the numba sample test (dfaa_altitude.kernel); False: the numpy reference

    def __post_init__(self) -> None:
        vals = (self.lookahead_m, self.station_spacing_m, self.sample_spacing_m, self.cruise_speed)
        if not all(np.isfinite(v) and v > 0 for v in vals):
            raise ValueError("look-ahead, spacings and cruise speed must be positive and finite")


@dataclass(frozen=True)
class WidthResult:
    w_eff: float  # narrowest clear width ahead [m]; NaN when undefined
    stations_s: np.ndarray  # (S,) arc length of each cross-section
    widths: np.ndarray  # (S,) widest clear run at each station [m]


def widest_run(clear: np.ndarray) -> np.ndarray:
    """Length (in samples) of the longest run of True along the last axis."""
    c = np.cumsum(clear, axis=-1)
    last_reset = np.maximum.accumulate(np.where(clear, 0, c), axis=-1)
    return (c - last_reset).max(axis=-1, initial=0)


def _blocked(obstacles: ObstacleArrays, stations: np.ndarray, tangent: np.ndarray, half: np.ndarray,
             points: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(S, M) True where a sample lies in an obstacle's section when the UAV reaches its
    station. Only the (station, obstacle) pairs whose bounding circle meets the
    cross-section (a segment of half-length ``half`` across ``tangent``) are evaluated."""
    blocked = np.zeros(points.shape[:2], dtype=bool)
    if len(obstacles) == 0:
        return blocked
    centers, axes = obstacles.at(times)  # (S, K, 3)
    # |x/a|^{2p} + |y/b|^{2p} = 1 reaches at most max(a, b)·2^{1/2 − 1/(2p)} from the centre
    p = obstacles.exponents[:, :2].max(axis=1)
    radius = axes[..., :2].max(axis=-1) * 2.0 ** (0.5 - 0.5 / p)
    d = centers[..., :2] - stations[:, None]  # (S, K, 2)
    along = np.abs(np.sum(d * tangent[:, None], axis=-1))
    across = np.abs(d[..., 0] * tangent[:, None, 1] - d[..., 1] * tangent[:, None, 0])
    si, ki = np.nonzero((along < radius) & (across < half[:, None] + radius))
    if len(si) == 0:
        return blocked
    inside = section_value(points[si], centers[si, ki][:, None], axes[si, ki][:, None],
                           obstacles.exponents[ki][:, None], obstacles.yaw[ki][:, None]) <= 1.0  # (P, M)
    starts = np.flatnonzero(np.r_[True, si[1:] != si[:-1]])  # si is sorted: one block per station
    blocked[si[starts]] = np.logical_or.reduceat(inside, starts, axis=0)
    return blocked


def _cross_sections(river: River, obstacles: ObstacleArrays, stations: np.ndarray, s0: float,
                    cfg: WidthConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The numpy reference of ``kernel.cross_sections``: samples (S, M, 2), clear (S, M), times (S,)."""
    centre = river.point_at(stations)  # (S, 2)
    half = river.half_width_at(stations)
    seg = np.clip(np.searchsorted(river.arc_length, stations, side="right") - 1, 0, len(river.centerline) - 2)
    tangent = river.centerline[seg + 1] - river.centerline[seg]
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.stack((-tangent[:, 1], tangent[:, 0]), axis=1)
    n_side = int(np.ceil(half.max() / cfg.sample_spacing_m))
    offsets = (np.arange(-n_side, n_side) + 0.5) * cfg.sample_spacing_m  # (M,)
    points = centre[:, None] + offsets[None, :, None] * normal[:, None]  # (S, M, 2)
    clear = np.abs(offsets)[None] <= half[:, None]
    times = (stations - s0) / cfg.cruise_speed
    clear &= ~_blocked(obstacles, centre, tangent, half, points, times)
    return points, clear, times


def effective_width(river: River, obstacles: ObstacleArrays, position: np.ndarray,
                    config: WidthConfig | None = None, invalid: InvalidMask | None = None) -> WidthResult:
    """W_eff for a UAV at ``position`` (obstacles described at the current time)."""
    cfg = config or WidthConfig()
    pos = np.asarray(position, dtype=float)
    if pos.shape[-1] < 2 or not np.all(np.isfinite(pos)):
        raise ValueError(f"position must be finite (x, y[, z]), got {position!r}")
    proj = river.project(pos[:2])
    s0 = float(proj.s)
    if abs(float(proj.lateral)) > float(proj.half_width) or s0 >= river.length:
        return WidthResult(float("nan"), np.zeros(0), np.zeros(0))
    stations = np.arange(s0, min(s0 + cfg.lookahead_m, river.length) + 1e-9, cfg.station_spacing_m)
    if cfg.compiled:
        points, clear, times = clear_cross_sections(river, obstacles, stations, s0, cfg.sample_spacing_m,
                                                    cfg.cruise_speed)
    else:
        points, clear, times = _cross_sections(river, obstacles, stations, s0, cfg)
    if invalid is not None:
        clear &= ~np.asarray(invalid(points, times), dtype=bool)
    widths = widest_run(clear) * cfg.sample_spacing_m
    return WidthResult(float(widths.min()), stations, widths)
