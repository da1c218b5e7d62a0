"""An imported river flown through the ROS 2 graph from a take-off on the bank (launch_testing): the
example site (examples/site) on our vehicle simulator booted at the site's take-off point. The bridge
places the mission by the vehicle's GPS origin, the planner flies the transit then the survey, the
predictor casts the site's DSM for the mission's sun; the survey keeps to the water outside every
true shadow, the bridge publishes NavSatFix fixes where the vehicle is, the predictor the shadows as
GeoJSON in WGS 84, and the same launch at night refuses to start."""

import json
import subprocess
import unittest
from pathlib import Path

import numpy as np
import pytest
import shapely
from scipy.spatial.transform import Rotation

rclpy = pytest.importorskip("rclpy", reason="ROS 2 Jazzy (rclpy) is not sourced: make test-ros runs these")
launch_testing = pytest.importorskip("launch_testing", reason="launch_testing comes with ROS 2")

from glintguard_common import ros_convert as rc  # noqa: E402
from glintguard_common import topics  # noqa: E402
from glintguard_sim.mission.build import ImportOptions, build_mission  # noqa: E402
from glintguard_sim.mission.legs import water_polygon  # noqa: E402
from glintguard_sim.mission.sources import read_source  # noqa: E402
from glintguard_sim.world.scenario import generate  # noqa: E402
from ifds_planner.legs import ARRIVAL_M  # noqa: E402

from .flight import Flight, assert_clean_exits, heard_to_the_goal  # noqa: E402

SITE = Path(__file__).resolve().parents[2] / "examples" / "site"
MISSION = build_mission(read_source(SITE / "river.geojson"), ImportOptions(
    "2025-05-20T08:00+08:00", survey_altitude_m=40.0, dsm=SITE / "dsm_utm50n.tif"), log=lambda _line: None)
HOME = tuple(float(v) for v in (SITE / "home.txt").read_text().split(","))
FLIGHT = Flight("site", 0, port=14585, mission=MISSION, home=HOME)


@pytest.mark.launch_test
def generate_test_description():
    return FLIGHT.launch_description(launch_testing.actions.ReadyToTest())


class TestSiteFlight(unittest.TestCase):
    def test_transit_then_a_survey_over_the_water_outside_every_shadow(self) -> None:
        heard = heard_to_the_goal(self, MISSION, collect=(topics.FIX, topics.SHADOWS_GEOJSON, topics.TF,
                                                          topics.TF_STATIC))
        traj = heard.trajectory()
        far = np.linalg.norm(traj[:, 1:3] - MISSION.start[:2], axis=1)
        self.assertGreater(far[0], 30.0, "the vehicle did not start on the bank")
        survey = traj[np.argmax(far <= ARRIVAL_M):]
        over = shapely.contains_xy(water_polygon(MISSION), survey[:, 1], survey[:, 2])
        shaded = [MISSION.world.in_shadow(p[None, 1:3], 0.0)[0] for p in survey]
        result = {"survey_samples": len(survey), "over_water": float(over.mean()), "in_shadow": int(sum(shaded)),
                  "fixes": len(heard.collected[topics.FIX.name])}
        print(f"the example site through ROS 2 (our vehicle simulator): {result}")
        self.assertGreaterEqual(result["over_water"], 0.95, result)
        self.assertEqual(result["in_shadow"], 0, result)
        fix = heard.collected[topics.FIX.name][-1]  # where the vehicle is at the goal, by its autopilot
        goal = MISSION.site.frame.to_geodetic(MISSION.goal[None, :2])[0]
        self.assertLess(abs(fix.latitude - goal[1]) * 111e3, MISSION.goal_radius + 10.0)
        shadows = json.loads(heard.collected[topics.SHADOWS_GEOJSON.name][-1].data)
        self.assertTrue(shadows["features"], "no shadow published as GeoJSON")
        lon, lat = np.array(shadows["features"][0]["geometry"]["coordinates"][0]).T
        self.assertLess(abs(lat.mean() - MISSION.site.origin.lat), 0.01)
        self.assertLess(abs(lon.mean() - MISSION.site.origin.lon), 0.01)
        self.assert_the_tf_tree(heard)

    def assert_the_tf_tree(self, heard) -> None:
        """REP-105: map → base_link on /tf is the odometry's pose, stamp for stamp; base_link →
        camera_optical_frame on /tf_static points the optical axis (z) straight down (a nadir mount)."""
        mount = [tf for m in heard.collected[topics.TF_STATIC.name] for tf in m.transforms]
        self.assertEqual([(tf.header.frame_id, tf.child_frame_id) for tf in mount][:1],
                         [("base_link", "camera_optical_frame")])
        q = mount[0].transform.rotation
        down = Rotation.from_quat([q.x, q.y, q.z, q.w]).apply([0.0, 0.0, 1.0])
        np.testing.assert_allclose(down, [0.0, 0.0, -1.0], atol=1e-9)
        body = {rc.from_time(tf.header.stamp): rc.xyz(tf.transform.translation)
                for m in heard.collected[topics.TF.name] for tf in m.transforms
                if (tf.header.frame_id, tf.child_frame_id) == ("map", "base_link")}
        odom = {row[0]: np.array(row[1:4]) for row in heard.odom}
        common = sorted(set(body) & set(odom))
        self.assertGreater(len(common), 0.9 * len(odom), "map → base_link missing for most odometry samples")
        np.testing.assert_allclose([body[t] for t in common], [odom[t] for t in common], atol=1e-6)


@launch_testing.post_shutdown_test()
class TestAfterTheFlight(unittest.TestCase):
    def test_every_process_exited_cleanly(self, proc_info, proc_output) -> None:
        assert_clean_exits(self, proc_info, proc_output)

    def test_the_launch_refuses_the_survey_at_night(self) -> None:
        proc = subprocess.run(["ros2", "launch", "glintguard_bringup", "glintguard.launch.py",
                               f"mission_file:={FLIGHT.mission_file}", "sun_utc:=2025-05-20T13:00:00+00:00"],
                              capture_output=True, text=True, timeout=60)
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn("the survey is refused: night at the site", proc.stdout + proc.stderr)

    def test_the_launch_refuses_a_generated_mission_at_night_at_the_predictors_place(self) -> None:
        """No site: the predictor's latitude/longitude (the paper's site, 21:00 local at 13:00 UTC)."""
        generated = FLIGHT.out / "dense.json"
        generate("dense", 0).save(generated)
        proc = subprocess.run(["ros2", "launch", "glintguard_bringup", "glintguard.launch.py",
                               f"mission_file:={generated}", "sim_camera:=true", "sun_utc:=2025-05-20T13:00:00+00:00"],
                              capture_output=True, text=True, timeout=60)
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn("the survey is refused: night at the site", proc.stdout + proc.stderr)
