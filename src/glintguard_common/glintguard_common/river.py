"""River geometry: a centerline polyline with a half-width at every vertex.

Projection onto the centerline gives arc length s, signed lateral offset e
(positive to the left of the flow direction) and the unit tangent; the water
is every point with |e| ≤ half-width(s).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

_NEAR = np.arange(-1, 2)
TIE_M2 = 1e-9  # squared distances [m²] closer than this are a tie: the first segment is taken
WHOLE_SEARCH_VERTICES = 128  # project searches every segment of a polyline this short (windows)


@dataclass(frozen=True)
class Projection:
    s: np.ndarray  # arc length of the foot point [m]
    lateral: np.ndarray  # signed offset, + left of the tangent [m]
    tangent: np.ndarray  # (..., 2) unit tangent at the foot point
    half_width: np.ndarray  # river half-width at the foot point [m]
    segment: np.ndarray  # index of the foot point's segment (a hint for the next call)

    def batch_of_one(self) -> Projection:
        """One point's projection as that of a batch of one point (its arrays with a leading axis of 1)."""
        return Projection(*(np.reshape(v, (1,) + np.shape(v)) for v in
                            (self.s, self.lateral, self.tangent, self.half_width, self.segment)))


@njit(cache=True, nogil=True)
def _project_one(x, y, near, cl, tangents, lengths):
    """``River.project`` of one point: (segment, along, ex, ey) over the hinted segment ``near`` and its
    neighbours, or (``near`` < 0) the two at the nearest vertex, with the vectorised path's arithmetic
    element for element (so the same bits) and its tie rule."""
    m = cl.shape[0]
    if near >= 0:
        first, count = near - 1, 3
    else:
        best_i, best_d2 = 0, np.inf
        for i in range(m):
            dx, dy = x - cl[i, 0], y - cl[i, 1]
            d2 = dx * dx + dy * dy
            if d2 < best_d2:
                best_i, best_d2 = i, d2
        first, count = best_i - 1, 2
    d2s, out = np.empty(count), np.empty((count, 4))
    for c in range(count):
        i = min(max(first + c, 0), m - 2)
        rx, ry = x - cl[i, 0], y - cl[i, 1]
        tx, ty = tangents[i, 0], tangents[i, 1]
        along = min(max(rx * tx + ry * ty, 0.0), lengths[i])
        ex, ey = rx - along * tx, ry - along * ty
        d2s[c] = ex * ex + ey * ey
        out[c, 0], out[c, 1], out[c, 2], out[c, 3] = i, along, ex, ey
    c = np.argmax(d2s <= d2s.min() + TIE_M2)  # the first within the tie
    return int(out[c, 0]), out[c, 1], out[c, 2], out[c, 3]


@dataclass(frozen=True, eq=False)
class River:
    centerline: np.ndarray  # (M, 2) vertices, in flow (survey) order
    half_width: np.ndarray  # (M,)

    def __post_init__(self) -> None:
        c = np.asarray(self.centerline, dtype=float)
        w = np.asarray(self.half_width, dtype=float)
        if c.ndim != 2 or c.shape[1] != 2 or len(c) < 2 or w.shape != (len(c),):
            raise ValueError("centerline must be (M>=2, 2) with one half-width per vertex")
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(w)) and np.all(w > 0)):
            raise ValueError("river geometry must be finite with positive half-widths")
        if np.any(np.linalg.norm(np.diff(c, axis=0), axis=1) <= 0):
            raise ValueError("centerline has repeated vertices")
        object.__setattr__(self, "centerline", c)
        object.__setattr__(self, "half_width", w)

    @classmethod
    def from_mission(cls, path: str | Path) -> River:
        """The river of a mission file (the scenario JSON ``glintguard scenario`` writes)."""
        try:
            data = json.loads(Path(path).read_text())["river"]
            return cls(np.array(data["centerline"], dtype=float), np.array(data["half_width"], dtype=float))
        except (OSError, KeyError, TypeError, json.JSONDecodeError) as err:
            raise ValueError(f"{path}: not a mission file with a river ({err})") from err

    @staticmethod
    def mission_goal(path: str | Path) -> tuple[float, float] | None:
        """The (x, y) goal of a mission file, or None if it has none."""
        try:
            goal = json.loads(Path(path).read_text()).get("goal")
            return None if goal is None else (float(goal[0]), float(goal[1]))
        except (OSError, AttributeError, IndexError, TypeError, ValueError) as err:
            raise ValueError(f"{path}: not a mission file with a valid goal ({err})") from err

    @staticmethod
    def mission_start(path: str | Path, geographic_only: bool = False) -> tuple[float, float] | None:
        """The (x, y) start of a mission file; with ``geographic_only``, None unless it has a site (a mission
        flown from wherever the vehicle took off)."""
        try:
            d = json.loads(Path(path).read_text())
            if geographic_only and "site" not in d:
                return None
            return float(d["start"][0]), float(d["start"][1])
        except (OSError, AttributeError, IndexError, KeyError, TypeError, ValueError) as err:
            raise ValueError(f"{path}: not a mission file with a valid start ({err})") from err

    @cached_property
    def arc_length(self) -> np.ndarray:
        seg = np.linalg.norm(np.diff(self.centerline, axis=0), axis=1)
        return np.concatenate(([0.0], np.cumsum(seg)))

    @property
    def length(self) -> float:
        return float(self.arc_length[-1])

    @cached_property
    def _tree(self) -> cKDTree:
        return cKDTree(self.centerline)

    def point_at(self, s: np.ndarray | float) -> np.ndarray:
        s = np.clip(s, self.arc_length[0], self.length)
        return np.stack([np.interp(s, self.arc_length, self.centerline[:, i]) for i in (0, 1)], axis=-1)

    def half_width_at(self, s: np.ndarray | float) -> np.ndarray:
        return np.interp(s, self.arc_length, self.half_width)

    def banks(self) -> tuple[np.ndarray, np.ndarray]:
        """Left and right bank polylines (M, 2)."""
        t = np.gradient(self.centerline, axis=0)
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        normal = np.stack((-t[:, 1], t[:, 0]), axis=1)
        off = normal * self.half_width[:, None]
        return self.centerline + off, self.centerline - off

    def project(self, points: np.ndarray, near: np.ndarray | None = None) -> Projection:
        """Project (..., 2 or 3) points onto the centerline (nearest segment).

        ``near``: segment indices from a previous projection of points that have
        moved less than a segment since; only the neighbouring segments are searched.
        """
        p = np.asarray(points, dtype=float)[..., :2]
        shape = p.shape[:-1]
        flat = p.reshape(-1, 2)
        m = len(self.centerline)
        if len(flat) == 1 and (near is not None or m > WHOLE_SEARCH_VERTICES):  # one point (a vehicle)
            hint = -1 if near is None else int(np.reshape(near, -1)[0])
            seg, along, ex, ey = _project_one(float(flat[0, 0]), float(flat[0, 1]), hint, self.centerline,
                                              self.unit_tangents, self.segment_lengths)
            tx, ty = self.unit_tangents[seg]
            s = self.arc_length[seg] + along
            return Projection(np.reshape(s, shape), np.reshape(tx * ey - ty * ex, shape),
                              np.reshape(self.unit_tangents[seg], shape + (2,)),
                              np.reshape(self.half_width_at(s), shape), np.reshape(seg, shape))
        if near is not None:  # a point moves less than a segment: the hinted one and its neighbours
            lo = np.clip(np.reshape(near, (-1, 1)) + _NEAR, 0, m - 2)
            a, t, seg_len = self.centerline[lo], self.unit_tangents[lo], self.segment_lengths[lo]
        elif m <= WHOLE_SEARCH_VERTICES:  # short polylines (windows): every segment at once
            a = self.centerline[None, :-1]  # (1, S, 2)
            t = self.unit_tangents[None]
            seg_len = self.segment_lengths[None]
            lo = None
        else:  # the two segments at the nearest vertex
            idx = self._tree.query(flat)[1]
            lo = np.stack((np.clip(idx - 1, 0, m - 2), np.clip(idx, 0, m - 2)), axis=1)
            a, t, seg_len = self.centerline[lo], self.unit_tangents[lo], self.segment_lengths[lo]
        rel = flat[:, None, :] - a
        along = np.clip(rel[..., 0] * t[..., 0] + rel[..., 1] * t[..., 1], 0.0, seg_len)
        ex = rel[..., 0] - along * t[..., 0]
        ey = rel[..., 1] - along * t[..., 1]
        d2 = ex * ex + ey * ey
        # the first segment within TIE_M2 of the nearest: beyond a bend's vertex both segments are nearest
        # there, equal up to rounding, and rounding alone must not pick the tangent
        best = np.argmax(d2 <= d2.min(axis=1, keepdims=True) + TIE_M2, axis=1)
        rows = np.arange(len(flat))
        seg = best if lo is None else lo[rows, best]
        tb = self.unit_tangents[seg]
        lat = tb[:, 0] * ey[rows, best] - tb[:, 1] * ex[rows, best]
        s = self.arc_length[seg] + along[rows, best]
        return Projection(s.reshape(shape), lat.reshape(shape), tb.reshape(shape + (2,)),
                          self.half_width_at(s).reshape(shape), seg.reshape(shape))

    @cached_property
    def segment_lengths(self) -> np.ndarray:
        return np.linalg.norm(np.diff(self.centerline, axis=0), axis=1)

    @cached_property
    def unit_tangents(self) -> np.ndarray:
        return np.diff(self.centerline, axis=0) / self.segment_lengths[:, None]

    def contains(self, points: np.ndarray) -> np.ndarray:
        """True where the point lies over water (|lateral| ≤ half-width)."""
        proj = self.project(points)
        return np.abs(proj.lateral) <= proj.half_width

    def window(self, s_center: float, half_length: float) -> River:
        """The part of the river within ±half_length of arc length s_center (for hot paths)."""
        lo = max(int(np.searchsorted(self.arc_length, s_center - half_length)) - 1, 0)
        hi = min(int(np.searchsorted(self.arc_length, s_center + half_length)) + 1, len(self.centerline))
        hi = max(hi, lo + 2)
        sub = River(self.centerline[lo:hi], self.half_width[lo:hi])
        sub.__dict__["arc_length"] = self.arc_length[lo:hi]
        return sub
