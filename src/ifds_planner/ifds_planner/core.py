"""The planner node core: latest inputs in, one setpoint per 10 Hz tick out (no ROS).

Safe fallbacks, never an exception out of ``tick`` and never a NaN setpoint:
* no valid state yet → no setpoint (nothing to hold);
* a state older than the tick (telemetry latency, the tick's own phase) is moved on at its
  velocity to the tick's time before planning, so the plan starts where the vehicle is now;
* state older than ``state_timeout_s`` or the planner raising → hold: the
  last valid position with zero velocity, status mode "hold";
* obstacles older than ``obstacle_timeout_s`` are dropped with a warning in
  the status message (the river itself is still tracked);
* every setpoint is clamped to the flight envelope (speed, flight-path
  angle, altitude).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from glintguard_common.river import River
from glintguard_common.state import AltitudeCommand, FlightEnvelope, Setpoint, UAVState
from glintguard_common.superellipsoid import ObstacleArrays
from ifds_planner.legs import ARRIVAL_M, LegPlanner
from ifds_planner.mpc import IfdsMpcPlanner, MPCConfig
from ifds_planner.plan import Planner, PlannerStatus, PlanResult
from ifds_planner.reference import CenterlineField


@dataclass(frozen=True)
class CoreConfig:
    safety_margin_m: float = 6.0
    state_timeout_s: float = 0.5
    obstacle_timeout_s: float = 1.0
    replan_distance_m: float = 5.0  # plan on from the last setpoint's trajectory while the vehicle is this close
    # α of a constant-gain filter on each obstacle's centre, by id (1: off). For detections without a tracker:
    # the centre predicted along the reported velocity, then ĉ ← ĉ + α·(z − ĉ)
    centre_filter_gain: float = 1.0

    def __post_init__(self) -> None:
        if self.safety_margin_m < 0 or self.state_timeout_s <= 0 or self.obstacle_timeout_s <= 0:
            raise ValueError("safety_margin_m must be >= 0 and the timeouts positive")
        if not 0 < self.centre_filter_gain <= 1:
            raise ValueError("centre_filter_gain must be in (0, 1]")
        if self.replan_distance_m < 0:
            raise ValueError("replan_distance_m must be >= 0 (0: always plan from the measured state)")


class PlannerCore:
    def __init__(self, planner: Planner, envelope: FlightEnvelope, config: CoreConfig | None = None) -> None:
        self.planner = planner
        self.envelope = envelope
        self.config = config or CoreConfig()
        self.state: UAVState | None = None
        self.obstacles = ObstacleArrays.from_obstacles([])
        self.obstacles_stamp = -math.inf
        self.altitude: AltitudeCommand | None = None
        self.reference: Setpoint | None = None  # the last setpoint: where the plan has the vehicle at its t
        self._centres: dict[int, tuple[np.ndarray, float]] = {}  # filtered centre and stamp per obstacle id

    def on_state(self, state: UAVState) -> None:
        self.state = state

    def on_obstacles(self, obstacles: ObstacleArrays, stamp: float) -> None:
        """Obstacles described at time ``stamp`` (their motion model starts there), their centres filtered
        by id when ``centre_filter_gain`` < 1. Only this message's ids are kept, so an id that leaves (and
        one last seen over ``obstacle_timeout_s`` ago) starts afresh, and the memory stays bounded."""
        gain = self.config.centre_filter_gain
        if gain < 1:
            centres, kept = obstacles.center.copy(), {}
            for k, oid in enumerate(obstacles.ids.tolist()):
                last = self._centres.get(oid)
                if last is not None and 0 <= stamp - last[1] <= self.config.obstacle_timeout_s:
                    predicted = last[0] + obstacles.velocity[k] * (stamp - last[1])
                    centres[k] = predicted + gain * (centres[k] - predicted)
                kept[oid] = (centres[k].copy(), stamp)
            self._centres = kept
            obstacles = obstacles.with_centers(centres)
        self.obstacles, self.obstacles_stamp = obstacles, stamp

    def on_altitude(self, command: AltitudeCommand | None) -> None:
        """DFAA's latest command (None: DFAA off, hold the survey altitude). Targets outside
        the envelope are clamped into it."""
        if command is not None:
            target = self.envelope.clamp_altitude(command.target_altitude)
            command = replace(command, target_altitude=target)
        self.altitude = command

    def input_stamps(self) -> tuple[float, float, float]:
        """Stamps of the state, obstacles and altitude command the next tick uses (−inf: none), for
        planner/status: a replay can then give each tick exactly the inputs the live node had."""
        return (self.state.t if self.state else -math.inf, self.obstacles_stamp,
                self.altitude.t if self.altitude else -math.inf)

    def retune(self, mpc: MPCConfig) -> None:
        """New IFDS+MPC tuning from the next cycle (the passing sides are re-learnt)."""
        if not isinstance(self.planner, IfdsMpcPlanner):
            raise TypeError("only the IFDS+MPC planner has an MPC tuning")
        self.planner = IfdsMpcPlanner(self.planner.field, self.envelope, mpc)

    def tick(self, now: float) -> PlanResult | None:
        state = self.state
        if state is None:
            return None
        if now - state.t > self.config.state_timeout_s:
            return self._hold(state, now, f"state is {now - state.t:.2f} s old")
        if now > state.t:
            state = UAVState(now, state.position + state.velocity * (now - state.t), state.velocity, state.yaw)
        state = self._plan_start(state)
        message = ""
        obs = self.obstacles
        if len(obs) and state.t - self.obstacles_stamp > self.config.obstacle_timeout_s:
            obs, message = ObstacleArrays.from_obstacles([]), "obstacles stale, ignored"
        elif len(obs):
            obs = obs.advanced(state.t - self.obstacles_stamp).with_margin(self.config.safety_margin_m)
        try:
            result = self.planner.plan(state, obs, self.altitude)
        except (ValueError, FloatingPointError, np.linalg.LinAlgError) as err:
            return self._hold(state, now, f"planner error: {err}")
        sp = result.setpoint
        vel = self.envelope.clamp_velocity(sp.velocity)
        pos = np.array([*sp.position[:2], self.envelope.clamp_altitude(float(sp.position[2]))])
        status = result.status
        if message:
            status = PlannerStatus(status.mode, status.feasible, status.fallback_active, status.step_time_s,
                                   status.candidates, status.best_cost, message)
        self.reference = Setpoint(sp.t, pos, vel, sp.yaw, sp.yaw_rate)
        return PlanResult(self.reference, status, result.predicted_path)

    def _plan_start(self, measured: UAVState) -> UAVState:
        """Where the plan starts: on the last setpoint's trajectory while the vehicle tracks it within
        ``replan_distance_m``, else the measured state. Re-planning from the measured velocity of a
        vehicle that lags its targets (a real autopilot's loops) would only ever ask one step of
        turn ahead of it, and the turn it flies would be its loops' slow response, not the plan's."""
        ref, d = self.reference, self.config.replan_distance_m
        if ref is None or d <= 0 or not 0 <= measured.t - ref.t + self.envelope.dt <= self.config.state_timeout_s:
            return measured
        position = ref.position + ref.velocity * (measured.t - ref.t)
        if np.linalg.norm(position - measured.position) > d:
            return measured
        return UAVState(measured.t, position, ref.velocity, ref.yaw)

    def _hold(self, state: UAVState, now: float, why: str) -> PlanResult:
        pos = np.array([*state.position[:2], self.envelope.clamp_altitude(float(state.position[2]))])
        sp = Setpoint(now + self.envelope.dt, pos, np.zeros(3), state.yaw)
        self.reference = None
        return PlanResult(sp, PlannerStatus("hold", False, True, 0.0, 0, math.inf, why), pos[None])


@dataclass(frozen=True)
class PlannerNodeConfig:
    """The planner node's parameters (glintguard_bringup/config/ifds_planner.yaml)."""

    DYNAMIC: ClassVar[tuple[str, ...]] = ("mpc.",)  # tuning may change in flight; the rest is flight-critical
    mission_file: str = ""  # mission JSON with the river (``glintguard scenario`` writes one)
    survey_altitude: float = 100.0
    rate_hz: float = 10.0
    envelope: FlightEnvelope = field(default_factory=FlightEnvelope)
    mpc: MPCConfig = field(default_factory=MPCConfig)
    core: CoreConfig = field(default_factory=CoreConfig)


def build_planner_core(cfg: PlannerNodeConfig, river: River | None = None,
                       goal: tuple[float, float] | None = None, log=print) -> PlannerCore | LegPlanner:
    """IFDS+MPC over the mission's river and towards its goal (or ``river`` and ``goal``), in its node core;
    a geographic mission (one with a site, flown from wherever the vehicle took off) gets its transit leg
    first (``ifds_planner.legs``)."""
    start = None
    if river is None:
        river, goal = River.from_mission(cfg.mission_file), River.mission_goal(cfg.mission_file)
        start = River.mission_start(cfg.mission_file, geographic_only=True)
    env = cfg.envelope

    def make(r: River, g: tuple[float, float] | None) -> PlannerCore:
        field_ = CenterlineField(r, env.cruise_speed, env.clamp_altitude(cfg.survey_altitude), goal=g)
        return PlannerCore(IfdsMpcPlanner(field_, env, cfg.mpc), env, cfg.core)

    return make(river, goal) if start is None else LegPlanner(make, river, goal, np.array(start), ARRIVAL_M, log)
