"""ROS 2 glue of the planner core (the only rclpy import of ifds_planner).

Subscribes uav/odom, shadows/obstacles, dfaa/altitude_command; publishes
planner/setpoint, planner/predicted_path (only while subscribed: it is a view) and planner/status
from a 10 Hz timer (ROS time: sim time works). Parameters: ifds_planner.core.PlannerNodeConfig.
"""

import rclpy
import rclpy.executors  # noqa: F401  (node_params.run catches its ExternalShutdownException)
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node

from glintguard_common import node_params, topics
from glintguard_common import ros_convert as rc
from ifds_planner.core import PlannerNodeConfig, build_planner_core
from ifds_planner.warm import warm_up


class PlannerNode(Node):
    def __init__(self, warm_up_s: float | None = None) -> None:
        super().__init__("ifds_planner")
        if warm_up_s is not None:
            self.get_logger().info(f"compiled MPC cycle loaded and run in {warm_up_s:.2f} s, before the first cycle")
        self.config = node_params.declare(self, PlannerNodeConfig(), ParameterDescriptor, FloatingPointRange,
                                          IntegerRange, rclpy.Parameter.Type, PlannerNodeConfig.DYNAMIC)
        self.core = build_planner_core(self.config, log=self.get_logger().info)
        self.pubs = {t.name: node_params.publisher(self, t, rclpy)
                     for t in (topics.SETPOINT, topics.PATH, topics.STATUS)}
        for t, handler, what in ((topics.ODOM, self.on_odom, "odometry"),
                                 (topics.OBSTACLES, self.on_obstacles, "obstacles"),
                                 (topics.ALTITUDE, self.on_altitude, "altitude command")):
            node_params.subscription(self, t, handler, rclpy, drops=what)
        self.add_on_set_parameters_callback(self.on_parameters)
        self.create_timer(1.0 / self.config.rate_hz, self.on_timer)

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_odom(self, msg) -> None:
        self.core.on_state(rc.odometry_to_state(msg))

    def on_obstacles(self, msg) -> None:
        obstacles, stamp, _ = rc.msg_to_obstacles(msg)
        self.core.on_obstacles(obstacles, stamp)

    def on_altitude(self, msg) -> None:
        self.core.on_altitude(rc.msg_to_altitude(msg))

    def on_timer(self) -> None:
        now = self.now()
        inputs = self.core.input_stamps()
        result = self.core.tick(now)  # never raises; holds on stale input
        if result is None:
            return
        self.pubs[topics.SETPOINT.name].publish(rc.setpoint_to_msg(result.setpoint, rc.rclpy_types))
        if self.pubs[topics.PATH.name].get_subscription_count():  # a view: built only while something listens
            self.pubs[topics.PATH.name].publish(rc.path_to_msg(result.predicted_path, now, self.config.envelope.dt,
                                                               rc.rclpy_types))
        self.pubs[topics.STATUS.name].publish(rc.status_to_msg(result.status, now, rc.rclpy_types, inputs))

    def on_parameters(self, params) -> SetParametersResult:
        config, why = node_params.update(self.config, {p.name: p.value for p in params},
                                          PlannerNodeConfig.DYNAMIC)
        if config is None:
            return SetParametersResult(successful=False, reason=why)
        self.config = config
        self.core.retune(config.mpc)
        return SetParametersResult(successful=True)


def create() -> PlannerNode:
    """The node, numba's compile (or cache load) done before it exists: never in a cycle."""
    return PlannerNode(warm_up())


def main(args=None) -> None:
    node_params.run(create, rclpy, args)
