"""``glintguard record`` and ``glintguard replay``: simulated missions as rosbag2 (MCAP) bags.

record: one simulated flight (IFDS+MPC with DFAA, the campaign's closed loop)
with every topic of the graph written at each control step — odometry,
obstacles (as perceived, before the planner's margin), markers (2 Hz),
altitude commands, setpoints, predicted paths, planner status — and the
scenario as ``scenario.json`` beside the bag's metadata (the river the nodes
are configured with).

replay: each node core gets the recorded inputs it subscribes to, in log-time
order — the planner core odometry, obstacles and altitude commands, the DFAA
core odometry, obstacles and the recorded planner status — and is ticked at
the stamps of the outputs it recorded (its timer's instants: every control
step of a simulated mission, the 10 Hz ticks of a live node). A live planner
status names the stamps of the state, obstacles and command its tick used: the
replayed tick gets exactly those messages. The outputs go
to a new bag under the same topic names. A live bag (``ros2 bag record`` of a
namespaced graph) is read with ``namespace`` and the mission file. The shadow
predictor is not replayed: its output is the recorded obstacles.
"""

from __future__ import annotations

import math
from contextlib import suppress
from pathlib import Path

import numpy as np

from dfaa_altitude.core import DfaaCore
from glintguard_common import ros_convert as rc
from glintguard_common.camera import CAMERAS
from glintguard_common.superellipsoid import ObstacleArrays
from glintguard_common.topics import ALTITUDE, MARKERS, OBSTACLES, ODOM, PATH, SETPOINT, STATUS
from glintguard_sim.bags.rosbag import BagWriter, read_bag, rosbags_types
from glintguard_sim.flight.closed_loop import SimConfig, make_planner, run_episode
from glintguard_sim.world.scenario import Scenario
from ifds_planner.core import PlannerCore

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
        used = (t, t, command.t if command is not None else -np.inf)  # what this step's tick planned from
        writer.write(STATUS, t, rc.status_to_msg(result.status, t, types, used))
        steps[0] += 1

    try:
        episode = run_episode(scenario, "ifds_mpc", cfg, on_step)
    finally:
        writer.close()
    scenario.save(out / "scenario.json")
    return {"messages": writer.count, "steps": steps[0], **episode.metrics()}


def _events(bag: Path, namespace: str) -> list[tuple[float, int, str, object]]:
    """(time, order, topic, message) sorted: inputs at their log time (order 0), then the ticks of the
    planner and DFAA at the stamps of the status and command they recorded (order 1: after the inputs
    logged by then; a setpoint is stamped for the next step, a status at its tick)."""
    prefix = namespace.rstrip("/") + "/" if namespace else ""
    wanted = {prefix + t.name: t.name for t in (ODOM, OBSTACLES, ALTITUDE, STATUS)}
    events = []
    for topic, t, msg in read_bag(bag, tuple(wanted)):
        name = wanted[topic]
        if name in (STATUS.name, ALTITUDE.name):  # the node ticked at this message's stamp
            events.append((rc.from_time(msg.header.stamp), 1, "tick:" + name, msg))
        events.append((t, 0, name, msg))
    return sorted(events, key=lambda e: (e[0], e[1]))


class _Inputs:
    """The planner's inputs by stamp: a live status names the ones its tick used, and the replayed
    tick gets exactly those. Which message a live node had at its tick is a race: the recorder may
    log it after the tick, so the index covers the whole bag."""

    KINDS = {ODOM.name: "odom", OBSTACLES.name: "obstacles", ALTITUDE.name: "altitude"}

    def __init__(self, events) -> None:
        self.by_stamp: dict[str, dict[tuple[int, int], object]] = {k: {} for k in self.KINDS.values()}
        convert = {"odom": rc.odometry_to_state, "obstacles": lambda m: rc.msg_to_obstacles(m)[:2],
                   "altitude": rc.msg_to_altitude}
        for _, order, topic, msg in events:
            kind = self.KINDS.get(topic) if order == 0 else None
            if kind is not None:
                with suppress(ValueError):  # a malformed one: dropped, as the node dropped it
                    self.by_stamp[kind][(msg.header.stamp.sec, msg.header.stamp.nanosec)] = convert[kind](msg)

    def restore(self, planner: PlannerCore, status) -> None:
        """Give ``planner`` the inputs ``status`` names. A zero stamp that no message has names none (the
        live tick had not heard one yet), so the replayed tick has none either, even when the bag logged
        one before it; a stamp not recorded leaves the latest logged input."""
        for kind, stamp in (("odom", status.state_stamp), ("obstacles", status.obstacles_stamp),
                            ("altitude", status.altitude_stamp)):
            key = (stamp.sec, stamp.nanosec)
            value = self.by_stamp[kind].get(key)
            if value is None and key == (0, 0):
                if kind == "obstacles":
                    planner.on_obstacles(ObstacleArrays.from_obstacles([]), -math.inf)
                elif kind == "altitude":
                    planner.on_altitude(None)
            elif value is None:
                continue
            elif kind == "odom":
                planner.on_state(value)
            elif kind == "obstacles":
                planner.on_obstacles(*value)
            else:
                planner.on_altitude(value)


def replay(bag: Path, out: Path, cfg: SimConfig | None = None, mission: Path | None = None,
           namespace: str = "") -> dict:
    """``namespace``: the recorded topics' (a live bag of ``/uav1``); ``mission``: the mission file
    (default: the bag's scenario.json)."""
    cfg = cfg or SimConfig()
    if out.exists():
        raise FileExistsError(f"{out} exists: a bag is never overwritten")
    scenario = Scenario.load(mission or bag / "scenario.json")
    types, env = rosbags_types(), cfg.envelope
    planner = PlannerCore(make_planner("ifds_mpc", scenario, cfg), env, cfg.core_config())
    dfaa = DfaaCore(scenario.river, CAMERAS[cfg.camera], cfg.dfaa_config)
    writer = BagWriter(out, (SETPOINT, PATH, STATUS, ALTITUDE))
    ticks = errors = 0
    events = _events(bag, namespace)
    used = _Inputs(events)
    try:
        for t, _, topic, msg in events:
            try:
                if topic == ODOM.name:
                    state = rc.odometry_to_state(msg)
                    planner.on_state(state)
                    dfaa.on_state(state)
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
            if topic == "tick:" + STATUS.name:
                used.restore(planner, msg)
                if (result := planner.tick(t)) is not None:
                    writer.write(SETPOINT, t, rc.setpoint_to_msg(result.setpoint, types))
                    writer.write(PATH, t, rc.path_to_msg(result.predicted_path, t, env.dt, types))
                    writer.write(STATUS, t, rc.status_to_msg(result.status, t, types, planner.input_stamps()))
                    ticks += 1
            elif topic == "tick:" + ALTITUDE.name and (command := dfaa.tick(t)) is not None:
                writer.write(ALTITUDE, t, rc.altitude_to_msg(command, types))
    finally:
        writer.close()
    scenario.save(out / "scenario.json")
    return {"ticks": ticks, "dropped_messages": errors, "messages": writer.count}


def setpoints(bag: Path) -> np.ndarray:
    """t, x, y, z, vx, vy, vz of every setpoint in a bag (log time)."""
    rows = [(t, *rc.xyz(m.position), *rc.xyz(m.velocity)) for topic, t, m in read_bag(bag) if topic == SETPOINT.name]
    return np.array(rows).reshape(-1, 7)
