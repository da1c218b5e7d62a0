"""Every node of the suite under real rclpy, each in its own ``ros2 run`` process on a simulated clock.

For each node: the parameters it declares (names, descriptors, ranges, read-only flags) are those
of its config dataclass; `ros2 param set` refuses invalid and read-only values and says why; the
QoS of every live endpoint is docs/ros.md's table; its timers and stamps follow /clock
(``use_sim_time``); malformed and NaN messages are dropped with a warning and no crash; SIGINT
shuts it down cleanly. The inputs are fed by a driver node in this process.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 Jazzy (rclpy) is not sourced: make test-ros runs these")

from rcl_interfaces.msg import ParameterType  # noqa: E402
from rclpy.parameter_client import AsyncParameterClient  # noqa: E402
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from dfaa_altitude.core import DfaaNodeConfig  # noqa: E402
from glintguard_common import node_params, topics  # noqa: E402
from glintguard_common import ros_convert as rc  # noqa: E402
from glintguard_common import ros_image as ri  # noqa: E402
from glintguard_common.camera import PAPER_CAMERA  # noqa: E402
from glintguard_common.pinhole import Pinhole  # noqa: E402
from glintguard_common.state import Setpoint, UAVState  # noqa: E402
from glintguard_msgs.msg import ShadowObstacle, ShadowObstacleArray  # noqa: E402
from glintguard_sim.perception.shadow_camera import ShadowCameraConfig  # noqa: E402
from glintguard_sim.world.scenario import generate  # noqa: E402
from ifds_planner.core import PlannerNodeConfig  # noqa: E402
from shadow_predictor.core import PredictorNodeConfig  # noqa: E402
from shadow_predictor.segmenter import SegmenterNodeConfig, SegmenterNodeCore  # noqa: E402
from sim_bridge.runtime import BridgeNodeConfig  # noqa: E402

from .graph import Driver, NodeProcess, docs_qos_table, ros2, wait_for  # noqa: E402

T0 = 1_000_000.0  # the simulated clock's start [s]: far from the wall clock
SUN_UTC = 1721016000.0  # 2024-07-15 04:00 UTC: noon at the mission's site
T = rc.rclpy_types


def _odometry_with_nan():
    msg = rc.state_to_odometry(UAVState(T0, [0.0, 0.0, 100.0], [1.0, 0.0, 0.0], 0.0), T)
    msg.pose.pose.position.x = math.nan
    return msg


def _obstacles_with_nan():
    o = ShadowObstacle()
    o.semi_axes.x, o.semi_axes.y, o.semi_axes.z = math.nan, 5.0, 5.0
    o.exponents.x = o.exponents.y = o.exponents.z = 1.0
    return ShadowObstacleArray(obstacles=[o])


def _altitude_with_nan():
    msg = T(topics.ALTITUDE.msgtype)()
    msg.target_altitude = math.nan
    return msg


def _mask_of_wrong_size():
    msg = T(topics.OBSERVED_MASK.msgtype)()
    msg.info.width, msg.info.height, msg.info.resolution = 10, 10, 2.0
    msg.data = [0] * 7
    return msg


def _image_of_unknown_encoding():
    return T(topics.CAMERA_IMAGE.msgtype)(height=2, width=2, encoding="yuv422", step=4, data=bytes(8))


def _camera_info_fisheye():
    msg = ri.pinhole_to_camera_info(Pinhole.from_camera(PAPER_CAMERA, 4), T0, T)
    msg.distortion_model, msg.d = "equidistant", [0.1, 0.0, 0.0, 0.0]
    return msg


def _setpoint_with_nan():
    sp = rc.setpoint_to_msg(Setpoint(T0, [0.0, 0.0, 100.0], [1.0, 0.0, 0.0], 0.0), T)
    sp.velocity.y = math.nan
    return sp


@dataclass(frozen=True)
class Case:
    package: str
    executable: str
    name: str
    config: type
    dynamic: tuple[str, ...]
    publishes: tuple[topics.Topic, ...]
    subscribes: tuple[topics.Topic, ...]
    invalid: tuple[str, str]  # a value the node must refuse: out of range or failing the config's check
    read_only: tuple[str, str]
    malformed: tuple[tuple[topics.Topic, object, str], ...]  # (topic, message factory, warning it logs)
    valid: tuple[str, str] | None = None
    on_sim_clock: tuple[topics.Topic, ...] = ()  # outputs of the node's ROS-clock timer
    params: dict = field(default_factory=dict)


CASES = (
    Case("ifds_planner", "ifds_planner_node", "ifds_planner", PlannerNodeConfig, ("mpc.",),
         (topics.SETPOINT, topics.PATH, topics.STATUS), (topics.ODOM, topics.OBSTACLES, topics.ALTITUDE),
         ("mpc.horizon", "0"), ("envelope.max_altitude", "500.0"),
         ((topics.ODOM, _odometry_with_nan, "odometry dropped"),
          (topics.OBSTACLES, _obstacles_with_nan, "obstacles dropped"),
          (topics.ALTITUDE, _altitude_with_nan, "altitude command dropped")),
         valid=("mpc.w_switch", "3.0"), on_sim_clock=(topics.SETPOINT, topics.STATUS)),
    Case("dfaa_altitude", "dfaa_altitude_node", "dfaa_altitude", DfaaNodeConfig,
         ("core.guidance.threshold_m", "core.guidance.hysteresis_m", "core.guidance.release_delay_s",
          "core.guidance.fill", "core.width."),
         (topics.ALTITUDE,), (topics.ODOM, topics.OBSTACLES, topics.STATUS),
         ("core.guidance.threshold_m", "0.5"), ("core.guidance.min_altitude_m", "10.0"),
         ((topics.ODOM, _odometry_with_nan, "odometry dropped"),
          (topics.OBSTACLES, _obstacles_with_nan, "obstacles dropped")),
         valid=("core.guidance.hysteresis_m", "5.0"), on_sim_clock=(topics.ALTITUDE,)),
    Case("shadow_predictor", "shadow_predictor_node", "shadow_predictor", PredictorNodeConfig, (),
         (topics.OBSTACLES, topics.MARKERS), (topics.OBSERVED_MASK,),
         ("rate_hz", "abc"), ("rate_hz", "10.0"),
         ((topics.OBSERVED_MASK, _mask_of_wrong_size, "observed mask dropped"),),
         on_sim_clock=(topics.OBSTACLES,), params={"time_offset_s": SUN_UTC - T0}),
    Case("glintguard_sim", "shadow_camera_node", "shadow_camera", ShadowCameraConfig, (),
         (topics.OBSERVED_MASK,), (topics.ODOM, topics.DIAGNOSTICS),
         ("flip_probability", "abc"), ("rate_hz", "10.0"),
         ((topics.ODOM, _odometry_with_nan, "odometry dropped"),), on_sim_clock=(topics.OBSERVED_MASK,)),
    Case("shadow_predictor", "shadow_segmenter_node", "shadow_segmenter", SegmenterNodeConfig, (),
         (topics.OBSERVED_MASK,), (topics.ODOM, topics.CAMERA_INFO, topics.CAMERA_IMAGE),
         ("pose_timeout_s", "abc"), ("grid_cell_m", "1.0"),
         ((topics.CAMERA_IMAGE, _image_of_unknown_encoding, "frame dropped"),
          (topics.CAMERA_INFO, _camera_info_fisheye, "camera info dropped"),
          (topics.ODOM, _odometry_with_nan, "odometry dropped")), params={"time_offset_s": SUN_UTC - T0}),
    Case("sim_bridge", "sim_bridge_node", "sim_bridge", BridgeNodeConfig, (),
         (topics.ODOM, topics.FIX, topics.DIAGNOSTICS), (topics.SETPOINT,),
         ("loop_hz", "abc"), ("loop_hz", "50.0"),
         ((topics.SETPOINT, _setpoint_with_nan, "setpoint rejected"),),
         params={"connection_url": "udpout:127.0.0.1:14599"}),
)


def _qos(t: topics.Topic):
    return node_params.qos_profile(t.qos, rclpy.qos)


def _name(t: topics.Topic) -> str:
    return t.name if t.name.startswith("/") else "/" + t.name


@pytest.fixture(scope="module")
def driver():
    d = Driver()
    yield d
    d.close()


@pytest.fixture(scope="module")
def mission(tmp_path_factory):
    path = tmp_path_factory.mktemp("mission") / "dense3.json"
    scenario = generate("dense", 3)
    scenario.save(path)
    return path, scenario


class Feed:
    """/clock from T0 at real rate (paused on request), odometry at the mission's start, and (when
    ``with_obstacles``) an empty obstacle set. One for the module: the clock never jumps back."""

    def __init__(self, driver: Driver, scenario) -> None:
        self.driver, self.paused, self.now = driver, False, T0
        self.clock = driver.node.create_publisher(Clock, "/clock", 10)
        self.odom = driver.node.create_publisher(T(topics.ODOM.msgtype), _name(topics.ODOM), _qos(topics.ODOM))
        self.obstacles = driver.node.create_publisher(ShadowObstacleArray, _name(topics.OBSTACLES),
                                                      _qos(topics.OBSTACLES))
        self.start = [*scenario.start[:2], scenario.survey_altitude]
        self.timer = driver.node.create_timer(0.02, self.tick)
        self.n, self.with_obstacles = 0, False

    def tick(self) -> None:
        if self.paused:
            return
        self.now += 0.02
        self.clock.publish(Clock(clock=rc.to_time(self.now, T)))
        self.n += 1
        if self.n % 2 == 0:
            self.odom.publish(rc.state_to_odometry(UAVState(self.now, self.start, [1.0, 0.0, 0.0], 0.0), T))
        if self.with_obstacles and self.n % 10 == 0:
            self.obstacles.publish(ShadowObstacleArray(header=rc.header(self.now, T)))



@pytest.fixture(scope="module")
def feed(driver, mission):
    f = Feed(driver, mission[1])
    yield f
    driver.node.destroy_timer(f.timer)


@pytest.fixture(scope="module", params=CASES, ids=[c.name for c in CASES])
def running(request, driver, mission, feed, tmp_path_factory):
    case: Case = request.param
    path, _ = mission
    feed.with_obstacles, feed.case_start = topics.OBSTACLES in case.subscribes, feed.now
    outputs = {t.name: driver.collect(T(t.msgtype), _name(t), _qos(t)) for t in case.publishes}
    proc = NodeProcess(case.package, case.executable, case.name, tmp_path_factory.mktemp(case.name) / "node.log",
                       {"use_sim_time": "true", **({"mission_file": str(path)} if "mission_file" in
                                                   node_params_names(case) else {}), **case.params})
    client = AsyncParameterClient(driver.node, f"/{case.name}")
    assert client.wait_for_services(30.0), f"{case.name} did not come up:\n{proc.log()}"
    yield case, proc, feed, outputs, client
    proc.kill()


def node_params_names(case: Case) -> set[str]:
    return {s.name for s in node_params.specs(case.config(), case.dynamic)}


def _result(future, timeout: float = 10.0):
    assert wait_for(future.done, timeout), "parameter service did not answer"
    return future.result()


def test_parameters_are_declared_with_descriptors_and_ranges(running):
    case, _, _, _, client = running
    specs = {s.name: s for s in node_params.specs(case.config(), case.dynamic)}
    names = set(_result(client.list_parameters()).result.names) - {"use_sim_time", "start_type_description_service"}
    assert names == set(specs)
    for d in _result(client.describe_parameters(sorted(specs))).descriptors:
        s = specs[d.name]
        assert d.read_only == s.read_only, d.name
        assert d.description, d.name
        if s.range is None:
            assert not d.floating_point_range and not d.integer_range, d.name
        elif d.type == ParameterType.PARAMETER_DOUBLE:
            assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == s.range, d.name
        else:
            assert (d.integer_range[0].from_value, d.integer_range[0].to_value) == s.range, d.name


def test_ros2_param_set_refuses_invalid_and_read_only_values_with_the_reason(running):
    case, proc, _, _, _ = running
    node = f"/{case.name}"
    for param, value in (case.invalid, case.read_only):
        out = ros2("param", "set", node, param, value)
        assert "Setting parameter failed" in out and len(out.split("failed", 1)[1].strip(" :\n")) > 5, out
        if (param, value) == case.read_only:
            assert "read-only" in out, out
        assert value not in ros2("param", "get", node, param).split(), f"{param} changed although refused"
    if case.valid is not None:
        assert "Set parameter successful" in ros2("param", "set", node, *case.valid)
        assert case.valid[1] in ros2("param", "get", node, case.valid[0])
    assert proc.alive()


def test_live_endpoints_have_the_qos_of_the_docs_table(running, driver):
    case, _, _, _, _ = running
    table = docs_qos_table()
    for kind, wanted in (("publishers", case.publishes), ("subscriptions", case.subscribes)):
        for t in wanted:
            query = getattr(driver.node, f"get_{kind}_info_by_topic")
            assert wait_for(lambda t=t, q=query: any(e.node_name == case.name for e in q(_name(t))), 10.0), \
                f"{case.name} has no {kind[:-1]} on {t.name}"
            info = next(e for e in query(_name(t)) if e.node_name == case.name)
            reliable, latched, _ = table[t.name]  # DDS discovery does not carry the history depth
            assert (info.qos_profile.reliability == ReliabilityPolicy.RELIABLE) == reliable, (kind, t.name)
            assert (info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL) == latched, (kind, t.name)


def test_timers_and_stamps_follow_the_simulated_clock(running, driver):
    case, _, feed, outputs, _ = running
    for t in case.publishes:
        if t in case.on_sim_clock or t == topics.DIAGNOSTICS:
            assert wait_for(lambda t=t: len(outputs[t.name]) >= 2, 15.0), f"nothing on {t.name}"
    for t in case.publishes:
        for _, msg in list(outputs[t.name]):
            for h in [m.header for m in msg.markers] if hasattr(msg, "markers") else [msg.header]:
                stamp = rc.from_time(h.stamp)
                if stamp < feed.case_start and t == topics.OBSTACLES:
                    continue  # the feed's own last (transient local) obstacle set
                assert feed.case_start <= stamp <= feed.now + 0.5, (t.name, stamp)
    feed.paused = True
    time.sleep(0.5)  # what was in flight arrives
    counts = {t.name: len(outputs[t.name]) for t in case.publishes}
    time.sleep(1.5)
    for t in case.on_sim_clock:  # a paused clock stops the node's timers
        assert len(outputs[t.name]) == counts[t.name], t.name
    if case.name == "sim_bridge":  # the MAVLink loop runs on the steady clock: it must not stop
        assert len(outputs[topics.DIAGNOSTICS.name]) > counts[topics.DIAGNOSTICS.name]
    feed.paused = False


def test_malformed_and_nan_messages_are_dropped_with_a_warning(running, driver):
    case, proc, _, outputs, _ = running
    for t, make, warning in case.malformed:
        pub = driver.node.create_publisher(T(t.msgtype), _name(t), _qos(t))
        assert wait_for(lambda p=pub: p.get_subscription_count() > 0, 10.0)
        for _ in range(3):
            pub.publish(make())
            time.sleep(0.1)
        assert wait_for(lambda w=warning: w in proc.log(), 10.0), f"no '{warning}' in the log:\n{proc.log()[-2000:]}"
        driver.node.destroy_publisher(pub)
    assert proc.alive() and "Traceback" not in proc.log()
    if case.name == "sim_bridge":
        diag = outputs[topics.DIAGNOSTICS.name]
        assert wait_for(lambda: any(kv.key == "rejected_setpoints" and int(kv.value) >= 1
                                    for _, d in diag[-3:] for s in d.status for kv in s.values), 5.0)
    for t in case.on_sim_clock:  # still working, and every number it sends is finite
        n = len(outputs[t.name])
        assert wait_for(lambda t=t, n=n: len(outputs[t.name]) > n, 10.0), t.name
    for _, msg in outputs.get(topics.SETPOINT.name, []):
        assert all(math.isfinite(v) for v in (*rc.xyz(msg.position), *rc.xyz(msg.velocity), msg.yaw))


def test_the_segmenter_turns_a_frame_into_a_mask_stamped_as_the_frame(running, driver, mission):
    case, proc, feed, outputs, _ = running
    if case.name != "shadow_segmenter":  # not an indirect parametrize: that re-creates the module-scoped node
        pytest.skip("only the segmenter takes camera frames")
    cam = Pinhole.from_camera(PAPER_CAMERA, 4)
    info = driver.node.create_publisher(T(topics.CAMERA_INFO.msgtype), _name(topics.CAMERA_INFO),
                                        _qos(topics.CAMERA_INFO))
    image = driver.node.create_publisher(T(topics.CAMERA_IMAGE.msgtype), _name(topics.CAMERA_IMAGE),
                                         _qos(topics.CAMERA_IMAGE))
    assert wait_for(lambda: image.get_subscription_count() > 0 and info.get_subscription_count() > 0, 10.0)
    frame = np.full((cam.height, cam.width, 4), 1000, dtype=np.uint16)
    frame[:, : cam.width // 2] = 300  # the left half of the image (left of the track) in shadow
    stamps, masks = [], outputs[topics.OBSERVED_MASK.name]

    def send() -> bool:  # a frame at 5 Hz until two masks came back (the node may drop its first while it warms up)
        stamps.append(feed.now)
        info.publish(ri.pinhole_to_camera_info(cam, feed.now, T))
        image.publish(ri.array_to_image(frame, feed.now, T, "16UC4"))
        return len(masks) >= 2
    assert wait_for(send, 10.0, period=0.2), proc.log()[-2000:]
    msg = masks[-1][1]
    assert round(rc.from_time(msg.header.stamp), 6) in {round(t, 6) for t in stamps}
    cells = np.asarray(msg.data, dtype=int).reshape(msg.info.height, msg.info.width)
    core = SegmenterNodeCore(SegmenterNodeConfig(mission_file=str(mission[0]), time_offset_s=SUN_UTC - T0))
    core.on_camera_info(cam)
    core.on_pose(stamps[0], np.array(feed.start), 0.0)  # the feed's pose: heading east, at the survey altitude
    expected = core.on_image(stamps[0], frame).frame
    assert np.sum(expected == 100) > 50 and np.sum(expected == 0) > 50  # both halves reach the water
    np.testing.assert_array_equal(cells, expected)
    driver.node.destroy_publisher(info)
    driver.node.destroy_publisher(image)


def test_sigint_shuts_the_node_down_cleanly(running):
    _, proc, _, _, _ = running
    assert proc.interrupt(10.0) == 0, proc.log()[-2000:]
    assert "Traceback" not in proc.log()



def test_the_suites_endpoints_carry_no_qos_event_handlers(driver):
    # rclpy gives each publisher and subscription two QoS event handlers (incompatible QoS, incompatible
    # type) unless told otherwise; node_params' endpoints have none: only /parameter_events' publisher
    # (rclpy's own) keeps its two
    from rclpy.event_handler import EventHandler
    from rclpy.node import Node

    node = Node("glintguard_event_probe")
    try:
        before = sum(isinstance(w, EventHandler) for w in node.waitables)
        node.create_publisher(rc.rclpy_types(topics.STATUS.msgtype), "plain_status", 1)
        assert sum(isinstance(w, EventHandler) for w in node.waitables) == before + 2  # rclpy's default
        node_params.publisher(node, topics.SETPOINT, rclpy)
        node_params.subscription(node, topics.ODOM, lambda msg: None, rclpy)
        assert sum(isinstance(w, EventHandler) for w in node.waitables) == before + 2
    finally:
        node.destroy_node()
