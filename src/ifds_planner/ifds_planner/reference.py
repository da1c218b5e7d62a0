"""Reference (undisturbed) velocity fields u(P) that IFDS modulates (paper §4.2.1).

* ``CenterlineField``: river-centerline tangent with lateral correction, a
  vector-field path follower (Nelson et al. 2007): commanded course
  χ = χ_path − χ_∞·(2/π)·atan(e / L), plus altitude hold. Given the survey's
  goal, the flow turns onto it over the last ``goal_capture_m`` of arc length
  and points at it beyond: a UAV pushed aside near the end does not fly past
  the goal and on out of the river.
* ``LGVFOrbit``: Lyapunov guidance vector field for a standoff orbit of radius
  R around a target (Frew et al. 2008), the field of the paper's §3.6.

Both are vectorised over (..., 3) points and return speed-V0 velocities. The
vertical term is a linear altitude hold, or, given DFAA's ``AltitudeCommand``,
its guidance term δu_z (eq. 3-23), so that the MPC's rollouts, and with them
its constraints and costs, see the altitude change (eq. 3-24).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from glintguard_common.river import Projection, River
from glintguard_common.state import AltitudeCommand, arctan2

Altitude = AltitudeCommand | float | None


def _with_vertical(horiz_dir: np.ndarray, z: np.ndarray, altitude: Altitude, survey_altitude: float,
                   speed: float, k_z: float, max_climb: float) -> np.ndarray:
    """Horizontal direction + vertical term, speed V0 kept (|u + δu| = V0, Assumption 3)."""
    if isinstance(altitude, AltitudeCommand):
        vz = np.clip(altitude.vertical_speed(z), -max_climb, max_climb)
    else:
        z_ref = survey_altitude if altitude is None else altitude
        vz = np.clip(k_z * (z_ref - z), -max_climb, max_climb)
    vh = np.sqrt(np.maximum(speed**2 - vz**2, 0.0))
    return np.concatenate((horiz_dir * vh[..., None], vz[..., None]), axis=-1)


@dataclass(frozen=True)
class CenterlineField:
    river: River
    speed: float = 10.0  # V0
    altitude: float = 100.0  # survey altitude [m]
    # χ_∞ tuned by `make tune`'s field stage (docs/baselines.md): the flow returns to the centerline after
    # a shadow at ≤ 30° instead of 60°; a gentler return (L = 50 m) is smoother still but leaves the water
    approach_angle: float = np.deg2rad(30.0)  # χ_∞
    lateral_scale: float = 25.0  # L [m]
    k_z: float = 0.5  # altitude-hold gain [1/s]
    max_climb: float = 3.0  # [m/s]
    goal: tuple[float, float] | None = None  # the survey's end point (x, y), if it has one
    goal_capture_m: float = 40.0  # arc length before the goal over which the flow turns onto it

    def __post_init__(self) -> None:
        if self.goal is not None and (not np.all(np.isfinite(self.goal)) or self.goal_capture_m <= 0):
            raise ValueError("the goal must be finite and goal_capture_m positive")

    def __call__(self, points: np.ndarray, altitude: Altitude = None,
                 projection: Projection | None = None) -> np.ndarray:
        """Reference velocity at points; ``altitude`` (a height or DFAA's command) overrides
        the survey altitude; ``projection`` of the points on the river, if the caller has it."""
        p = np.asarray(points, dtype=float)
        proj = projection or self.river.project(p)
        course = arctan2(proj.tangent[..., 1], proj.tangent[..., 0]) \
            - self.approach_angle * (2.0 / np.pi) * np.arctan(proj.lateral / self.lateral_scale)
        horiz = self.toward_goal(p, proj, np.stack((np.cos(course), np.sin(course)), axis=-1))
        return _with_vertical(horiz, p[..., 2], altitude, self.altitude, self.speed, self.k_z, self.max_climb)

    @cached_property
    def goal_s(self) -> float:
        return float(self.river.project(np.asarray(self.goal, dtype=float)).s)

    def toward_goal(self, points: np.ndarray, proj: Projection, horiz: np.ndarray) -> np.ndarray:
        """Unit horizontal directions ``horiz`` blended with the bearing to the goal, by the
        weight w = (s − s_goal + D)/D clipped to [0, 1] (D = goal_capture_m): 0 before the capture
        zone, 1 (straight at the goal) at and beyond its arc length."""
        if self.goal is None:
            return horiz
        w = np.clip((proj.s - self.goal_s + self.goal_capture_m) / self.goal_capture_m, 0.0, 1.0)[..., None]
        if not w.any():  # short of the capture zone (most calls, in the MPC's rollouts too): w = 0
            return horiz / np.linalg.norm(horiz, axis=-1, keepdims=True)
        to_goal = np.asarray(self.goal) - points[..., :2]
        to_goal = to_goal / np.maximum(np.linalg.norm(to_goal, axis=-1, keepdims=True), 1e-9)
        blend = (1.0 - w) * horiz + w * to_goal
        norm = np.linalg.norm(blend, axis=-1, keepdims=True)
        return np.where(norm > 1e-6, blend / np.maximum(norm, 1e-6), horiz)


@dataclass(frozen=True)
class LGVFOrbit:
    """u = −V0/(r(r²+R²)) · [(r²−R²)Δx + 2rRΔy·c, (r²−R²)Δy − 2rRΔx·c], c = ±1 (counter-clockwise: +1)."""

    center: tuple[float, float]
    radius: float
    speed: float = 10.0
    altitude: float = 100.0
    counter_clockwise: bool = True
    k_z: float = 0.5
    max_climb: float = 3.0

    def __call__(self, points: np.ndarray, altitude: Altitude = None,
                 projection: Projection | None = None) -> np.ndarray:
        p = np.asarray(points, dtype=float)
        dx, dy = p[..., 0] - self.center[0], p[..., 1] - self.center[1]
        r = np.maximum(np.hypot(dx, dy), 1e-9)
        big_r = self.radius
        c = 1.0 if self.counter_clockwise else -1.0
        k = -1.0 / (r * (r**2 + big_r**2))
        ux = k * ((r**2 - big_r**2) * dx + c * 2 * r * big_r * dy)
        uy = k * ((r**2 - big_r**2) * dy - c * 2 * r * big_r * dx)
        horiz = np.stack((ux, uy), axis=-1)
        horiz /= np.maximum(np.linalg.norm(horiz, axis=-1, keepdims=True), 1e-12)
        return _with_vertical(horiz, p[..., 2], altitude, self.altitude, self.speed, self.k_z, self.max_climb)
