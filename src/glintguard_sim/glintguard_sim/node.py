"""ROS 2 glue of the simulated shadow camera (the only rclpy import of glintguard_sim).

``ros2 run glintguard_sim shadow_camera_node --ros-args -p mission_file:=/data/mission.json``

From the mission file's truth and the UAV pose on uav/odom, a timer at rate_hz publishes
shadows/observed_mask (nav_msgs/OccupancyGrid on the shadow predictor's water grid, −1 outside
the footprint), or with output:=image a rendered frame on camera/image_raw (sensor_msgs/Image,
16UC4: green, red, red edge, NIR) and its camera/camera_info. The mission clock starts at the
stamp of the bridge's first /diagnostics status in phase "commanding" from this namespace, or at
startup. Until then the shadows stay where they are at t = 0. Parameters:
glintguard_sim.shadow_camera.ShadowCameraConfig, all read-only.
"""

import math

import rclpy
import rclpy.executors  # noqa: F401  (node_params.run catches its ExternalShutdownException)
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from glintguard_common import node_params, topics
from glintguard_common import ros_convert as rc
from glintguard_common import ros_image as ri
from glintguard_common.state import UAVState
from glintguard_sim.render import ImageRenderer
from glintguard_sim.scenario import Scenario
from glintguard_sim.shadow_camera import ShadowCamera, ShadowCameraConfig


class ShadowCameraNode(Node):
    def __init__(self) -> None:
        super().__init__("shadow_camera")
        self.config = node_params.declare(self, ShadowCameraConfig(), ParameterDescriptor, FloatingPointRange,
                                          IntegerRange, rclpy.Parameter.Type)
        self.camera = ShadowCamera(Scenario.load(self.config.mission_file), self.config)
        self.state: UAVState | None = None
        self.mission_start = self.now() if self.config.clock_start == "startup" else math.nan
        self.bridge_prefix = self.get_namespace().rstrip("/") + "/"
        self.renderer = ImageRenderer(self.camera) if self.config.output == "image" else None
        outputs = (topics.CAMERA_IMAGE, topics.CAMERA_INFO) if self.renderer else (topics.OBSERVED_MASK,)
        self.pubs = {t.name: node_params.publisher(self, t, rclpy) for t in outputs}
        node_params.subscription(self, topics.ODOM, self.on_odom, rclpy, drops="odometry")
        node_params.subscription(self, topics.DIAGNOSTICS, self.on_diagnostics, rclpy)
        self.create_timer(1.0 / self.config.rate_hz, self.on_timer)

    def now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def on_odom(self, msg) -> None:
        self.state = rc.odometry_to_state(msg)

    def on_diagnostics(self, msg) -> None:
        if not math.isnan(self.mission_start):
            return
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.name.startswith(self.bridge_prefix) and values.get("phase") == "commanding":
                self.mission_start = rc.from_time(msg.header.stamp)
                self.get_logger().info(f"mission clock starts at {self.mission_start:.2f} s ({status.name})")

    def on_timer(self) -> None:
        now, s = self.now(), self.state
        if s is None or now - s.t > self.config.pose_timeout_s:
            self.get_logger().warning("no recent pose on uav/odom: no frame", throttle_duration_sec=5.0)
            return
        t = 0.0 if math.isnan(self.mission_start) else max(now - self.mission_start, 0.0)
        try:
            if self.renderer is not None:
                image = self.renderer.frame(t, s.position, s.yaw).image
                self.pubs[topics.CAMERA_INFO.name].publish(ri.pinhole_to_camera_info(self.renderer.pinhole, now,
                                                                                     rc.rclpy_types))
                self.pubs[topics.CAMERA_IMAGE.name].publish(ri.array_to_image(image, now, rc.rclpy_types, "16UC4"))
                return
            frame = self.camera.frame(t, s.position, s.yaw)
        except ValueError as err:
            self.get_logger().warning(f"no frame: {err}", throttle_duration_sec=5.0)
            return
        if frame is not None:
            grid = self.camera.grid
            self.pubs[topics.OBSERVED_MASK.name].publish(rc.mask_to_occupancy(frame, grid.origin, grid.cell, now,
                                                                              rc.rclpy_types))


def main(args=None) -> None:
    node_params.run(ShadowCameraNode, rclpy, args)

