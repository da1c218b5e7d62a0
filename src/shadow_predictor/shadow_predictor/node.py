"""ROS 2 glue of the shadow predictor and the shadow segmenter (the only rclpy import of shadow_predictor).

shadow_predictor_node: a timer at rate_hz: the sun for the node's clock (+ time_offset_s) at the
site, terrain shadows from the DSM, and what the camera has seen: every frame on
shadows/observed_mask (an OccupancyGrid on the water grid) goes into the observation memory at its
stamp (shadow_predictor.memory), so a shadow outside the latest footprint is kept → tracked
obstacles on shadows/obstacles and RViz markers on shadows/markers (both transient local; the
markers and the GeoJSON only while subscribed). A
geographic mission (one with a site) gives the place (latitude/longitude are then unused) and its
DSM, and the obstacles go out as GeoJSON in WGS 84 on shadows/geojson too. At night or with the sun
below the minimum (at the site, or at latitude/longitude for a generated mission) it says why the
survey is refused, once a minute, as an error (the launch refuses to start then). Parameters:
shadow_predictor.core.PredictorNodeConfig.

shadow_segmenter_node: each frame on camera/image_raw (sensor_msgs/Image), with the newest
camera/camera_info and the newest pose on uav/odom, becomes an observed mask on
shadows/observed_mask, stamped as the frame. A frame without camera info or a recent pose, or
that cannot be read, is dropped with a warning. Parameters:
shadow_predictor.segmenter.SegmenterNodeConfig, all read-only.
"""


import rclpy
import rclpy.executors  # noqa: F401  (node_params.run catches its ExternalShutdownException)
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from glintguard_common import node_params, topics
from glintguard_common import ros_convert as rc
from glintguard_common import ros_image as ri
from shadow_predictor.core import PredictorNodeConfig
from shadow_predictor.drift import drift_report
from shadow_predictor.geojson import obstacles_geojson
from shadow_predictor.raster import Raster
from shadow_predictor.runtime import PredictorRuntime


class ShadowPredictorNode(Node):
    def __init__(self) -> None:
        super().__init__("shadow_predictor")
        self.config = node_params.declare(self, PredictorNodeConfig(), ParameterDescriptor, FloatingPointRange,
                                          IntegerRange, rclpy.Parameter.Type)
        self.runtime = PredictorRuntime(self.config)
        self.site = self.runtime.site
        published = (topics.OBSTACLES, topics.MARKERS) + ((topics.SHADOWS_GEOJSON,) if self.site else ())
        self.pubs = {t.name: node_params.publisher(self, t, rclpy) for t in published}
        if self.site:
            o = self.site.origin
            self.get_logger().info(f"the sun at the mission's site {o.lat:.6f}, {o.lon:.6f}")
        node_params.subscription(self, topics.OBSERVED_MASK, self.on_mask, rclpy, drops="observed mask", throttle_s=5.0)
        self.create_timer(1.0 / self.config.rate_hz, self.on_timer)

    def on_mask(self, msg) -> None:
        """A camera frame into the predictor's observation memory, at its stamp (an unstamped one: now)."""
        frame, origin, cell = rc.occupancy_to_frame(msg)
        stamp = rc.from_time(msg.header.stamp) or self.get_clock().now().nanoseconds * 1e-9
        self.runtime.on_mask(Raster(frame, origin, cell), stamp)

    def on_timer(self) -> None:
        t = self.get_clock().now().nanoseconds * 1e-9
        try:
            out = self.runtime.tick(t)
        except ValueError as err:
            self.get_logger().error(f"prediction skipped: {err}", throttle_duration_sec=5.0)
            return
        obstacles, kinds = out.obstacles, out.kinds
        horizon = self.config.predictor.horizon_s
        self.pubs[topics.OBSTACLES.name].publish(rc.obstacles_to_msg(obstacles, t, horizon, rc.rclpy_types, kinds,
                                                                     out.covariance))
        # the views (RViz's markers, a map's GeoJSON) are built only while something listens to them
        if self.pubs[topics.MARKERS.name].get_subscription_count():
            self.pubs[topics.MARKERS.name].publish(rc.obstacle_markers(obstacles, t, horizon, rc.rclpy_types, kinds))
        if self.site and self.pubs[topics.SHADOWS_GEOJSON.name].get_subscription_count():
            self.pubs[topics.SHADOWS_GEOJSON.name].publish(rc.string(obstacles_geojson(obstacles, self.site.frame,
                                                                                       kinds), rc.rclpy_types))
        if out.refusal:
            self.get_logger().error(f"the survey is refused: {out.refusal}", throttle_duration_sec=60.0)
        if out.drift is not None:
            self.get_logger().info(drift_report(out.drift), throttle_duration_sec=30.0)


class ShadowSegmenterNode(Node):
    def __init__(self) -> None:
        super().__init__("shadow_segmenter")
        from shadow_predictor.segmenter import SegmenterNodeConfig, SegmenterNodeCore  # scikit-image: here only

        self.config = node_params.declare(self, SegmenterNodeConfig(), ParameterDescriptor, FloatingPointRange,
                                          IntegerRange, rclpy.Parameter.Type)
        self.core = SegmenterNodeCore(self.config)
        self.pub = node_params.publisher(self, topics.OBSERVED_MASK, rclpy)
        for topic, callback, what, throttle_s in ((topics.ODOM, self.on_odom, "odometry", 1.0),
                                                  (topics.CAMERA_INFO, self.on_info, "camera info", 5.0),
                                                  (topics.CAMERA_IMAGE, self.on_image, "frame", 5.0)):
            node_params.subscription(self, topic, callback, rclpy, drops=what, throttle_s=throttle_s)

    def on_odom(self, msg) -> None:
        s = rc.odometry_to_state(msg)
        self.core.on_pose(s.t, s.position, s.yaw)

    def on_info(self, msg) -> None:
        self.core.on_camera_info(ri.camera_info_to_pinhole(msg))

    def on_image(self, msg) -> None:
        t = rc.from_time(msg.header.stamp)
        frame = self.core.on_image(t, ri.image_to_array(msg)).frame
        grid = self.core.core.water
        self.pub.publish(rc.mask_to_occupancy(frame, grid.origin, grid.cell, t, rc.rclpy_types))


def main(args=None) -> None:
    node_params.run(ShadowPredictorNode, rclpy, args)


def main_segmenter(args=None) -> None:
    node_params.run(ShadowSegmenterNode, rclpy, args)
