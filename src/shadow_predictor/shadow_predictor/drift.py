"""The cloud shadows' common drift, measured from the camera's own frames (ROS-free).

Every cloud shadow on a reach moves with one wind, the wind at the clouds' height. A track's own
velocity (``tracking``) comes from the centroid of what the footprint shows of its shadow, and a
footprint that cuts a shadow moves that centroid with the UAV: a cloud shadow drifting south at 3 m/s
was tracked almost at rest, or in pieces each drifting its own way, and the planner flew where the
shadow was going. The drift is measured as satellite and sky-imager cloud-motion vectors are, by
matching two looks at the same water Δ = ``baseline_s`` apart: the frames' shadow indicators, with
every cell outside either look, on land or in the terrain's shadow (cast from the DSM: it does not
drift) masked out, are registered by masked normalised cross-correlation (Padfield 2012, scikit-image's
``phase_cross_correlation`` with masks); the integer peak is refined by a parabola through its
neighbours. A measurement counts only when the overlap has enough of both shadow and sunlit water and
the peak correlation is high; the drift is the median of the recent measurements (one bad match does not
move it), with the spread of those measurements as its uncertainty.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
from skimage.registration import phase_cross_correlation

from shadow_predictor.memory import SHADOW
from shadow_predictor.raster import Raster

MAD_TO_SIGMA = 1.4826  # σ of a normal distribution per median absolute deviation


@dataclass(frozen=True)
class DriftConfig:
    enabled: bool = True  # off: the tracks keep their own velocities
    baseline_s: float = 2.0  # Δ between the two frames matched
    max_speed_mps: float = 12.0  # a faster match is rejected (no cloud shadow drifts faster in survey weather)
    min_cells: int = 150  # masked-in cells the two looks share
    min_minority: float = 0.05  # the overlap's share of shadow, and of sunlit water, at least this
    min_correlation: float = 0.6  # the peak's normalised cross-correlation
    window: int = 15  # measurements the median is taken over
    min_measurements: int = 3  # before the drift is given out
    timeout_s: float = 10.0  # without a measurement this long, the drift is forgotten
    min_sigma_mps: float = 0.3  # floor of the drift's uncertainty (the cell over Δ bounds the resolution)

    def __post_init__(self) -> None:
        if min(self.baseline_s, self.max_speed_mps, self.timeout_s, self.min_sigma_mps) <= 0:
            raise ValueError("baseline_s, max_speed_mps, timeout_s and min_sigma_mps must be positive")
        if self.min_cells < 1 or self.window < 1 or not 1 <= self.min_measurements <= self.window:
            raise ValueError("min_cells and window must be >= 1, min_measurements in [1, window]")
        if not (0.0 <= self.min_minority < 0.5 and -1.0 <= self.min_correlation <= 1.0):
            raise ValueError("min_minority must lie in [0, 0.5) and min_correlation in [-1, 1]")


@dataclass(frozen=True)
class Drift:
    velocity: np.ndarray  # (2,) east, north [m/s]
    covariance: np.ndarray  # (2, 2) [m²/s²]


def drift_report(drift: Drift) -> str:
    """One line for an operator: the drift's speed, the compass bearing it drifts toward, its σ."""
    east, north = drift.velocity
    toward = np.degrees(np.arctan2(east, north)) % 360.0
    sigma = np.sqrt(np.max(np.linalg.eigvalsh(drift.covariance)))
    return f"the clouds' shadows drift {np.hypot(east, north):.1f} ± {sigma:.1f} m/s toward {toward:03.0f}°"


def _ncc(new: np.ndarray, new_ok: np.ndarray, old: np.ndarray, old_ok: np.ndarray,
         dy: int, dx: int) -> tuple[float, int, float]:
    """Normalised cross-correlation of ``new`` with ``old`` moved by (dy, dx) cells (moved[i, j] =
    old[i − dy, j − dx]) over the cells both have, how many they are and ``new``'s mean over them."""
    h, w = new.shape
    ys, yo = slice(max(dy, 0), h + min(dy, 0)), slice(max(-dy, 0), h - max(dy, 0))
    xs, xo = slice(max(dx, 0), w + min(dx, 0)), slice(max(-dx, 0), w - max(dx, 0))
    ok = new_ok[ys, xs] & old_ok[yo, xo]
    n = int(ok.sum())
    if n < 2:
        return -1.0, n, 0.0
    a, b = new[ys, xs][ok], old[yo, xo][ok]
    share = float(a.mean())
    a, b = a - share, b - b.mean()
    den = float(np.sqrt((a * a).sum() * (b * b).sum()))
    return (float((a * b).sum()) / den if den > 0 else -1.0), n, share


def _vertex(minus: float, centre: float, plus: float) -> float:
    """Offset in (−½, ½) of a parabola's vertex through three equally spaced samples (0 when flat)."""
    curvature = minus - 2.0 * centre + plus
    return float(np.clip(0.5 * (minus - plus) / curvature, -0.5, 0.5)) if curvature < 0 else 0.0


class DriftEstimator:
    """Frames in (``observe``), the drift out (``drift``); ``measure`` matches the frames not yet matched."""

    def __init__(self, grid: Raster, config: DriftConfig | None = None) -> None:
        self.grid, self.config = grid, config or DriftConfig()
        self._frames: deque[tuple[float, np.ndarray]] = deque()  # (t, int8 looks), oldest first
        self._pending: list[tuple[float, np.ndarray]] = []
        self._measured: deque[tuple[float, np.ndarray]] = deque(maxlen=self.config.window)

    def observe(self, frame: Raster, t: float) -> None:
        """A camera frame on the grid (−1 unknown, 0 sunlit, 100 shadow) taken at time t."""
        if not frame.same_grid(self.grid):
            raise ValueError("the drift estimator's frame is not on the water grid")
        self._pending.append((float(t), np.asarray(frame.data)))

    def measure(self, excluded: np.ndarray | None = None) -> None:
        """Match each frame observed since the last call with the latest frame at least Δ older, the
        cells ``excluded`` (e.g. the terrain's shadow) left out of both."""
        for t, looks in self._pending:
            older = [f for f in self._frames if f[0] <= t - self.config.baseline_s]
            if older:
                old_t, old = older[-1]
                v = self._match(looks, old, t - old_t, excluded)
                if v is not None:
                    self._measured.append((t, v))
            self._frames.append((t, looks))
            while len(self._frames) > 1 and self._frames[1][0] <= t - self.config.baseline_s:
                self._frames.popleft()  # the next one is old enough for every later frame
        self._pending.clear()

    def _match(self, new: np.ndarray, old: np.ndarray, dt: float, excluded: np.ndarray | None) -> np.ndarray | None:
        cfg = self.config
        new_ok, old_ok = new >= 0, old >= 0
        if excluded is not None:
            new_ok, old_ok = new_ok & ~excluded, old_ok & ~excluded
        both = new_ok | old_ok
        if not both.any():
            return None
        reach = int(np.ceil(cfg.max_speed_mps * dt / self.grid.cell))
        rows, cols = np.flatnonzero(both.any(axis=1)), np.flatnonzero(both.any(axis=0))
        crop = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))  # every look lies inside
        a, a_ok = (new[crop] == SHADOW).astype(float), new_ok[crop]
        b, b_ok = (old[crop] == SHADOW).astype(float), old_ok[crop]
        if a_ok.sum() < cfg.min_cells or b_ok.sum() < cfg.min_cells:
            return None
        shift = phase_cross_correlation(a, b, reference_mask=a_ok, moving_mask=b_ok)
        dy, dx = (int(round(s)) for s in np.asarray(shift[0] if isinstance(shift, tuple) else shift))
        if max(abs(dy), abs(dx)) > reach:
            return None
        peak, n, share = _ncc(a, a_ok, b, b_ok, dy, dx)
        if n < cfg.min_cells or peak < cfg.min_correlation or not cfg.min_minority <= share <= 1 - cfg.min_minority:
            return None
        fy = _vertex(_ncc(a, a_ok, b, b_ok, dy - 1, dx)[0], peak, _ncc(a, a_ok, b, b_ok, dy + 1, dx)[0])
        fx = _vertex(_ncc(a, a_ok, b, b_ok, dy, dx - 1)[0], peak, _ncc(a, a_ok, b, b_ok, dy, dx + 1)[0])
        return np.array([dx + fx, dy + fy]) * self.grid.cell / dt  # rows grow northward (raster)

    def drift(self, t: float) -> Drift | None:
        """The drift at t: the median of the measurements no older than ``timeout_s``, None with fewer
        than ``min_measurements`` of them."""
        recent = np.array([v for when, v in self._measured if t - when <= self.config.timeout_s])
        if len(recent) < self.config.min_measurements:
            return None
        median = np.median(recent, axis=0)
        sigma = np.maximum(MAD_TO_SIGMA * np.median(np.abs(recent - median), axis=0), self.config.min_sigma_mps)
        return Drift(median, np.diag(sigma**2))
