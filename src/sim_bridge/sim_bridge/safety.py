"""Setpoint checks before anything is sent to a flight controller.

* non-finite positions, velocities or yaw are rejected outright (a NaN target
  is a known cause of fly-aways);
* the position is clamped into the geofence (an axis-aligned box, or a polygon
  tested with matplotlib's Path, joined to an optional corridor: the points within
  a radius of a segment, e.g. a geographic mission's transit from the take-off point) and
  the altitude envelope; the velocity is scaled to the speed limit; each clamp is reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import shapely

from glintguard_common.state import Setpoint


@dataclass(frozen=True)
class Geofence:
    """Horizontal box [x_min, x_max] × [y_min, y_max] (ENU, map frame) or a polygon, plus altitudes."""

    # finite defaults (1000 km: no box): ROS parameter files cannot carry infinities portably
    x_min: float = -1e6
    x_max: float = 1e6
    y_min: float = -1e6
    y_max: float = 1e6
    min_altitude: float = 0.0
    max_altitude: float = 120.0
    max_speed: float = 12.0
    polygon: tuple[float, ...] = ()  # x0, y0, x1, y1, ... (a flat list, as a ROS parameter); () = box only
    corridor: tuple[float, ...] = ()  # x0, y0, x1, y1, radius: also inside within radius of that segment

    def __post_init__(self) -> None:
        if not (self.x_min < self.x_max and self.y_min < self.y_max and self.min_altitude < self.max_altitude):
            raise ValueError("geofence bounds must be ordered (min < max)")
        if self.max_speed <= 0:
            raise ValueError("max_speed must be positive")
        if self.polygon and (len(self.polygon) < 6 or len(self.polygon) % 2):
            raise ValueError("a geofence polygon needs x, y pairs for at least 3 vertices")
        if self.corridor and (len(self.corridor) != 5 or not self.corridor[4] > 0):
            raise ValueError("a geofence corridor is x0, y0, x1, y1 and a positive radius")


    def shifted(self, by: np.ndarray) -> Geofence:
        """The same fence in a frame whose points are these plus ``by`` (x, y, z)."""
        dx, dy, dz = (float(v) for v in by)
        poly = np.asarray(self.polygon, float).reshape(-1, 2) + (dx, dy) if self.polygon else np.zeros((0, 2))
        corridor = (*(np.asarray(self.corridor[:4]) + (dx, dy, dx, dy)), self.corridor[4]) if self.corridor else ()
        return Geofence(self.x_min + dx, self.x_max + dx, self.y_min + dy, self.y_max + dy, self.min_altitude + dz,
                        self.max_altitude + dz, self.max_speed, tuple(poly.ravel().tolist()),
                        tuple(float(v) for v in corridor))

    def with_corridor(self, a, b, radius: float) -> Geofence:
        """This fence joined to the points within ``radius`` of the segment a–b (x, y)."""
        return replace(self, corridor=(float(a[0]), float(a[1]), float(b[0]), float(b[1]), float(radius)))



def _nearest_on_polygon(poly: np.ndarray, p: np.ndarray) -> np.ndarray:
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-12), 0.0, 1.0)
    foot = a + t[:, None] * ab
    return foot[np.argmin(np.linalg.norm(foot - p, axis=1))]


@dataclass(frozen=True)
class Checked:
    setpoint: Setpoint | None  # None: rejected
    reason: str = ""  # why it was rejected or clamped ("" when passed unchanged)


def check_setpoint(position, velocity, yaw: float, yaw_rate: float, t: float, fence: Geofence) -> Checked:
    """Validate raw setpoint numbers; clamp into the fence; never returns a non-finite setpoint."""
    pos, vel = np.asarray(position, dtype=float), np.asarray(velocity, dtype=float)
    if pos.shape != (3,) or vel.shape != (3,):
        return Checked(None, "setpoint position and velocity must have 3 components")
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel)) and math.isfinite(yaw)
            and math.isfinite(yaw_rate) and math.isfinite(t)):
        return Checked(None, "non-finite setpoint rejected")
    reasons = []
    clamped = pos.copy()
    clamped[0] = min(max(clamped[0], fence.x_min), fence.x_max)
    clamped[1] = min(max(clamped[1], fence.y_min), fence.y_max)
    if fence.polygon:
        poly = np.asarray(fence.polygon, dtype=float).reshape(-1, 2)
        if not shapely.intersects_xy(shapely.Polygon(poly), clamped[0], clamped[1]):
            clamped[:2] = _nearest_on_polygon(poly, clamped[:2])
    if fence.corridor:  # the corridor joins the fence: a position in it is never clamped
        segment, r = np.asarray(fence.corridor[:4], dtype=float).reshape(2, 2), fence.corridor[4]
        foot = _nearest_on_polygon(segment, pos[:2])  # a two-vertex ring: the segment there and back
        off = pos[:2] - foot
        d = float(np.linalg.norm(off))
        edge = pos[:2] if d <= r else foot + off * (r / d)
        if d <= r or np.linalg.norm(edge - pos[:2]) < np.linalg.norm(clamped[:2] - pos[:2]):
            clamped[:2] = edge
    clamped[2] = min(max(clamped[2], fence.min_altitude), fence.max_altitude)
    if not np.allclose(clamped, pos):
        reasons.append("position clamped into the geofence")
    speed = float(np.linalg.norm(vel))
    if speed > fence.max_speed:
        vel = vel * (fence.max_speed / speed)
        reasons.append("speed clamped")
    return Checked(Setpoint(t, clamped, vel, yaw, yaw_rate), "; ".join(reasons))
