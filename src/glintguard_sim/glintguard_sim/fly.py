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

The planner flies what the autopilot can follow: its envelope is matched
(``vehicle_model.matched_envelope``) to that autopilot's calibrated response, capped by the
limits the vehicle reported at engagement (``sim_bridge.params.speed_limits``); the bridge's
targets lead by the fitted response delay; the state is moved on from its telemetry stamp to the
planning time (``PlannerCore``). ``targets.csv`` (every target sent) and ``telemetry.csv``
(every position received) of the mission are written beside the trajectory, for the model's
validation (``glintguard calibrate --fit ... --validate DIR``).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from dfaa_altitude.core import DfaaCore
from glintguard_common.camera import CAMERAS
from glintguard_common.state import Setpoint, UAVState, heading_and_path_angle
from glintguard_common.vehicle_model import CALIBRATED, matched_envelope
from glintguard_sim import metrics
from glintguard_sim.calibrate import save
from glintguard_sim.campaign import TRAJECTORY_HEADER
from glintguard_sim.closed_loop import Episode, SimConfig, make_planner
from glintguard_sim.scenario import Scenario
from ifds_planner.core import CoreConfig, PlannerCore
from sim_bridge.bridge import BridgeConfig, BridgeCore, Phase
from sim_bridge.params import speed_limits
from sim_bridge.runtime import BridgeLoop, BridgeNodeConfig, BridgeRuntime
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
    max_flight_s: float = math.inf  # end the mission after this long (a short test flight)


def _geofence(scenario: Scenario, origin: np.ndarray, sim: SimConfig) -> Geofence:
    lo = scenario.river.centerline.min(axis=0) - origin[:2] - 150.0
    hi = scenario.river.centerline.max(axis=0) - origin[:2] + 150.0
    env = sim.envelope
    return Geofence(lo[0], hi[0], lo[1], hi[1], 0.0, env.max_altitude, env.max_speed)


def _matched(sim: SimConfig, bridge: BridgeCore) -> SimConfig:
    """``sim`` with the envelope matched to the engaged autopilot's model and reported limits."""
    model = CALIBRATED[bridge.autopilot]
    limits = speed_limits(bridge.autopilot, bridge.params.values if bridge.params else {})
    model = replace(model, **{k: min(v, getattr(model, k)) for k, v in limits.items()})
    return replace(sim, vehicle="point_mass", envelope=matched_envelope(sim.envelope, model))


def fly(scenario: Scenario, cfg: FlyConfig, out: Path, sim: SimConfig | None = None, log=print) -> dict:
    sim = sim or SimConfig(vehicle="point_mass")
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
    bridge.sent_log = []
    t0 = time.monotonic()
    core = None
    dfaa = DfaaCore(scenario.river, CAMERAS[sim.camera], sim.dfaa_config) if cfg.dfaa else None
    truth = scenario.obstacle_arrays()
    rows, tel_rows, last_tel, plan_s, fallbacks = [], [], -math.inf, [], 0
    mission_start = stop_at = hold_at = math.nan
    next_plan = 0.0
    deadline = cfg.engage_timeout_s + scenario.time_limit
    loop = BridgeLoop(runtime, lambda: time.monotonic() - t0)
    loop.start()
    try:
        while True:
            time.sleep(0.002)
            now = time.monotonic() - t0
            with loop.lock:  # a snapshot of the bridge; planning happens outside the lock
                status = bridge.status(now)
                tel = bridge.telemetry
                if tel is not None:
                    tel = replace(tel, position=None if tel.position is None else tel.position.copy())
            if not math.isnan(mission_start) and tel.position_time != last_tel:
                last_tel = tel.position_time
                tel_rows.append((tel.position_time, tel.boot_s, *tel.position, *tel.velocity))
            if status.phase == Phase.COMMANDING and math.isnan(mission_start):
                mission_start = now
                with loop.lock:
                    bridge.sent_log.clear()  # targets.csv and telemetry.csv cover the mission
                    sim = _matched(sim, bridge)
                    bridge.config = replace(bridge.config, target_lead_s=CALIBRATED[bridge.autopilot].delay_s)
                env = sim.envelope
                core = PlannerCore(make_planner("ifds_mpc", scenario, sim), env,
                                   CoreConfig(safety_margin_m=sim.safety_margin_m))
                log(f"fly: mission clock starts ({scenario.family} seed {scenario.seed}); envelope matched to "
                    f"{bridge.autopilot}: cruise {env.cruise_speed:.1f} m/s, max {env.max_speed:.1f} m/s, "
                    f"{env.max_acceleration:.1f} m/s², turn {env.max_turn_rate:.2f} rad/s")
            lingered = status.phase == Phase.HOLD_MODE and now - bridge.phase_since > cfg.linger_s
            mission_t = now - mission_start
            if status.phase in (Phase.FAILED, Phase.RELEASED) or lingered or now > deadline \
                    or mission_t > cfg.max_flight_s:
                break
            if not math.isnan(stop_at):
                if status.holding and math.isnan(hold_at):
                    hold_at = now
                if now - stop_at > cfg.linger_s + bridge.config.hold_mode_timeout_s:
                    break
            elif status.phase == Phase.COMMANDING and now >= next_plan:
                next_plan = now + env.dt
                # stamped when its position arrived: moved on to now by the core; a stale one makes it hold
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
                plan_s.append(result.status.step_time_s)
                fallbacks += result.status.fallback_active
                if dfaa is not None:
                    dfaa.on_planner_status(result.status.feasible, result.status.fallback_active)
                sp = result.setpoint
                with loop.lock:
                    bridge.set_setpoint(Setpoint(now, sp.position - origin, sp.velocity, sp.yaw), now)
    finally:
        loop.stop()
        runtime.close()
    targets, _ = save(out, bridge.sent_log, tel_rows, origin)  # local ENU → map
    summary = _summarise(scenario, bridge, rows, list(targets[:, 0]), stop_at, hold_at, out, now)
    if len(rows) > 1:  # the campaign's metrics of the flown trajectory (docs/metrics.md)
        traj = np.array(rows)
        episode = Episode(scenario, "ifds_mpc", traj[:, 0], traj[:, 1:4], traj[:, 4:7], traj[:, 7],
                          np.array(plan_s or [0.0]), fallbacks, summary["reached_goal"], sim,
                          np.full((len(traj), 3), np.nan))
        summary = {**episode.metrics(), **summary}
        (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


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
        "link_round_trip_ms": float(np.median(bridge.round_trips) * 1e3) if bridge.round_trips else None,
        "vehicle_parameters": dict(bridge.params.values) if bridge.params else {},
        "mode_sequence": bridge.mode_sequence, "bridge_phase": bridge.phase.value, "reason": bridge.reason,
        "hold_after_planner_stop_s": float(hold_at - stop_at) if reached and not math.isnan(hold_at) else None,
        "flight_time_s": float(traj[-1, 0]) if len(traj) else 0.0, "wall_time_s": float(now),
        "scenario": scenario.family, "seed": scenario.seed,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary
