"""``glintguard record`` and ``glintguard replay``: simulated missions as rosbag2 (MCAP) bags.

record: one simulated flight (IFDS+MPC with DFAA, the campaign's closed loop)
with every topic of the graph written at each control step — odometry,
obstacles (as perceived, before the planner's margin), markers (2 Hz),
altitude commands, setpoints, predicted paths, planner status — and the
scenario as ``scenario.json`` beside the bag's metadata (the river the nodes
are configured with).

replay: each node core gets the recorded inputs it subscribes to, in
timestamp order — the planner core odometry, obstacles and altitude commands,
ticked at every recorded odometry time (its 10 Hz timer); the DFAA core
odometry, obstacles and the recorded planner status — and their outputs go to
a new bag under the same topic names. The shadow predictor is not replayed:
in the super-ellipsoid families its output is the recorded input itself.
"""

from __future__ import annotations

from itertools import groupby
from pathlib import Path

import numpy as np

from dfaa_altitude.core import DfaaCore
from glintguard_common import ros_convert as rc
from glintguard_common.camera import CAMERAS
from glintguard_common.topics import ALTITUDE, MARKERS, OBSTACLES, ODOM, PATH, SETPOINT, STATUS
from glintguard_sim.bags import BagWriter, read_bag, rosbags_types
from glintguard_sim.closed_loop import SimConfig, make_planner, run_episode
from glintguard_sim.scenario import Scenario
from ifds_planner.core import CoreConfig, PlannerCore

RECORDED = (ODOM, OBSTACLES, MARKERS, ALTITUDE, SETPOINT, PATH, STATUS)
MARKER_EVERY = 5  # control steps per MarkerArray (2 Hz)


def record(scenario: Scenario, out: Path, cfg: SimConfig | None = None) -> dict:
    cfg = cfg or SimConfig()
    if out.exists():
        raise FileExistsError(f"{out} exists: a bag is never overwritten")
    types, dt = rosbags_types(), cfg.envelope.dt
    horizon = cfg.mpc.horizon * dt
    writer = BagWriter(out, RECORDED)
    steps = [0]

    def on_step(state, perceived, command, result) -> None:
        t = state.t
        writer.write(ODOM, t, rc.state_to_odometry(state, types))
        writer.write(OBSTACLES, t, rc.obstacles_to_msg(perceived, t, horizon, types))
        if steps[0] % MARKER_EVERY == 0:
            writer.write(MARKERS, t, rc.obstacle_markers(perceived, t, horizon, types))
        if command is not None:
            writer.write(ALTITUDE, t, rc.altitude_to_msg(command, types))
        writer.write(SETPOINT, t, rc.setpoint_to_msg(result.setpoint, types))
        writer.write(PATH, t, rc.path_to_msg(result.predicted_path, t, dt, types))
        writer.write(STATUS, t, rc.status_to_msg(result.status, t, types))
        steps[0] += 1

    try:
        episode = run_episode(scenario, "ifds_mpc", cfg, on_step)
    finally:
        writer.close()
    scenario.save(out / "scenario.json")
    return {"messages": writer.count, "steps": steps[0], **episode.metrics()}


def replay(bag: Path, out: Path, cfg: SimConfig | None = None) -> dict:
    cfg = cfg or SimConfig()
    if out.exists():
        raise FileExistsError(f"{out} exists: a bag is never overwritten")
    scenario = Scenario.load(bag / "scenario.json")
    types, env = rosbags_types(), cfg.envelope
    planner = PlannerCore(make_planner("ifds_mpc", scenario, cfg), env, CoreConfig(safety_margin_m=cfg.safety_margin_m))
    dfaa = DfaaCore(scenario.river, CAMERAS[cfg.camera], cfg.dfaa_config)
    writer = BagWriter(out, (SETPOINT, PATH, STATUS, ALTITUDE))
    ticks = errors = 0
    try:
        for t, group in groupby(read_bag(bag), key=lambda item: item[1]):
            odom_seen = False
            for topic, _, msg in group:
                try:
                    if topic == ODOM.name:
                        state = rc.odometry_to_state(msg)
                        planner.on_state(state)
                        dfaa.on_state(state)
                        odom_seen = True
                    elif topic == OBSTACLES.name:
                        obs, stamp, _ = rc.msg_to_obstacles(msg)
                        planner.on_obstacles(obs, stamp)
                        dfaa.on_obstacles(obs, stamp)
                    elif topic == ALTITUDE.name:
                        planner.on_altitude(rc.msg_to_altitude(msg))
                    elif topic == STATUS.name:
                        dfaa.on_planner_status(msg.feasible, msg.fallback_active)
                except ValueError:
                    errors += 1  # a malformed message is dropped, as the nodes do
            if not odom_seen:
                continue
            result = planner.tick(t)
            if result is not None:
                writer.write(SETPOINT, t, rc.setpoint_to_msg(result.setpoint, types))
                writer.write(PATH, t, rc.path_to_msg(result.predicted_path, t, env.dt, types))
                writer.write(STATUS, t, rc.status_to_msg(result.status, t, types))
                ticks += 1
            command = dfaa.tick(t)
            if command is not None:
                writer.write(ALTITUDE, t, rc.altitude_to_msg(command, types))
    finally:
        writer.close()
    scenario.save(out / "scenario.json")
    return {"ticks": ticks, "dropped_messages": errors, "messages": writer.count}


def setpoints(bag: Path) -> np.ndarray:
    """t, x, y, z, vx, vy, vz of every setpoint in a bag (log time)."""
    rows = [(t, *rc.xyz(m.position), *rc.xyz(m.velocity)) for topic, t, m in read_bag(bag) if topic == SETPOINT.name]
    return np.array(rows).reshape(-1, 7)
