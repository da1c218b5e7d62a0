"""The vehicle's recent poses, looked up at a sensor's stamp (ROS-free).

A camera frame is taken at its stamp but processed later: a node that projected it from the newest
pose would place it where the vehicle is when the CPU gets to it — at 10 m/s, 3 m off for a 0.3 s
backlog. ``PoseHistory.at`` interpolates the pose at the frame's own stamp between the two poses
around it (linear in position, along the shorter arc in yaw; odometry at 20–50 Hz is dense enough for
a multirotor), and only uses the nearest pose when the stamp lies beyond the history by at most the
tolerance.
"""

from __future__ import annotations

import bisect
import math

import numpy as np


class PoseHistory:
    def __init__(self, span_s: float = 2.0) -> None:
        if not span_s > 0:
            raise ValueError("span_s must be positive")
        self.span_s = span_s
        self._t: list[float] = []
        self._poses: list[tuple[np.ndarray, float]] = []

    def add(self, t: float, position: np.ndarray, yaw: float) -> None:
        """A pose stamped ``t``; a late one is put in its place, and those older than ``span_s`` before
        the newest are forgotten."""
        position = np.asarray(position, dtype=float)
        if not (math.isfinite(t) and math.isfinite(yaw) and position.shape == (3,) and np.all(np.isfinite(position))):
            raise ValueError("a pose needs a finite stamp, a finite 3-D position and a finite yaw")
        k = bisect.bisect_right(self._t, t)
        self._t.insert(k, t)
        self._poses.insert(k, (position, float(yaw)))
        drop = bisect.bisect_left(self._t, self._t[-1] - self.span_s)
        del self._t[:drop], self._poses[:drop]

    @property
    def newest_t(self) -> float | None:
        return self._t[-1] if self._t else None

    def at(self, t: float, tolerance_s: float) -> tuple[np.ndarray, float] | None:
        """(position, yaw) at ``t``: interpolated inside the history, the nearest pose when ``t`` lies
        at most ``tolerance_s`` outside it, else None."""
        k = bisect.bisect_left(self._t, t)
        if 0 < k < len(self._t) and self._t[k] - self._t[k - 1] <= 2 * tolerance_s:
            t0, t1 = self._t[k - 1], self._t[k]
            (p0, y0), (p1, y1) = self._poses[k - 1], self._poses[k]
            w = (t - t0) / (t1 - t0) if t1 > t0 else 0.0
            turn = math.remainder(y1 - y0, math.tau)
            return p0 + w * (p1 - p0), math.remainder(y0 + w * turn, math.tau)
        # beyond the history, or in a gap of the odometry: only a pose within the tolerance
        near = [i for i in (k - 1, k) if 0 <= i < len(self._t)]
        if not near:
            return None
        nearest = min(near, key=lambda i: abs(t - self._t[i]))
        return self._poses[nearest] if abs(t - self._t[nearest]) <= tolerance_s else None
