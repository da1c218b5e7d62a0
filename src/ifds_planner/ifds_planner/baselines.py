"""Baselines of the paper's §4.2: PID lateral tracking with simple avoidance, and IFDS only.

PID: course χ = χ_path − sat(Kp·e + Ki·∫e + Kd·ė) on the cross-track error e
of the river centerline (turned onto the goal near the end, as the planners'
reference field is), plus the "simple obstacle avoidance" rule: the
current course is probed out to the warning range; when a probe point falls
inside a perceived obstacle at the time the UAV would get there, a steering
bias away from that obstacle's centre, growing as the hit gets closer, is
added and the speed is scaled down with the hit distance. The integrator is
frozen while avoiding. Gains and ranges: see docs/baselines.md for the tuning.

IFDS only: the same IFDS field as the planner with fixed ρ₀, σ₀ and each
obstacle's natural (then remembered) side, followed one step at a time: the
MPC machinery with one candidate and a one-step window; when that step would
enter an expanded obstacle it flies the best-clearance step at 0.5·V0.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from glintguard_common.state import FlightEnvelope, Setpoint, UAVState
from glintguard_common.superellipsoid import ObstacleArrays, gamma
from ifds_planner.mpc import IfdsMpcPlanner, MPCConfig, obstacle_on_left
from ifds_planner.plan import PlannerStatus, PlanResult
from ifds_planner.reference import Altitude, CenterlineField


@dataclass(frozen=True)
class PIDConfig:
    kp: float = 0.0075  # [rad/m]     tuned on the calibrated vehicle: docs/baselines.md
    ki: float = 0.0  # [rad/(m·s)]
    kd: float = 0.0  # [rad·s/m]
    max_correction: float = 1.0  # [rad]
    integral_limit: float = 200.0  # [m·s]
    warning_range_m: float = 30.0
    probes: int = 12
    avoid_gain: float = 0.8  # [rad] steering bias at zero hit distance
    min_speed_scale: float = 0.5

    def __post_init__(self) -> None:
        if min(self.kp, self.ki, self.kd) < 0 or self.warning_range_m <= 0 or self.probes < 1:
            raise ValueError("PID gains must be >= 0, warning range and probes positive")
        if not 0 < self.min_speed_scale <= 1:
            raise ValueError("min_speed_scale must be in (0, 1]")


class PidPlanner:
    name = "pid"

    def __init__(self, field: CenterlineField, envelope: FlightEnvelope, config: PIDConfig | None = None) -> None:
        self.field = field
        self.envelope = envelope
        self.config = config or PIDConfig()
        self.reset()

    def reset(self) -> None:
        self._integral = 0.0
        self._last_error: float | None = None

    def _probe(self, state: UAVState, course: float, obs: ObstacleArrays) -> tuple[float, float]:
        """(hit distance or inf, steering sign) along ``course``."""
        if len(obs) == 0:
            return np.inf, 0.0
        c = self.config
        d = np.linspace(c.warning_range_m / c.probes, c.warning_range_m, c.probes)
        pts = state.position + d[:, None] * np.array([np.cos(course), np.sin(course), 0.0])
        centers, axes = obs.at(d / self.envelope.cruise_speed)
        inside = gamma(pts, obs, center=centers, axes=axes) <= 1.0  # (P, K)
        if not inside.any():
            return np.inf, 0.0
        i, k = np.argwhere(inside)[0]
        heading = np.array([np.cos(course), np.sin(course), 0.0])
        left = obstacle_on_left(state.position, heading, obs.center[k:k + 1])[0]
        return float(d[i]), (-1.0 if left else 1.0)

    def plan(self, state: UAVState, obstacles: ObstacleArrays,
             altitude: Altitude = None) -> PlanResult:
        t0 = time.perf_counter()
        c, env = self.config, self.envelope
        proj = self.field.river.project(state.position)
        e = float(proj.lateral)
        de = 0.0 if self._last_error is None else (e - self._last_error) / env.dt
        self._last_error = e
        path_course = float(np.arctan2(proj.tangent[1], proj.tangent[0]))
        speed = np.hypot(*state.velocity[:2])
        course_now = float(np.arctan2(state.velocity[1], state.velocity[0])) if speed > 0.5 else path_course
        hit, sign = self._probe(state, course_now, obstacles)
        avoiding = np.isfinite(hit)
        if not avoiding:
            self._integral = float(np.clip(self._integral + e * env.dt, -c.integral_limit, c.integral_limit))
        correction = np.clip(c.kp * e + c.ki * self._integral + c.kd * de, -c.max_correction, c.max_correction)
        tracking = path_course - correction
        toward = self.field.toward_goal(state.position, proj, np.array([np.cos(tracking), np.sin(tracking)]))
        course = float(np.arctan2(toward[1], toward[0]))
        scale = 1.0
        if avoiding:
            closeness = 1.0 - hit / c.warning_range_m
            course = course_now + sign * c.avoid_gain * max(closeness, 0.1)
            scale = max(c.min_speed_scale, hit / c.warning_range_m)
        ref = self.field(state.position[None], altitude=altitude, projection=proj.batch_of_one())[0]
        vz = ref[2]
        vh = np.sqrt(max((env.cruise_speed * scale) ** 2 - vz**2, 0.0))
        vel = np.array([vh * np.cos(course), vh * np.sin(course), vz])
        sp = Setpoint(state.t + env.dt, state.position + vel * env.dt, vel, float(course))
        status = PlannerStatus("avoid" if avoiding else "track", True, False, time.perf_counter() - t0)
        return PlanResult(sp, status, np.array([state.position, sp.position]))


@dataclass(frozen=True)
class IFDSConfig:
    """The IFDS-only baseline's fixed parameters (tuned: docs/baselines.md)."""

    rho: float = 1.5
    sigma: float = 2.0

    def __post_init__(self) -> None:
        if self.rho <= 0 or self.sigma <= 0:
            raise ValueError("rho and sigma must be positive")


def ifds_only_planner(field: CenterlineField, envelope: FlightEnvelope,
                      config: IFDSConfig | None = None) -> IfdsMpcPlanner:
    """Reactive IFDS: fixed ρ, σ, natural side, one-step window, no optimisation, and the heading
    fallback (the escape manoeuvre and the survival map look seconds ahead: not reactive). From inside a margin
    its one step need only get no deeper: the MPC's exit rule (``MPCConfig.exit_speed_m_s``) costs this
    planner, which has no other candidate to take, a dense seed (docs/baselines.md)."""
    config = config or IFDSConfig()
    mpc = replace(MPCConfig(), horizon=1, rho=config.rho, sigma=config.sigma, escape=False, exit_speed_m_s=0.0,
                  viability_horizon_s=0.0)
    planner = IfdsMpcPlanner(field, envelope, mpc, optimise=False)
    planner.name = "ifds"
    return planner
