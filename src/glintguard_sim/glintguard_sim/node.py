"""ROS 2 glue of the simulated shadow camera (the only rclpy import of glintguard_sim).

``ros2 run glintguard_sim shadow_camera_node --ros-args -p mission_file:=/data/mission.json``

From the mission file's truth and the UAV pose on uav/odom, a timer at rate_hz publishes
shadows/observed_mask (nav_msgs/OccupancyGrid on the shadow predictor's water grid, −1 outside
the footprint), or with output:=image a rendered frame on camera/image_raw (sensor_msgs/Image,
16UC4: green, red, red edge, NIR) and its camera/camera_info. The mission clock starts at the
stamp of the bridge's first /diagnostics status in phase "commanding" from this namespace, or at
startup (glintguard_sim.perception.camera_runtime: the node's ROS-free part). Parameters:
glintguard_sim.perception.shadow_camera.ShadowCameraConfig, all read-only.
"""

import rclpy
import rclpy.executors  # noqa: F401  (node_params.run catches its ExternalShutdownException)
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from glintguard_common import node_params, topics
from glintguard_common import ros_convert as rc
from glintguard_common import ros_image as ri
from glintguard_sim.perception.camera_runtime import CameraRuntime
from glintguard_sim.perception.shadow_camera import ShadowCameraConfig
from glintguard_sim.world.scenario import Scenario


class ShadowCameraNode(Node):
    def __init__(self) -> None:
        super().__init__("shadow_camera")
        self.config = node_params.declare(self, ShadowCameraConfig(), ParameterDescriptor, FloatingPointRange,
                                          IntegerRange, rclpy.Parameter.Type)
        self.runtime = CameraRuntime(Scenario.load(self.config.mission_file), self.config, self.now(),
                                     self.get_namespace())
        images = self.runtime.renderer is not None
        outputs = (topics.CAMERA_IMAGE, topics.CAMERA_INFO) if images else (topics.OBSERVED_MASK,)
        self.pubs = {t.name: node_params.publisher(self, t, rclpy) for t in outputs}
        node_params.subscription(self, topics.ODOM, self.on_odom, rclpy, drops="odometry")
        node_params.subscription(self, topics.DIAGNOSTICS, self.on_diagnostics, rclpy)
        self.create_timer(1.0 / self.config.rate_hz, self.on_timer)

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_odom(self, msg) -> None:
        self.runtime.on_pose(rc.odometry_to_state(msg))

    def on_diagnostics(self, msg) -> None:
        stamp = rc.from_time(msg.header.stamp)
        for status in msg.status:
            phase = next((kv.value for kv in status.values if kv.key == "phase"), "")
            if self.runtime.on_bridge_status(status.name, phase, stamp):
                self.get_logger().info(f"mission clock starts at {stamp:.2f} s ({status.name})")

    def on_timer(self) -> None:
        now = self.now()
        try:
            shot = self.runtime.tick(now)
        except ValueError as err:
            self.get_logger().warning(f"no frame: {err}", throttle_duration_sec=5.0)
            return
        if shot is None:
            self.get_logger().warning("no recent pose on uav/odom: no frame", throttle_duration_sec=5.0)
        elif shot.image is not None and shot.pinhole is not None:
            self.pubs[topics.CAMERA_INFO.name].publish(ri.pinhole_to_camera_info(shot.pinhole, now, rc.rclpy_types))
            self.pubs[topics.CAMERA_IMAGE.name].publish(ri.array_to_image(shot.image, now, rc.rclpy_types, "16UC4"))
        elif shot.mask is not None:
            grid = self.runtime.camera.grid
            self.pubs[topics.OBSERVED_MASK.name].publish(rc.mask_to_occupancy(shot.mask, grid.origin, grid.cell, now,
                                                                              rc.rclpy_types))


def main(args=None) -> None:
    node_params.run(ShadowCameraNode, rclpy, args)

