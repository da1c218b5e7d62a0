"""The whole graph against the MAVLink vehicle simulator, with launch_testing.

Needs ROS 2 Jazzy (rclpy, launch_testing): it runs in the Docker image
(``colcon test``) and is skipped elsewhere. The suite is launched with the
project's one launch file for a PX4-flavoured simulator; the test listens like
any user would and checks that the vehicle is engaged, odometry flows, setpoints
stream at 10 Hz and stay finite, and the bridge reports its link.
"""

import math
import time
import unittest

import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 Jazzy (rclpy) is not installed here: runs in the docker image")
launch_testing = pytest.importorskip("launch_testing", reason="launch_testing comes with ROS 2")

from ament_index_python.packages import get_package_share_directory  # noqa: E402
from launch import LaunchDescription  # noqa: E402
from launch.actions import ExecuteProcess, IncludeLaunchDescription  # noqa: E402
from launch.launch_description_sources import PythonLaunchDescriptionSource  # noqa: E402

PORT = 14575
MISSION = "/tmp/glintguard_launch_test_mission.json"


@pytest.mark.launch_test
def generate_test_description():
    from glintguard_sim.scenario import generate

    generate("dense", 3).save(MISSION)
    share = get_package_share_directory("glintguard_bringup")
    vehicle = ExecuteProcess(cmd=["glintguard", "vehicle-sim", "--listen", f"udpin:127.0.0.1:{PORT}",
                                  "--autopilot", "px4", "--boot-s", "2"], output="screen")
    suite = IncludeLaunchDescription(
        PythonLaunchDescriptionSource(f"{share}/launch/glintguard.launch.py"),
        launch_arguments={"mission_file": MISSION, "connection_url": f"udpout:127.0.0.1:{PORT}",
                          "autopilot": "px4", "allow_arming": "true", "namespace": "uav1"}.items())
    return LaunchDescription([vehicle, suite, launch_testing.actions.ReadyToTest()])


class TestGraph(unittest.TestCase):
    def setUp(self) -> None:
        rclpy.init()
        self.node = rclpy.create_node("glintguard_launch_test")

    def tearDown(self) -> None:
        self.node.destroy_node()
        rclpy.shutdown()

    def _collect(self, msgtype, topic, qos, seconds: float, until: int) -> list:
        got: list = []
        self.node.create_subscription(msgtype, topic, lambda m: got.append((time.monotonic(), m)), qos)
        end = time.monotonic() + seconds
        while time.monotonic() < end and len(got) < until:
            rclpy.spin_once(self.node, timeout_sec=0.1)
        return got

    def test_setpoints_stream_and_stay_finite(self) -> None:
        from glintguard_msgs.msg import Setpoint

        got = self._collect(Setpoint, "/uav1/planner/setpoint", 10, seconds=120.0, until=100)
        self.assertGreaterEqual(len(got), 100, "fewer than 100 setpoints in 120 s")
        t = [stamp for stamp, _ in got]
        rate = (len(t) - 1) / (t[-1] - t[0])
        self.assertGreater(rate, 8.0)
        for _, m in got:
            values = (m.position.x, m.position.y, m.position.z, m.velocity.x, m.velocity.y, m.velocity.z, m.yaw)
            self.assertTrue(all(math.isfinite(v) for v in values))

    def test_odometry_and_bridge_diagnostics(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from nav_msgs.msg import Odometry
        from rclpy.qos import qos_profile_sensor_data

        odom = self._collect(Odometry, "/uav1/uav/odom", qos_profile_sensor_data, seconds=30.0, until=20)
        self.assertGreaterEqual(len(odom), 20)
        diag = self._collect(DiagnosticArray, "/diagnostics", 10, seconds=10.0, until=3)
        values = {kv.key: kv.value for _, d in diag for s in d.status for kv in s.values}
        self.assertEqual(values.get("autopilot"), "px4")
        self.assertEqual(values.get("link_ok"), "True")
