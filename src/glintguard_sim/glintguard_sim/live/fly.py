"""``glintguard fly``: the whole pipeline on the wall clock against a MAVLink vehicle.

Perception (the scenario's true obstacles, as the simulation's noise-free
perception) → DFAA → IFDS+MPC planner at 10 Hz → bridge → vehicle (the
project's vehicle simulator, a PX4/ArduPilot SITL, or a real autopilot).

Frames: the autopilot's local frame (ENU once the bridge has converted it) has
its origin at the vehicle's home. A generated mission's start point is put there, so
map = local + (start_x, start_y, 0). A geographic mission (``glintguard mission import``) is
placed by its coordinates instead: the bridge reads the autopilot's EKF origin and anchors the
local frame in the mission's map frame (``sim_bridge.anchor``; failed at once when the vehicle is
farther than ``max_distance_m``, and at the engagement timeout without a 3-D fix and an origin), the
vehicle flies a transit leg from wherever it took off to the river's start (``ifds_planner.legs``),
then the survey; the geofence is the water polygon plus a margin, joined to the transit corridor
(``mission.legs``).
A geographic mission is refused before anything is armed at night or with the sun too low
(``Site.refusal``), at its own time or at ``FlyConfig.when`` ("now" for a real flight: the sun and
its terrain shadows are then the wall clock's). Its perception is the shadow predictor on the
site's DSM shadows (the world raster), as in the physical family; the autopilot's reported fixes
(GLOBAL_POSITION_INT, from the first, on the mission clock: negative before it starts) are written
as ``track.csv`` and the GIS outputs (``mission.flight_map``).

The mission clock starts when the bridge reaches ``commanding`` (the vehicle at the survey altitude);
obstacles move on that clock. At the goal the planner stops on purpose and the bridge must hold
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
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from dfaa_altitude.core import DfaaCore
from dfaa_altitude.kernel import warm_up as dfaa_warm_up
from glintguard_common.camera import CAMERAS
from glintguard_common.state import Setpoint, UAVState, heading_and_path_angle
from glintguard_common.vehicle_model import CALIBRATED, matched_envelope, planner_margins
from glintguard_sim.experiments.campaign import TRAJECTORY_HEADER
from glintguard_sim.flight.closed_loop import PREDICTOR_EVERY, Episode, SimConfig, make_planner, predicted_shadows
from glintguard_sim.live.calibrate import save
from glintguard_sim.mission import flight_map, legs
from glintguard_sim.world.scenario import Scenario
from glintguard_sim.world.truth import truth_of
from ifds_planner.core import PlannerCore
from ifds_planner.legs import ARRIVAL_M, LegPlanner
from ifds_planner.warm import warm_up
from shadow_predictor.site import parse_when
from sim_bridge.bridge import BridgeConfig, BridgeCore, Phase
from sim_bridge.params import speed_limits
from sim_bridge.runtime import BridgeLoop, BridgeNodeConfig, BridgeRuntime
from sim_bridge.safety import Geofence

# The target stream's bound, held by the tests of every flight: 20 Hz (BridgeLoop), never two beats in a row
# missed (a gap under three periods). One beat late is the scheduler of a loaded machine (2 cores beside
# the SITLs); the autopilots' own limits are far above it: PX4 leaves offboard below 2 Hz, and the bridge
# sets ArduPilot's GUID_TIMEOUT to 1 s.
MAX_TARGET_GAP_S = 0.15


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
    max_distance_m: float = 1000.0  # a geographic mission farther than this from the vehicle is refused
    when: str = ""  # a geographic mission's sun: "" its own time, "now" the wall clock, or an ISO 8601 time


def _geofence(scenario: Scenario, origin: np.ndarray, sim: SimConfig) -> Geofence:
    lo = scenario.river.centerline.min(axis=0) - origin[:2] - 150.0
    hi = scenario.river.centerline.max(axis=0) - origin[:2] + 150.0
    env = sim.envelope
    return Geofence(lo[0], hi[0], lo[1], hi[1], 0.0, env.max_altitude, env.max_speed)


def _matched(sim: SimConfig, bridge: BridgeCore) -> SimConfig:
    """``sim`` with the envelope matched to the engaged autopilot's model and reported limits, and the
    margins its tracking-error budget asks for (``vehicle_model.planner_margins``)."""
    model = CALIBRATED[bridge.autopilot]
    limits = speed_limits(bridge.autopilot, bridge.params.values if bridge.params else {})
    model = replace(model, **{k: min(v, getattr(model, k)) for k, v in limits.items()})
    margin, replan = planner_margins(bridge.autopilot)
    return replace(sim, vehicle="point_mass", envelope=matched_envelope(sim.envelope, model), safety_margin_m=margin,
                   replan_distance_m=replan)


def fly(scenario: Scenario, cfg: FlyConfig, out: Path, sim: SimConfig | None = None, log=print) -> dict:
    sim = sim or SimConfig(vehicle="point_mass")
    env = sim.envelope
    out.mkdir(parents=True, exist_ok=True)
    site = scenario.site
    if site is None and cfg.when:
        raise ValueError("--when sets a geographic mission's sun (glintguard mission import); a generated "
                         "mission's shadows are its scenario's own")
    if site is not None and cfg.when:
        scenario = at_time(scenario, datetime.now(UTC) if cfg.when == "now" else parse_when(cfg.when))
        site = scenario.site
    if site is not None and not cfg.when and abs((site.time - datetime.now(UTC)).total_seconds()) > 3600.0:
        log(f"fly: the sun and shadows are those of the mission's time {site.when}, not now (--when now for a "
            "real flight)")
    refusal = site.refusal() if site is not None else ""
    if refusal:
        log(f"fly: refused: {refusal}")
        return _refused(out, refusal)
    origin = np.array([*scenario.start[:2], 0.0])
    fence = _geofence(scenario, origin, sim) if site is None else \
        legs.geofence(scenario, env.max_altitude, env.max_speed)
    bridge_cfg = BridgeConfig(autopilot=cfg.autopilot, allow_arming=cfg.allow_arming,
                              takeoff_altitude_m=scenario.survey_altitude, ready_timeout_s=cfg.engage_timeout_s,
                              geofence=fence)
    runtime = BridgeRuntime(BridgeNodeConfig(cfg.connect, system_id=cfg.system_id, component_id=cfg.component_id,
                                             key_file=str(cfg.key_file or ""), allow_unsigned=cfg.allow_unsigned,
                                             map_origin=tuple(origin[:2]), bridge=bridge_cfg), log=log,
                            anchor=legs.anchor(scenario, cfg.max_distance_m) if site else None)
    bridge = runtime.core
    bridge.sent_log = []
    if sim.mpc.compiled:  # compile the kernels now, not while the vehicle waits for targets
        warm_up()
    if cfg.dfaa and sim.dfaa_config.width.compiled:
        dfaa_warm_up()
    predictor = predicted_shadows(scenario, sim)
    t0 = time.monotonic()
    core = None
    dfaa = DfaaCore(scenario.river, CAMERAS[sim.camera], sim.dfaa_config) if cfg.dfaa else None
    truth = scenario.obstacle_arrays()
    rows, tel_rows, geo_rows, plan_s, fallbacks = [], [], [], [], 0
    last_tel = last_geo = -math.inf
    mission_start = stop_at = hold_at = survey_from = math.nan
    next_plan, ticks = 0.0, 0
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
            if tel is not None and tel.global_time != last_geo and math.isfinite(tel.latitude):
                last_geo = tel.global_time  # every fix from the first: the take-off and climb too
                geo_rows.append((now, tel.latitude, tel.longitude, tel.altitude_amsl, int(_leg(core) == "survey")))
            if status.phase == Phase.COMMANDING and math.isnan(mission_start):
                mission_start = now
                with loop.lock:
                    bridge.sent_log.clear()  # targets.csv and telemetry.csv cover the mission
                    sim = _matched(sim, bridge)
                    bridge.config = replace(bridge.config, target_lead_s=CALIBRATED[bridge.autopilot].delay_s)
                    origin = bridge.map_offset.copy()  # a geographic mission's: where the anchoring put it
                env = sim.envelope
                core = _core(scenario, sim, log)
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
                if _leg(core) != "transit" and \
                        np.linalg.norm(state.position[:2] - scenario.goal[:2]) <= scenario.goal_radius:
                    stop_at = now  # the planner stops here; the bridge must hold on its own
                    log("fly: goal reached, planner stopped")
                    continue
                if predictor is not None:
                    if ticks % PREDICTOR_EVERY == 0:
                        predictor.update(mission_t, state.position, state.yaw)
                    perceived = predictor.at(mission_t)
                else:
                    perceived = truth.advanced(mission_t)
                ticks += 1
                core.on_obstacles(perceived, mission_t)
                core.on_state(state)
                surveying = _leg(core) == "survey"
                if surveying and math.isnan(survey_from):
                    survey_from = mission_t
                if dfaa is not None and surveying:
                    dfaa.on_state(state)
                    dfaa.on_obstacles(perceived, mission_t)
                    core.on_altitude(dfaa.tick(mission_t))
                result = core.tick(mission_t)
                plan_s.append(result.status.step_time_s)
                fallbacks += result.status.fallback_active
                if dfaa is not None and surveying:
                    dfaa.on_planner_status(result.status.feasible, result.status.fallback_active)
                sp = result.setpoint
                with loop.lock:
                    bridge.set_setpoint(Setpoint(now, sp.position - origin, sp.velocity, sp.yaw), now)
    finally:
        loop.stop()
        runtime.close()
    targets, _ = save(out, bridge.sent_log, tel_rows, origin)  # local ENU → map
    summary = _summarise(scenario, bridge, rows, list(targets[:, 0]), stop_at, hold_at, out, now)
    if site is not None:
        geo = np.array(geo_rows).reshape(-1, 5)
        geo[:, 0] -= mission_start if math.isfinite(mission_start) else now  # on the mission clock
        summary.update(flight_map.report(scenario, out, geo, targets, survey_from))
    if len(rows) > 1:  # the campaign's metrics of the flown trajectory (docs/metrics.md)
        traj = np.array(rows)
        episode = Episode(scenario, "ifds_mpc", traj[:, 0], traj[:, 1:4], traj[:, 4:7], traj[:, 7],
                          np.array(plan_s or [0.0]), fallbacks, summary["reached_goal"], sim,
                          np.full((len(traj), 3), np.nan))
        summary = {**episode.metrics(), **summary}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


def _leg(core: PlannerCore | LegPlanner | None) -> str:
    """"waiting" before the mission clock, "survey" for a generated mission's core, else the geographic
    mission's leg."""
    return "waiting" if core is None else getattr(core, "leg", "survey")


def at_time(scenario: Scenario, when: datetime) -> Scenario:
    """A geographic mission flown at ``when``: the site's time, and the world's sun (its terrain shadows)."""
    site = replace(scenario.site, when=when.isoformat())
    return replace(scenario, site=site, world=replace(scenario.world, sun=site.sun(), utc=when.astimezone(UTC)
                                                      .isoformat()))


def _planner(leg: Scenario, sim: SimConfig) -> PlannerCore:
    return PlannerCore(make_planner("ifds_mpc", leg, sim), sim.envelope, sim.core_config())


def _core(scenario: Scenario, sim: SimConfig, log) -> PlannerCore | LegPlanner:
    """The survey's planner core; a geographic mission's transit leg first."""
    if scenario.site is None:
        return _planner(scenario, sim)
    return LegPlanner(lambda r, g: _planner(replace(scenario, river=r, goal=np.array([*g, 0.0])), sim),
                      scenario.river, tuple(scenario.goal[:2]), scenario.start[:2], ARRIVAL_M,
                      lambda line: log(f"fly: {line}"))


def _refused(out: Path, reason: str) -> dict:
    summary = {"success": False, "collided": False, "reached_goal": False, "refused": reason,
               "bridge_phase": "not started", "reason": reason}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary


def _summarise(scenario: Scenario, bridge: BridgeCore, rows: list, sends: list, stop_at: float, hold_at: float,
               out: Path, now: float) -> dict:
    traj = np.array(rows) if rows else np.zeros((0, 9))
    np.savetxt(out / "trajectory.csv", traj, delimiter=",", header=TRAJECTORY_HEADER, comments="", fmt="%.6g")
    reached = not math.isnan(stop_at)
    collided, min_dist = truth_of(scenario).flight(traj[:, 1:4], traj[:, 0]) if len(traj) else (False, math.nan)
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
    return summary
