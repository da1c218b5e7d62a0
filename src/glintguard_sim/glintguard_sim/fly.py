"""``glintguard fly``: the whole pipeline on the wall clock against a MAVLink vehicle.

Perception (the scenario's true obstacles, as the simulation's noise-free
perception) → DFAA → IFDS+MPC planner at 10 Hz → bridge → vehicle (the
project's vehicle simulator, a PX4/ArduPilot SITL, or a real autopilot).

Frames: the autopilot's local frame (ENU once the bridge has converted it) has
its origin at the vehicle's home; the scenario's start point is put there, so
map = local + (start_x, start_y, 0). The mission clock starts when the bridge
reaches ``commanding`` (the vehicle at the survey altitude); obstacles move on
that clock. At the goal the planner stops on purpose and the bridge must hold
by itself: ``hold_after_planner_stop_s`` measures it.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dfaa_altitude.core import DfaaCore
from glintguard_common.camera import CAMERAS
from glintguard_common.state import Setpoint, UAVState, heading_and_path_angle
from glintguard_sim import metrics
from glintguard_sim.campaign import TRAJECTORY_HEADER
from glintguard_sim.closed_loop import SimConfig, make_planner
from glintguard_sim.scenario import Scenario
from ifds_planner.core import CoreConfig, PlannerCore
from sim_bridge.bridge import BridgeConfig, BridgeCore, Phase
from sim_bridge.runtime import BridgeNodeConfig, BridgeRuntime
from sim_bridge.safety import Geofence


@dataclass(frozen=True)
class FlyConfig:
    connect: str
    autopilot: str = "auto"
    allow_arming: bool = True
    system_id: int = 1
    component_id: int = 191  # MAV_COMP_ID_ONBOARD_COMPUTER
    key_file: Path | None = None
    allow_unsigned: bool = False
    engage_timeout_s: float = 120.0
    linger_s: float = 5.0  # after the goal: watch the bridge hold, then the autopilot's hold mode
    dfaa: bool = True


def _geofence(scenario: Scenario, origin: np.ndarray, sim: SimConfig) -> Geofence:
    lo = scenario.river.centerline.min(axis=0) - origin[:2] - 150.0
    hi = scenario.river.centerline.max(axis=0) - origin[:2] + 150.0
    env = sim.envelope
    return Geofence(lo[0], hi[0], lo[1], hi[1], 0.0, env.max_altitude, env.max_speed)


def fly(scenario: Scenario, cfg: FlyConfig, out: Path, sim: SimConfig | None = None, log=print) -> dict:
    sim = sim or SimConfig()
    env = sim.envelope
    out.mkdir(parents=True, exist_ok=True)
    origin = np.array([*scenario.start[:2], 0.0])
    bridge_cfg = BridgeConfig(autopilot=cfg.autopilot, allow_arming=cfg.allow_arming,
                              takeoff_altitude_m=scenario.survey_altitude, ready_timeout_s=cfg.engage_timeout_s,
                              geofence=_geofence(scenario, origin, sim))
    runtime = BridgeRuntime(BridgeNodeConfig(cfg.connect, system_id=cfg.system_id, component_id=cfg.component_id,
                                             key_file=str(cfg.key_file or ""), allow_unsigned=cfg.allow_unsigned,
                                             bridge=bridge_cfg), log=log)
    bridge = runtime.core
    t0 = time.monotonic()
    core = PlannerCore(make_planner("ifds_mpc", scenario, sim), env, CoreConfig(safety_margin_m=sim.safety_margin_m))
    dfaa = DfaaCore(scenario.river, CAMERAS[sim.camera], sim.dfaa_config) if cfg.dfaa else None
    truth = scenario.obstacle_arrays()
    rows, sends = [], []
    mission_start = stop_at = hold_at = math.nan
    next_plan, sent_before = 0.0, 0
    deadline = cfg.engage_timeout_s + scenario.time_limit
    try:
        while True:
            now = time.monotonic() - t0
            status = runtime.poll(now)
            if bridge.sent > sent_before and status.phase == Phase.COMMANDING:
                sends.append(now)
            sent_before = bridge.sent
            if status.phase == Phase.COMMANDING and math.isnan(mission_start):
                mission_start = now
                log(f"fly: mission clock starts ({scenario.family} seed {scenario.seed})")
            lingered = status.phase == Phase.HOLD_MODE and now - bridge.phase_since > cfg.linger_s
            if status.phase in (Phase.FAILED, Phase.RELEASED) or lingered or now > deadline:
                break
            mission_t = now - mission_start
            if not math.isnan(stop_at):
                if status.holding and math.isnan(hold_at):
                    hold_at = now
                if now - stop_at > cfg.linger_s + bridge.config.hold_mode_timeout_s:
                    break
            elif status.phase == Phase.COMMANDING and now >= next_plan:
                next_plan = now + env.dt
                tel = bridge.telemetry  # stamped when its position arrived: a stale one makes the planner hold
                state = UAVState(tel.position_time - mission_start, tel.position + origin, tel.velocity, tel.yaw)
                _, pitch = heading_and_path_angle(state.velocity)
                rows.append([state.t, *state.position, *state.velocity, state.yaw, float(pitch)])
                if np.linalg.norm(state.position[:2] - scenario.goal[:2]) <= scenario.goal_radius:
                    stop_at = now  # the planner stops here; the bridge must hold on its own
                    log("fly: goal reached, planner stopped")
                    continue
                perceived = truth.advanced(mission_t)
                core.on_state(state)
                core.on_obstacles(perceived, mission_t)
                if dfaa is not None:
                    dfaa.on_state(state)
                    dfaa.on_obstacles(perceived, mission_t)
                    core.on_altitude(dfaa.tick(mission_t))
                result = core.tick(mission_t)
                if dfaa is not None:
                    dfaa.on_planner_status(result.status.feasible, result.status.fallback_active)
                sp = result.setpoint
                bridge.set_setpoint(Setpoint(now, sp.position - origin, sp.velocity, sp.yaw), now)
            time.sleep(0.002)
    finally:
        runtime.close()
    return _summarise(scenario, bridge, rows, sends, stop_at, hold_at, out, now)


def _summarise(scenario: Scenario, bridge: BridgeCore, rows: list, sends: list, stop_at: float, hold_at: float,
               out: Path, now: float) -> dict:
    traj = np.array(rows) if rows else np.zeros((0, 9))
    np.savetxt(out / "trajectory.csv", traj, delimiter=",", header=TRAJECTORY_HEADER, comments="", fmt="%.6g")
    obs = scenario.obstacle_arrays()
    reached = not math.isnan(stop_at)
    if len(traj):
        gam = metrics.true_gammas(traj[:, 1:4], traj[:, 0], obs)
        collided = bool(gam.size and np.any(gam <= 1.0))
        min_dist = metrics.min_obstacle_distance(traj[:, 1:4], traj[:, 0], obs)
    else:
        collided, min_dist = False, math.nan
    s = np.array(sends)
    s = s[s <= stop_at] if reached else s
    gaps = np.diff(s) if len(s) > 1 else np.array([math.inf])
    summary = {
        "success": bool(reached and not collided), "collided": collided, "reached_goal": reached,
        "min_obstacle_distance_m": float(min_dist),
        "setpoint_rate_hz": float((len(s) - 1) / (s[-1] - s[0])) if len(s) > 1 else 0.0,
        "max_setpoint_gap_s": float(gaps.max()), "autopilot": bridge.autopilot,
        "mode_sequence": bridge.mode_sequence, "bridge_phase": bridge.phase.value, "reason": bridge.reason,
        "hold_after_planner_stop_s": float(hold_at - stop_at) if reached and not math.isnan(hold_at) else None,
        "flight_time_s": float(traj[-1, 0]) if len(traj) else 0.0, "wall_time_s": float(now),
        "scenario": scenario.family, "seed": scenario.seed,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary
