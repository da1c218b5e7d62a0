"""Initial path (eq. 3-5, 3-6) and its differenced velocity field (eq. 3-7).

``random_initial_path`` draws K+1 points from start to goal whose heading
changes stay within ω_max·ΔT, flight-path angles within [θ_min, θ_max] and
altitudes within [h_min, h_max]: a random heading perturbation is added to a
goal-seeking heading, then clipped to the turn-rate limit.
"""

from __future__ import annotations

import numpy as np

from glintguard_common.state import FlightEnvelope, wrap_angle


def random_initial_path(start: np.ndarray, goal: np.ndarray, envelope: FlightEnvelope,
                        rng: np.random.Generator, heading_noise: float = 0.5,
                        max_points: int = 10_000) -> np.ndarray:
    """Points P_0 … P_K (eq. 3-5) at spacing V0·ΔT satisfying eq. 3-6; ends at ``goal``."""
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    for z in (start[2], goal[2]):
        if not envelope.min_altitude <= z <= envelope.max_altitude:
            raise ValueError(f"start/goal altitude {z} outside [{envelope.min_altitude}, {envelope.max_altitude}]")
    step = envelope.cruise_speed * envelope.dt
    max_dpsi = envelope.max_turn_rate * envelope.dt
    to_goal = goal - start
    psi = float(np.arctan2(to_goal[1], to_goal[0]))
    pts = [start]
    p = start.copy()
    for _ in range(max_points):
        d = goal - p
        dist = float(np.linalg.norm(d))
        if dist <= step:
            pts.append(goal.copy())
            return np.array(pts)
        want = np.arctan2(d[1], d[0]) + rng.normal(0.0, heading_noise) * max_dpsi
        psi = psi + float(np.clip(wrap_angle(want - psi), -max_dpsi, max_dpsi))
        # aim the climb at the goal height, within the flight-path-angle limits
        theta = float(np.clip(np.arctan2(d[2], np.hypot(d[0], d[1])),
                              envelope.min_flight_path_angle, envelope.max_flight_path_angle))
        p = p + step * np.array([np.cos(theta) * np.cos(psi), np.cos(theta) * np.sin(psi), np.sin(theta)])
        p[2] = envelope.clamp_altitude(p[2])
        pts.append(p.copy())
    raise RuntimeError("random path did not reach the goal (goal behind a turn-rate-limited start?)")


def velocity_field(path: np.ndarray, dt: float) -> np.ndarray:
    """u_i = (P_{i+1} − P_i)/ΔT for i = 0 … K−1 (eq. 3-7)."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        raise ValueError("a path needs at least two points")
    return np.diff(path, axis=0) / dt


class PathField:
    """u(P) from a differenced path: the velocity of the nearest path segment (eq. 3-7)."""

    def __init__(self, path: np.ndarray, dt: float, speed: float) -> None:
        self.path = np.asarray(path, dtype=float)
        self.u = velocity_field(self.path, dt)
        norm = np.linalg.norm(self.u, axis=1, keepdims=True)
        self.u = self.u / np.maximum(norm, 1e-12) * speed

    def __call__(self, points: np.ndarray, altitude=None, projection=None) -> np.ndarray:
        p = np.asarray(points, dtype=float)
        d2 = np.sum((p[..., None, :] - self.path[None, :-1]) ** 2, axis=-1)
        return self.u[np.argmin(d2, axis=-1)]
