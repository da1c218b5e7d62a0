"""What every planner (IFDS+MPC and the baselines) returns each control cycle."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from glintguard_common.state import FlightEnvelope, Setpoint, UAVState, arctan2
from glintguard_common.superellipsoid import ObstacleArrays
from ifds_planner.reference import Altitude


@dataclass(frozen=True)
class PlannerStatus:
    mode: str  # "track", "avoid", "fallback", "hold"
    feasible: bool  # at least one candidate met every hard constraint
    fallback_active: bool
    step_time_s: float = 0.0
    candidates: int = 1
    best_cost: float = 0.0
    message: str = ""


@dataclass(frozen=True)
class PlanResult:
    setpoint: Setpoint
    status: PlannerStatus
    predicted_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (N+1, 3)


@dataclass(frozen=True)
class Candidates:
    """One MPC cycle's candidates, C of them against K obstacles (paper §3.4): each an IFDS parameter set
    (eq. 3-9's ρ, the tangential σ, the side θ each obstacle is passed on) and a speed scale of V0, rolled
    out over the window of eq. 3-11."""

    rho: np.ndarray  # (C, K) repulsion ρ
    sigma: np.ndarray  # (C, K) tangential σ
    theta: np.ndarray  # (C, K) the side each obstacle is passed on [rad]
    speed: np.ndarray  # (C,) the speed scale of the cruise speed V0
    switches: np.ndarray  # (C,) how many of them differ from the base sides and the last cycle's choice
    grid: np.ndarray  # (C, 3) the (ρ, σ, speed scale) grid point each candidate is

    def __len__(self) -> int:
        return len(self.speed)


class Planner(Protocol):
    """One control cycle: state and perceived obstacles (at ``state.t``) → setpoint."""

    name: str

    def plan(self, state: UAVState, obstacles: ObstacleArrays,
             altitude: Altitude = None) -> PlanResult: ...

    def reset(self) -> None: ...


AT_REST_M2_S2 = 0.25  # squared horizontal speed [m²/s²] below which the model takes any heading


def steer_velocity(velocity: np.ndarray, desired: np.ndarray, max_heading_step: float,
                   min_path_angle: float, max_path_angle: float, max_speed_step: float
                   ) -> np.ndarray:
    """Vehicle-limited next velocity (..., 3): heading change ≤ ω_max·ΔT, flight-path
    angle within limits, speed change ≤ a_max·ΔT. Shared by the MPC's prediction
    model and the simulated vehicle (component arithmetic: a hot path)."""
    vx, vy, vz = velocity[..., 0], velocity[..., 1], velocity[..., 2]
    dx, dy, dz = desired[..., 0], desired[..., 1], desired[..., 2]
    h0 = vx * vx + vy * vy
    speed0 = np.sqrt(h0 + vz * vz)
    hd = np.sqrt(dx * dx + dy * dy)
    psi0 = arctan2(vy, vx)
    dpsi = np.mod(arctan2(dy, dx) - psi0 + np.pi, 2.0 * np.pi) - np.pi
    # a vehicle (nearly) at rest can take any heading
    step = np.where(h0 > AT_REST_M2_S2, max_heading_step, np.pi)
    psi = psi0 + np.clip(dpsi, -step, step)
    th = np.clip(arctan2(dz, hd), min_path_angle, max_path_angle)
    speed = np.clip(np.sqrt(hd * hd + dz * dz), speed0 - max_speed_step, speed0 + max_speed_step)
    out = np.empty(np.broadcast_shapes(velocity.shape, desired.shape))
    ch = speed * np.cos(th)
    out[..., 0] = ch * np.cos(psi)
    out[..., 1] = ch * np.sin(psi)
    out[..., 2] = speed * np.sin(th)
    return out


def predicted_step(velocity: np.ndarray, desired: np.ndarray, position: np.ndarray, env: FlightEnvelope
                   ) -> np.ndarray:
    """The planners' vehicle model for one ΔT: ``steer_velocity`` within the envelope's limits, then the
    vertical speed clipped so that the step never leaves the altitude band (a deflection of the
    modulated field or a command may point out of it) and, from outside it, never goes further out."""
    v = steer_velocity(velocity, desired, env.max_turn_rate * env.dt, env.min_flight_path_angle,
                       env.max_flight_path_angle, env.max_acceleration * env.dt)
    z = position[..., 2]
    v[..., 2] = np.clip(v[..., 2], np.minimum((env.min_altitude - z) / env.dt, 0.0),
                        np.maximum((env.max_altitude - z) / env.dt, 0.0))
    return v
