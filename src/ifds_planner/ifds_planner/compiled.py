"""The planner's objects turned into the compiled kernel's arrays (ifds_planner.kernel), and back.

``CompiledCycle.evaluate`` returns None where the kernel does not apply, a reference field other than
``CenterlineField`` (the LGVF orbit): the planner then uses the numpy reference.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from glintguard_common.river import River
from glintguard_common.state import AltitudeCommand, FlightEnvelope, UAVState, arctan2
from glintguard_common.superellipsoid import ObstacleArrays
from ifds_planner import kernel
from ifds_planner.plan import Candidates
from ifds_planner.reference import Altitude, CenterlineField


class FieldParams(NamedTuple):
    """CenterlineField (reference.py) with its altitude term; vertical_mode 0: hold z_ref, 1: DFAA."""

    speed: float  # V0
    approach_angle: float
    lateral_scale: float
    has_goal: bool
    goal_x: float
    goal_y: float
    goal_s: float
    goal_capture_m: float
    vertical_mode: int
    z_ref: float
    k_z: float
    max_climb: float
    k_h: float
    target_altitude: float
    max_rate: float


class EnvelopeParams(NamedTuple):
    dt: float
    cruise_speed: float
    max_heading_step: float  # ω_max·ΔT
    min_path_angle: float
    max_path_angle: float
    max_speed_step: float  # a_max·ΔT
    min_altitude: float
    max_altitude: float


class CriticParams(NamedTuple):
    """The horizon N, and the weights and constants of the critics (critics.py), J = Σ weight · score;
    ``bank_margin`` < 0: no bank constraint."""

    horizon: int
    w_tracking: float
    w_obstacle: float
    w_smooth: float
    w_terminal: float
    gamma_safe: float
    exit_gain: float  # ObstacleCritic.exit_gain_m
    mu_heading: float
    mu_path_angle: float
    squared: bool
    nominal_progress: float
    w_progress: float
    w_lateral: float
    w_lookahead: float
    w_switch: float
    bank_margin: float


@dataclass(frozen=True)
class Evaluation:
    """Every candidate of one cycle, rolled out and scored."""

    cost: np.ndarray  # (C,) J, ∞ where a hard constraint is broken
    min_gamma: np.ndarray  # (C,) min Γ over the window and the obstacles (0 without obstacles)
    gamma_now: np.ndarray  # (K,) Γ at the start point
    positions: np.ndarray  # (C, N+1, 3)
    velocities: np.ndarray  # (C, N+1, 3)

    @classmethod
    def of(cls, cost: np.ndarray, gammas_low: np.ndarray, n_obstacles: int, gamma_now: np.ndarray,
           positions: np.ndarray, velocities: np.ndarray) -> Evaluation:
        """The evaluation with min Γ = 0 for every candidate when no obstacle is modulated (no clearance
        to rank them by: the fallback's choice is the first in grid order)."""
        low = gammas_low if n_obstacles else np.zeros(len(cost))
        return cls(cost, low, gamma_now, positions, velocities)


def _floats(cls, **values):
    """A kernel parameter tuple with every float field a float (a stable numba type: no recompiling)."""
    return cls(**{k: (float(v) if cls.__annotations__[k] == "float" else v) for k, v in values.items()})


def envelope_params(env: FlightEnvelope) -> EnvelopeParams:
    return _floats(EnvelopeParams, dt=env.dt, cruise_speed=env.cruise_speed,
                   max_heading_step=env.max_turn_rate * env.dt, min_path_angle=env.min_flight_path_angle,
                   max_path_angle=env.max_flight_path_angle, max_speed_step=env.max_acceleration * env.dt,
                   min_altitude=env.min_altitude, max_altitude=env.max_altitude)


def field_params(field: CenterlineField, altitude: Altitude) -> FieldParams:
    dfaa = isinstance(altitude, AltitudeCommand)
    goal = field.goal if field.goal is not None else (0.0, 0.0)
    return _floats(
        FieldParams, speed=field.speed, approach_angle=field.approach_angle,
        lateral_scale=field.lateral_scale, has_goal=field.goal is not None, goal_x=goal[0], goal_y=goal[1],
        goal_s=field.goal_s if field.goal is not None else 0.0, goal_capture_m=field.goal_capture_m,
        vertical_mode=int(dfaa), z_ref=field.altitude if altitude is None or dfaa else altitude, k_z=field.k_z,
        max_climb=field.max_climb, k_h=altitude.k_h if dfaa else 0.0,
        target_altitude=altitude.target_altitude if dfaa else 0.0, max_rate=altitude.max_rate if dfaa else 0.0)


def river_arrays(river: River) -> tuple[np.ndarray, ...]:
    tangents = river.unit_tangents
    return (river.centerline, tangents, river.segment_lengths, river.arc_length, river.half_width,
            arctan2(tangents[:, 1], tangents[:, 0]))


def obstacle_arrays(obs: ObstacleArrays) -> tuple[np.ndarray, ...]:
    return tuple(np.ascontiguousarray(a, dtype=float) for a in (
        obs.center, obs.semi_axes, obs.expansion, obs.velocity, obs.growth, obs.exponents, obs.yaw))


class CompiledCycle:
    """IfdsMpcPlanner.rollout + score through ``kernel.rollout_score``."""

    def __init__(self, planner) -> None:
        self.planner = planner
        cfg, env = planner.config, planner.envelope
        self.envelope = envelope_params(env)
        terminal = planner.terminal_critic
        self.critics = _floats(
            CriticParams, horizon=cfg.horizon, w_tracking=cfg.w_tracking, w_obstacle=cfg.w_obstacle,
            w_smooth=cfg.w_smooth, w_terminal=cfg.w_terminal, gamma_safe=cfg.gamma_safe,
            exit_gain=planner.obstacle_critic.exit_gain_m,
            mu_heading=cfg.mu_heading, mu_path_angle=cfg.mu_path_angle, squared=bool(cfg.squared_smoothness),
            nominal_progress=terminal.nominal_progress, w_progress=cfg.w_progress, w_lateral=cfg.w_lateral,
            w_lookahead=cfg.w_lookahead, w_switch=cfg.w_switch,
            bank_margin=cfg.bank_margin_m if cfg.bank_constraint else -1.0)
        self.look_d = np.array(cfg.lookahead_m, dtype=float)
        self.window_half_length = planner.window_half_length
        field = planner.field
        self.river = river_arrays(field.river) if isinstance(field, CenterlineField) else None

    def evaluate(self, state: UAVState, obs: ObstacleArrays, params: Candidates,
                 altitude: Altitude) -> Evaluation | None:
        if self.river is None:
            return None
        cost, low, gamma_now, positions, velocities = kernel.rollout_score(
            state.position, state.velocity, np.ascontiguousarray(params.speed, dtype=float),
            np.ascontiguousarray(params.rho, dtype=float), np.ascontiguousarray(params.sigma, dtype=float),
            np.ascontiguousarray(params.theta, dtype=float), params.switches.astype(float),
            obstacle_arrays(obs), self.look_d, self.river, self.window_half_length,
            field_params(self.planner.field, altitude), self.envelope, self.critics)
        return Evaluation.of(cost, low, len(obs), gamma_now, positions, velocities)
