"""A whole mission flown through ROS 2: the launch file's suite with the simulated shadow camera, the
MAVLink vehicle simulator (the calibrated ArduPilot response), and ``ros2 bag record -s mcap`` of
every topic; a listener that follows the flight like a user would, until the goal."""

from __future__ import annotations

import csv
import math
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import rclpy
from ament_index_python.packages import get_package_share_directory
from diagnostic_msgs.msg import DiagnosticArray
from launch import LaunchDescription
from launch.actions import ExecuteProcess, IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource

from glintguard_common import node_params, topics
from glintguard_common import ros_convert as rc
from glintguard_sim.world.scenario import Scenario, generate

from .graph import REPO

NAMESPACE = "/uav1"
SUN_UTC = "2024-07-15T04:00:00"  # noon at the site: the predictor's sun is up (the physical family: its own)
ENGAGE_S = 90.0  # boot, arm and take-off to the survey altitude, at most
RECORDED = [t for t in topics.ALL]


CLEAN_EXITS = (0, -2, 130)  # exited, or stopped by the launch's SIGINT (-2 / 130 as a shell reports it)


def assert_clean_exits(case, proc_info, proc_output) -> None:
    """Every process of the launch exited cleanly; a failure quotes the end of the dead process's own
    output (its traceback), which a truncated CI log of the whole launch would lose."""
    for info in proc_info:
        if info.returncode not in CLEAN_EXITS:
            ios = proc_output[info.process_name] if info.process_name in proc_output.process_names() else []
            text = b"".join(io.text for io in ios)
            case.fail(f"{info.process_name} exited with code {info.returncode}; the end of its output:\n"
                      f"{text.decode(errors='replace')[-4000:]}")


def full(t: topics.Topic) -> str:
    return t.name if t.name.startswith("/") else f"{NAMESPACE}/{t.name}"


@dataclass
class Flight:
    """``autopilot``: "vehicle-sim" (our MAVLink simulator on ``port``, ArduPilot behaviour with the
    calibrated response), or "ardupilot" / "px4": the real SITL of ../shared/sitl, started here.
    ``camera_output``: the simulated camera's (mask, or image for the shadow segmenter)."""

    family: str
    seed: int
    port: int
    autopilot: str = "vehicle-sim"
    camera_output: str = "mask"
    out: Path | None = None  # default: out/ros-flights/<family>-<seed>-<camera output>-<autopilot>, emptied
    sitl: object = None
    mission: Scenario | None = None  # a geographic mission instead of (family, seed); the vehicle boots at home
    home: tuple[float, float, float] | None = None  # (lat, lon, altitude AMSL) of the vehicle simulator
    sun_utc: str = ""  # the predictor's sun (default: the scenario's, else SUN_UTC)

    def __post_init__(self) -> None:
        """The flight's folder (mission, bag, logs, results) in the clone's out/, emptied when the flight
        starts: the last run of each flight stays there to look at, and runs do not pile up (a bag is
        ~170 MB)."""
        if self.out is None:
            self.out = REPO / "out" / "ros-flights" / f"{self.family}-{self.seed}-{self.camera_output}-{self.autopilot}"

    @property
    def mission_file(self) -> Path:
        return self.out / "mission.json"

    @property
    def bag(self) -> Path:
        return self.out / "bag"

    @property
    def target_log(self) -> Path:
        return self.out / "targets.csv"

    def scenario(self) -> Scenario:
        return Scenario.load(self.mission_file)

    def launch_description(self, ready) -> LaunchDescription:
        shutil.rmtree(self.out, ignore_errors=True)
        self.out.mkdir(parents=True)
        scenario = self.mission or generate(self.family, self.seed)
        scenario.save(self.mission_file)
        sun_utc = self.sun_utc or (scenario.world.utc if scenario.world is not None else SUN_UTC)  # the frames' sun
        home = ["--home", ",".join(map(str, self.home))] if self.home else []
        share = get_package_share_directory("glintguard_bringup")
        if self.autopilot == "vehicle-sim":
            autopilot, url = "ardupilot", f"udpout:127.0.0.1:{self.port}"
            vehicle = [ExecuteProcess(cmd=["glintguard", "vehicle-sim", "--listen", f"udpin:127.0.0.1:{self.port}",
                                           "--autopilot", "ardupilot", "--boot-s", "2", "--target-log",
                                           str(self.target_log), *home], output="screen",
                                      # its interpreter's teardown (numba, scipy) takes ~1 s of CPU,
                                      # longer while every node of the graph shuts down on 2 cores
                                      sigterm_timeout="15")]
        else:  # a real SITL, booted to armable before the suite starts
            from glintguard_sim.live import sitl

            start = sitl.start_ardupilot if self.autopilot == "ardupilot" else sitl.start_px4
            self.sitl = start(self.out / "sitl")
            autopilot, url, vehicle = self.autopilot, self.sitl.url, []
        suite = IncludeLaunchDescription(
            PythonLaunchDescriptionSource(f"{share}/launch/glintguard.launch.py"),
            launch_arguments={"mission_file": str(self.mission_file), "autopilot": autopilot,
                              "connection_url": url, "allow_arming": "true",
                              "namespace": NAMESPACE.strip("/"), "sim_camera": "true", "sun_utc": sun_utc,
                              "camera_output": self.camera_output}.items())
        bag = ExecuteProcess(cmd=["ros2", "bag", "record", "-s", "mcap", "-o", str(self.bag),
                                  *[full(t) for t in RECORDED]], output="screen")
        return LaunchDescription([*vehicle, suite, bag, ready])


@dataclass
class Listened:
    """What the listener heard: odometry rows (stamp, x, y, z), setpoint and altitude-command receive
    times and stamps, and the mission clock's start (the bridge's first "commanding" status)."""

    odom: list = field(default_factory=list)
    setpoints: list = field(default_factory=list)  # (monotonic receive time, stamp)
    altitude: list = field(default_factory=list)  # (stamp, target altitude, active)
    mission_start: float = math.nan
    start_wall: float = math.nan
    goal_wall: float = math.nan
    collected: dict = field(default_factory=dict)  # topic name → messages, of the topics ``listen`` collects

    def trajectory(self) -> np.ndarray:
        """(t, x, y, z) rows in mission time from the mission clock's start."""
        rows = np.array(self.odom).reshape(-1, 4)
        rows = rows[rows[:, 0] >= self.mission_start]
        rows[:, 0] -= self.mission_start
        return rows


def listen(scenario: Scenario, timeout_s: float, until=None, collect: tuple[topics.Topic, ...] = ()) -> Listened:
    """Follow the flight until the UAV is within the goal radius, or ``until(heard)`` says so (or
    ``timeout_s``); every message of the ``collect`` topics is kept in ``heard.collected``."""
    heard = Listened()
    rclpy.init()
    node = rclpy.create_node("glintguard_flight_listener")
    qos = {t: node_params.qos_profile(t.qos, rclpy.qos) for t in topics.ALL}

    def on_odom(msg) -> None:
        p = rc.xyz(msg.pose.pose.position)
        heard.odom.append((rc.from_time(msg.header.stamp), *p))
        if not math.isnan(heard.mission_start) and math.isnan(heard.goal_wall) and \
                np.linalg.norm(p[:2] - scenario.goal[:2]) <= scenario.goal_radius:
            heard.goal_wall = time.monotonic()

    def on_diag(msg) -> None:
        for s in msg.status:
            values = {kv.key: kv.value for kv in s.values}
            if math.isnan(heard.mission_start) and s.name.startswith(NAMESPACE + "/") \
                    and values.get("phase") == "commanding":
                heard.mission_start, heard.start_wall = rc.from_time(msg.header.stamp), time.monotonic()

    node.create_subscription(rc.rclpy_types(topics.ODOM.msgtype), full(topics.ODOM), on_odom, qos[topics.ODOM])
    node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, on_diag, qos[topics.DIAGNOSTICS])
    node.create_subscription(rc.rclpy_types(topics.SETPOINT.msgtype), full(topics.SETPOINT),
                             lambda m: heard.setpoints.append((time.monotonic(), rc.from_time(m.header.stamp))),
                             qos[topics.SETPOINT])
    node.create_subscription(rc.rclpy_types(topics.ALTITUDE.msgtype), full(topics.ALTITUDE),
                             lambda m: heard.altitude.append((rc.from_time(m.header.stamp), m.target_altitude,
                                                              m.active)), qos[topics.ALTITUDE])
    for t in collect:
        heard.collected[t.name] = []
        node.create_subscription(rc.rclpy_types(t.msgtype), full(t), heard.collected[t.name].append, qos[t])
    end = time.monotonic() + timeout_s
    try:
        while time.monotonic() < end and math.isnan(heard.goal_wall) and not (until and until(heard)):
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    return heard


def heard_to_the_goal(case, scenario: Scenario, collect: tuple[topics.Topic, ...] = ()) -> Listened:
    """``listen`` until the goal, failing the test ``case`` if the mission never started or the UAV
    did not reach the goal."""
    heard = listen(scenario, ENGAGE_S + scenario.time_limit, collect=collect)
    case.assertFalse(np.isnan(heard.mission_start), "the bridge never reported commanding")
    case.assertFalse(np.isnan(heard.goal_wall), "the UAV did not reach the goal")
    return heard


def rate_hz(times: np.ndarray) -> float:
    return (len(times) - 1) / (times[-1] - times[0]) if len(times) > 1 else 0.0


def vehicle_target_times(target_log: Path, modes: tuple[str, ...] = ("GUIDED",)) -> np.ndarray:
    """Receive times at the vehicle simulator of the targets it got in the command mode."""
    with target_log.open() as fh:
        return np.array([float(r["t"]) for r in csv.DictReader(fh) if r["mode"] in modes])


def setpoint_rows(bag: Path, topic: str) -> np.ndarray:
    """(stamp, x, y, z, vx, vy, vz) of every setpoint on ``topic`` of a bag."""
    from glintguard_sim.bags.rosbag import read_bag

    rows = [(rc.from_time(m.header.stamp), *rc.xyz(m.position), *rc.xyz(m.velocity))
            for _, _, m in read_bag(bag, (topic,))]
    return np.array(rows).reshape(-1, 7)


def altitude_rows(bag: Path, topic: str) -> np.ndarray:
    """(stamp, target altitude, active) of every altitude command on ``topic`` of a bag."""
    from glintguard_sim.bags.rosbag import read_bag

    rows = [(rc.from_time(m.header.stamp), m.target_altitude, m.active) for _, _, m in read_bag(bag, (topic,))]
    return np.array(rows, dtype=float).reshape(-1, 3)


def deviation(replayed: np.ndarray, recorded: np.ndarray, columns: slice) -> np.ndarray:
    """|replayed − recorded interpolated at the replayed stamps| per replayed row inside the recorded span."""
    inside = (replayed[:, 0] >= recorded[0, 0]) & (replayed[:, 0] <= recorded[-1, 0])
    r = replayed[inside]
    interp = np.column_stack([np.interp(r[:, 0], recorded[:, 0], recorded[:, c])
                              for c in range(columns.start, columns.stop)])
    return np.linalg.norm(r[:, columns] - interp, axis=1)


def play_into_planner_and_dfaa(flight: Flight, start: float, end: float, rate: float) -> Path:
    """``ros2 bag play --clock`` of the recorded inputs between log times ``start`` and ``end`` into a
    planner and a DFAA node alone (namespace /replay, use_sim_time, the live nodes' parameters);
    their outputs recorded with ``ros2 bag record``. The bag of those outputs."""
    from glintguard_common.deployment import node_overrides

    from .graph import NodeProcess, wait_for

    out = flight.out / "replayed"
    overrides = node_overrides(str(flight.mission_file), "ardupilot")
    inputs = {"ifds_planner": (topics.ODOM, topics.OBSTACLES, topics.ALTITUDE),
              "dfaa_altitude": (topics.ODOM, topics.OBSTACLES, topics.STATUS)}
    nodes = [NodeProcess(pkg, f"{pkg}_node", pkg, flight.out / f"replay_{pkg}.log",
                         {"use_sim_time": "true", "mission_file": flight.mission_file, **overrides[pkg]},
                         ("-r", "__ns:=/replay", *[a for t in ins for a in ("-r", f"{t.name}:={full(t)}")]))
             for pkg, ins in inputs.items()]
    outputs = ["/replay/" + t.name for t in (topics.SETPOINT, topics.STATUS, topics.ALTITUDE)]
    recorder = NodeProcess.command(["ros2", "bag", "record", "-s", "mcap", "-o", str(out), *outputs],
                                   flight.out / "replay_record.log")
    try:
        assert wait_for(lambda: recorder.log().count("Subscribed to topic") >= len(outputs), 60.0), recorder.log()
        first = bag_start(flight.bag)
        play = ["ros2", "bag", "play", str(flight.bag), "--clock", "100", "--rate", str(rate),
                "--start-offset", f"{start - first:.3f}", "--playback-duration", f"{end - start:.3f}",
                "--topics", *[full(t) for t in (topics.ODOM, topics.OBSTACLES, topics.ALTITUDE, topics.STATUS)]]
        player = NodeProcess.command(play, flight.out / "replay_play.log")
        assert wait_for(lambda: not player.alive(), (end - start) / rate + 60.0), player.log()
        time.sleep(1.0)
    finally:
        for p in (recorder, *nodes):
            p.interrupt(10.0)
            p.kill()
    return out


def bag_start(bag: Path) -> float:
    """The log time [s] of a bag's first message (metadata.yaml)."""
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        return reader.start_time * 1e-9


def step_mismatches(replayed: np.ndarray, recorded: np.ndarray, column: int, window_s: float) -> np.ndarray:
    """Replayed rows whose value differs from the recorded one in force at their stamp, except within
    ``window_s`` of a change in either series (a step signal seen by timers of another phase)."""
    inside = replayed[(replayed[:, 0] >= recorded[0, 0]) & (replayed[:, 0] <= recorded[-1, 0])]
    held = recorded[np.searchsorted(recorded[:, 0], inside[:, 0], side="right") - 1, column]
    changes = np.concatenate([s[1:, 0][np.diff(s[:, column]) != 0] for s in (recorded, inside)])
    near = np.array([np.any(np.abs(changes - t) <= window_s) for t in inside[:, 0]], dtype=bool)
    return inside[(np.abs(inside[:, column] - held) > 1e-6) & ~near]
