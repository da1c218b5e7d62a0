"""ROS 2 glue of the MAVLink bridge (the only rclpy import of sim_bridge).

Subscribes planner/setpoint; publishes uav/odom (sensor-data QoS) for every new
vehicle position and the same pose as map → base_link on /tf, the camera's mount base_link →
camera_optical_frame once on /tf_static (camera_tilt_rad), uav/fix (sensor_msgs/NavSatFix: the
autopilot's GLOBAL_POSITION_INT, altitude above the WGS 84 ellipsoid from GPS_RAW_INT's
undulation, NaN when it sends none) and
/diagnostics (phase, link, mode, armed, setpoint age) at 1 Hz
and at once on every phase change (the first "commanding" one starts the mission clock
of the simulated camera). Positions are in the map frame: map = local + the core's map_offset
(map_origin, or where a geographic mission_file's anchoring placed the vehicle's frame).
The link is read, the core stepped and the new telemetry published at loop_hz by the runtime's
BridgeLoop, a thread of its own on the steady clock, started by ``activate`` once every node of the
process exists (node_params.run): the vehicle and MAVLink timeouts live in real time, whatever
use_sim_time says (a paused sim clock must not stop the target stream), the target stream does not
wait for another node's callback in a one-process suite, and the executor is not woken 40 times a
second for it. Message stamps use the node clock.
Parameters: sim_bridge.runtime.BridgeNodeConfig, all read-only.
"""

import math
import time

import rclpy
import rclpy.executors  # noqa: F401  (node_params.run catches its ExternalShutdownException)
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from glintguard_common import node_params, topics
from glintguard_common import ros_convert as rc
from glintguard_common import ros_image as ri
from glintguard_common.state import UAVState
from sim_bridge.bridge import BridgeStatus
from sim_bridge.runtime import BridgeLoop, BridgeNodeConfig, BridgeRuntime, diagnose


class BridgeNode(Node):
    def __init__(self) -> None:
        super().__init__("sim_bridge")
        self.config = node_params.declare(self, BridgeNodeConfig(), ParameterDescriptor, FloatingPointRange,
                                          IntegerRange, rclpy.Parameter.Type)
        self.t0 = time.monotonic()
        self.runtime = BridgeRuntime(self.config, log=self.get_logger().info)  # opens the socket, no I/O wait
        self.odom = node_params.publisher(self, topics.ODOM, rclpy)
        self.fix = node_params.publisher(self, topics.FIX, rclpy)
        self.tf, tf_static = (node_params.publisher(self, t, rclpy) for t in (topics.TF, topics.TF_STATIC))
        mount = ri.camera_mount_transform(self.get_clock().now().nanoseconds * 1e-9, self.config.camera_tilt_rad,
                                          rc.rclpy_types)
        tf_static.publish(rc.tf_message([mount], rc.rclpy_types))
        self.last_fix_time = -math.inf  # the telemetry's before its first real fix: nothing is published
        self.diag = node_params.publisher(self, topics.DIAGNOSTICS, rclpy)
        node_params.subscription(self, topics.SETPOINT, self.on_setpoint, rclpy)
        self.last_position_time: float | None = None
        self.last_phase = ""
        self.loop = BridgeLoop(self.runtime, self.steady, self.config.loop_hz, after=self.on_poll)
        self.create_timer(1.0, self.on_diagnostics, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def activate(self) -> None:
        """Start the link's loop (node_params.run, once every node of the process exists)."""
        self.loop.start()

    def steady(self) -> float:
        return time.monotonic() - self.t0

    def on_setpoint(self, msg) -> None:
        # raw numbers: the core rejects (and counts) non-finite ones, clamps the rest into the fence
        with self.loop.lock:
            core = self.runtime.core
            core.set_setpoint(None, self.steady(), rc.xyz(msg.position) - core.map_offset, rc.xyz(msg.velocity),
                              msg.yaw)

    def on_poll(self, status: BridgeStatus) -> None:
        """In the loop's thread, holding its lock: the new telemetry, and the diagnostics on a phase change.
        Nothing is published while the node's clock reads 0 (with use_sim_time: before the first /clock,
        which the executor's thread takes in): a stamp of 0 is no time. A publish that fails (the context
        shut down by Ctrl-C before the loop stops) is logged while rclpy still runs and never ends the
        loop, which streams the targets."""
        if not self.clock_runs():
            return
        try:
            self.publish_telemetry(status)
        except Exception as exc:  # the target stream outlives a failed publish
            if rclpy.ok():
                self.get_logger().error(f"publishing the telemetry failed: {exc}", throttle_duration_sec=5.0)

    def publish_telemetry(self, status: BridgeStatus) -> None:
        if status.phase != self.last_phase:
            self.publish_diagnostics(status)
        core = self.runtime.core
        tel, now = core.telemetry, self.get_clock().now().nanoseconds * 1e-9
        if tel is not None and tel.position is not None and tel.position_time != self.last_position_time \
                and core.anchored:  # a geographic mission's map frame is known once anchored
            self.last_position_time = tel.position_time
            state = UAVState(now, tel.position + core.map_offset, tel.velocity, tel.yaw)
            self.odom.publish(rc.state_to_odometry(state, rc.rclpy_types))
            self.tf.publish(rc.tf_message([rc.state_to_transform(state, rc.rclpy_types)], rc.rclpy_types))
        if tel is not None and tel.global_time != self.last_fix_time:
            self.last_fix_time = tel.global_time
            self.fix.publish(rc.navsatfix(tel.latitude, tel.longitude, tel.altitude_ellipsoid, tel.gps_fix_type, now,
                                          rc.rclpy_types))

    def clock_runs(self) -> bool:
        return self.get_clock().now().nanoseconds != 0

    def on_diagnostics(self) -> None:
        if not self.clock_runs():
            return
        with self.loop.lock:
            self.publish_diagnostics(self.runtime.core.status(self.steady()))

    def publish_diagnostics(self, s: BridgeStatus) -> None:
        self.last_phase = s.phase
        d = diagnose(s)
        name = f"{self.get_fully_qualified_name()}: MAVLink bridge"  # e.g. /uav1/sim_bridge: one per UAV
        self.diag.publish(rc.diagnostics(name, d.ok, d.message, d.values, self.get_clock().now().nanoseconds * 1e-9,
                                         rc.rclpy_types))

    def destroy_node(self) -> None:
        self.loop.stop()
        self.runtime.close()
        super().destroy_node()


def main(args=None) -> None:
    node_params.run(BridgeNode, rclpy, args)
