"""What every planner (IFDS+MPC and the baselines) returns each control cycle."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from glintguard_common.state import Setpoint, UAVState, heading_and_path_angle, wrap_angle
from glintguard_common.superellipsoid import ObstacleArrays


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


class Planner(Protocol):
    """One control cycle: state and perceived obstacles (at ``state.t``) → setpoint."""

    name: str

    def plan(self, state: UAVState, obstacles: ObstacleArrays,
             altitude_target: float | None = None) -> PlanResult: ...

    def reset(self) -> None: ...


def steer_velocity(velocity: np.ndarray, desired: np.ndarray, max_heading_step: float,
                   min_path_angle: float, max_path_angle: float, max_speed_step: float
                   ) -> np.ndarray:
    """Vehicle-limited next velocity (..., 3): heading change ≤ ω_max·ΔT, flight-path
    angle within limits, speed change ≤ a_max·ΔT. Shared by the MPC's prediction
    model and the simulated vehicle."""
    psi0, _ = heading_and_path_angle(velocity)
    psi1, th1 = heading_and_path_angle(desired)
    speed0 = np.linalg.norm(velocity, axis=-1)
    speed1 = np.linalg.norm(desired, axis=-1)
    # a vehicle at rest can take any heading
    step = np.where(speed0 > 0.5, max_heading_step, np.pi)
    psi = psi0 + np.clip(wrap_angle(psi1 - psi0), -step, step)
    th = np.clip(th1, min_path_angle, max_path_angle)
    speed = np.clip(speed1, speed0 - max_speed_step, speed0 + max_speed_step)
    ch = np.cos(th)
    return speed[..., None] * np.stack((ch * np.cos(psi), ch * np.sin(psi), np.sin(th)), axis=-1)
