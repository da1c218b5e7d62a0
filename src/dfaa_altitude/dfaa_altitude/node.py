"""ROS 2 glue of the DFAA core (the only rclpy import of dfaa_altitude).

Subscribes uav/odom, shadows/obstacles, planner/status; publishes
dfaa/altitude_command (transient local: a late planner gets the last one) from
a timer at rate_hz. Parameters: dfaa_altitude.core.DfaaNodeConfig.
"""

import rclpy
import rclpy.executors  # noqa: F401  (node_params.run catches its ExternalShutdownException)
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node

from dfaa_altitude.core import DfaaNodeConfig, build_dfaa_core
from dfaa_altitude.kernel import warm_up
from glintguard_common import node_params, topics
from glintguard_common import ros_convert as rc


class DfaaNode(Node):
    def __init__(self) -> None:
        super().__init__("dfaa_altitude")
        self.config = node_params.declare(self, DfaaNodeConfig(), ParameterDescriptor, FloatingPointRange,
                                          IntegerRange, rclpy.Parameter.Type, DfaaNodeConfig.DYNAMIC)
        self.core = build_dfaa_core(self.config)
        self.pub = node_params.publisher(self, topics.ALTITUDE, rclpy)
        for t, handler, what in ((topics.ODOM, self.on_odom, "odometry"),
                                 (topics.OBSTACLES, self.on_obstacles, "obstacles"),
                                 (topics.STATUS, self.on_status, "planner status")):
            node_params.subscription(self, t, handler, rclpy, drops=what)
        self.add_on_set_parameters_callback(self.on_parameters)
        self.create_timer(1.0 / self.config.rate_hz, self.on_timer)

    def on_odom(self, msg) -> None:
        self.core.on_state(rc.odometry_to_state(msg))

    def on_obstacles(self, msg) -> None:
        obstacles, stamp, _ = rc.msg_to_obstacles(msg)
        self.core.on_obstacles(obstacles, stamp)

    def on_status(self, msg) -> None:
        self.core.on_planner_status(msg.feasible, msg.fallback_active)

    def on_timer(self) -> None:
        command = self.core.tick(self.get_clock().now().nanoseconds * 1e-9)  # never raises
        if command is not None:
            self.pub.publish(rc.altitude_to_msg(command, rc.rclpy_types))

    def on_parameters(self, params) -> SetParametersResult:
        config, why = node_params.update(self.config, {p.name: p.value for p in params},
                                          DfaaNodeConfig.DYNAMIC)
        if config is None:
            return SetParametersResult(successful=False, reason=why)
        self.config = config
        self.core.retune(config.core)
        return SetParametersResult(successful=True)


def create() -> DfaaNode:
    """The node, numba's compile (or cache load) done before it exists: never in a tick."""
    warm_up()
    return DfaaNode()


def main(args=None) -> None:
    node_params.run(create, rclpy, args)
