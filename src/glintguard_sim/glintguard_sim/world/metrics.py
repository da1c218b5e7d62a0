"""Flight metrics exactly as docs/metrics.md defines them, computed from the true obstacles.

* collision: some recorded position has Γ ≤ 1 for a true obstacle (λ = 1) at that time.
* min_obstacle_distance_m: smallest distance from the UAV to any true obstacle's surface (0 inside).
* smoothness: S = ∫ (ψ̇² + θ̇²) dt, ψ heading and θ flight-path angle of the velocity.
* path_length_m: Σ ‖P_{i+1} − P_i‖.
"""

from __future__ import annotations

import numpy as np

from glintguard_common.state import heading_and_path_angle
from glintguard_common.superellipsoid import ObstacleArrays, distance_to_surface, gamma, to_body
from ifds_planner.critics import ObstacleCritic, SmoothnessCritic, TrackingCritic


def path_length(positions: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(positions, axis=0), axis=1)))


def smoothness(velocities: np.ndarray, dt: float) -> float:
    """S = ∫ (ψ̇² + θ̇²) dt with rates by finite differences of the unwrapped angles."""
    psi, theta = heading_and_path_angle(velocities)
    dpsi = np.diff(np.unwrap(psi)) / dt
    dth = np.diff(theta) / dt
    return float(np.sum(dpsi**2 + dth**2) * dt)


def true_gammas(positions: np.ndarray, times: np.ndarray, obs: ObstacleArrays) -> np.ndarray:
    """Γ (T, K) of each recorded position against the true obstacles at its time."""
    if len(obs) == 0:
        return np.full((len(times), 0), np.inf)
    centers, axes = obs.at(times)
    return gamma(positions, obs, center=centers, axes=axes)


def min_obstacle_distance(positions: np.ndarray, times: np.ndarray, obs: ObstacleArrays) -> float:
    """min over the flight and obstacles of the distance to the true surface.

    A cheap lower bound (distance to each obstacle's bounding box) prunes the
    (time, obstacle) pairs; only those that could beat the best exact distance
    so far are evaluated exactly with ``distance_to_surface``.
    """
    if len(obs) == 0 or len(positions) == 0:
        return float("inf")
    centers, axes = obs.at(times)  # (T, K, 3)
    q = to_body(positions, centers, obs.yaw)  # (T, K, 3)
    lower = np.linalg.norm(np.maximum(np.abs(q) - axes, 0.0), axis=-1)  # (T, K)
    best = np.inf
    for k in range(len(obs)):
        order = np.argsort(lower[:, k])
        for chunk in np.array_split(order, max(1, len(order) // 64)):
            chunk = chunk[lower[chunk, k] < best]
            if len(chunk) == 0:
                break
            d = distance_to_surface(positions[chunk], centers[chunk, k], axes[chunk, k],
                                    obs.exponents[k], float(obs.yaw[k]))
            best = min(best, float(d.min()))
    return best


def path_cost(positions: np.ndarray, velocities: np.ndarray, times: np.ndarray, obs: ObstacleArrays,
              field, config) -> float:
    """Total path cost of a flown trajectory: the planner's stage cost λ1·T + λ2·A + λ3·S
    (eq. 3-12 … 3-16) evaluated along the whole flight, with the reference field at the
    flown points and the obstacles at their true positions expanded by nothing (λ = 1).
    A step inside an obstacle is charged φ_max = 1/(γ_safe − 1)·10 instead of ∞, so that
    means over runs stay finite (docs/metrics.md)."""
    ref = field(positions[1:])
    psi, theta = heading_and_path_angle(velocities)
    tracking = TrackingCritic().score_arrays(velocities[None, 1:], ref[None])[0]
    smooth = SmoothnessCritic(config.mu_heading, config.mu_path_angle, config.squared_smoothness,
                              float(times[1] - times[0])).score_arrays(psi[None], theta[None])[0]
    g = true_gammas(positions[1:], times[1:], obs)
    phi_max = 10.0 / (config.gamma_safe - 1.0)
    phi = ObstacleCritic(config.gamma_safe).shell_penalty(g)
    avoidance = float(np.sum(np.minimum(phi, phi_max)) + phi_max * np.sum(g <= 1.0))
    return float(config.w_tracking * tracking + config.w_obstacle * avoidance + config.w_smooth * smooth)
