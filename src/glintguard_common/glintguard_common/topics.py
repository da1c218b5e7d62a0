"""The node graph's topics, their types and QoS: one table for the nodes, the bags and the docs.

Names are relative (a namespace per UAV), except /diagnostics, which the
diagnostic aggregator reads, and /tf, /tf_static, which tf2 reads (REP-105: map → base_link →
camera_optical_frame; one UAV per ROS domain, its frames are not prefixed). QoS, chosen on purpose:

* telemetry (odometry, camera frames): sensor data — best effort, volatile, keep last 5: a
  late sample is worthless, a retransmission only adds latency;
* commands (setpoint): reliable, volatile, keep last 1: every one counts and
  only the newest matters;
* state that late joiners need (obstacles, altitude command, markers):
  reliable, transient local, keep last 1;
* reports (path, status, diagnostics): reliable, volatile, keep last 10;
* /tf as tf2's broadcasters (reliable, volatile, keep last 100), /tf_static latched (transient local).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class QosSpec:
    reliable: bool
    transient_local: bool
    depth: int


SENSOR = QosSpec(reliable=False, transient_local=False, depth=5)
COMMAND = QosSpec(reliable=True, transient_local=False, depth=1)
LATCHED = QosSpec(reliable=True, transient_local=True, depth=1)
REPORT = QosSpec(reliable=True, transient_local=False, depth=10)
TRANSFORMS = QosSpec(reliable=True, transient_local=False, depth=100)


@dataclass(frozen=True)
class Topic:
    name: str
    msgtype: str
    qos: QosSpec


ODOM = Topic("uav/odom", "nav_msgs/msg/Odometry", SENSOR)
FIX = Topic("uav/fix", "sensor_msgs/msg/NavSatFix", SENSOR)  # the autopilot's own estimate (GLOBAL_POSITION_INT)
OBSTACLES = Topic("shadows/obstacles", "glintguard_msgs/msg/ShadowObstacleArray", LATCHED)
MARKERS = Topic("shadows/markers", "visualization_msgs/msg/MarkerArray", LATCHED)
SHADOWS_GEOJSON = Topic("shadows/geojson", "std_msgs/msg/String", LATCHED)  # a geographic mission's, in WGS 84
ALTITUDE = Topic("dfaa/altitude_command", "glintguard_msgs/msg/AltitudeCommand", LATCHED)
SETPOINT = Topic("planner/setpoint", "glintguard_msgs/msg/Setpoint", COMMAND)
PATH = Topic("planner/predicted_path", "nav_msgs/msg/Path", REPORT)
STATUS = Topic("planner/status", "glintguard_msgs/msg/PlannerStatus", REPORT)
DIAGNOSTICS = Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", REPORT)
OBSERVED_MASK = Topic("shadows/observed_mask", "nav_msgs/msg/OccupancyGrid", SENSOR)  # from a camera detector
CAMERA_IMAGE = Topic("camera/image_raw", "sensor_msgs/msg/Image", SENSOR)
CAMERA_INFO = Topic("camera/camera_info", "sensor_msgs/msg/CameraInfo", SENSOR)
TF = Topic("/tf", "tf2_msgs/msg/TFMessage", TRANSFORMS)  # map → base_link, from the bridge
TF_STATIC = Topic("/tf_static", "tf2_msgs/msg/TFMessage", LATCHED)  # base_link → camera_optical_frame
ALL = (ODOM, FIX, OBSTACLES, MARKERS, SHADOWS_GEOJSON, ALTITUDE, SETPOINT, PATH, STATUS, DIAGNOSTICS, OBSERVED_MASK,
       CAMERA_IMAGE, CAMERA_INFO, TF, TF_STATIC)
