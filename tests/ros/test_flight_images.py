"""A physical-family mission flown through the ROS 2 graph on shadows seen in camera images
(launch_testing): the shadow camera renders multispectral frames (camera_output:=image), the shadow
segmenter turns them into observed masks, the predictor tracks them, the planner avoids them, the
bridge streams to the vehicle simulator. The flight is judged against the world's raster truth, and
every mask the segmenter published against the truth at its instant."""

import json
import unittest

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 Jazzy (rclpy) is not sourced: make test-ros runs these")
launch_testing = pytest.importorskip("launch_testing", reason="launch_testing comes with ROS 2")

from glintguard_common import topics  # noqa: E402
from glintguard_sim.bags.rosbag import read_bag  # noqa: E402
from glintguard_sim.perception.image_shadows import Score  # noqa: E402

from .flight import Flight, assert_clean_exits, full, heard_to_the_goal, rate_hz  # noqa: E402

FLIGHT = Flight("physical", seed=1, port=14587, camera_output="image")
HEARD = {}


@pytest.mark.launch_test
def generate_test_description():
    return FLIGHT.launch_description(launch_testing.actions.ReadyToTest())


class TestImageFlight(unittest.TestCase):
    def test_reaches_the_goal_outside_every_true_shadow_on_segmented_masks(self) -> None:
        scenario = FLIGHT.scenario()
        heard = HEARD["flight"] = heard_to_the_goal(self, scenario)
        traj = heard.trajectory()
        collided, min_dist = scenario.world.flight(traj[:, 1:4], traj[:, 0])
        sent = np.array([r for r, _ in heard.setpoints if heard.start_wall <= r <= heard.goal_wall])
        result = {"flight_time_s": float(traj[-1, 0]), "collided": collided, "min_shadow_distance_m": min_dist,
                  "odometry_samples": len(traj), "setpoint_rate_hz": rate_hz(sent)}
        (FLIGHT.out / "result.json").write_text(json.dumps(result, indent=1))
        print(f"physical seed {FLIGHT.seed} through ROS 2 on camera images: {result}")
        self.assertFalse(collided, f"over a true shadow: {result}")
        self.assertLess(abs(result["setpoint_rate_hz"] - 10.0), 0.5, result)


@launch_testing.post_shutdown_test()
class TestAfterTheImageFlight(unittest.TestCase):
    def test_every_process_exited_cleanly(self, proc_info, proc_output) -> None:
        assert_clean_exits(self, proc_info, proc_output)

    def test_the_segmenter_s_masks_overlap_the_true_shadows(self) -> None:
        heard, world = HEARD["flight"], FLIGHT.scenario().world
        masks = [m for _, _, m in read_bag(FLIGHT.bag, (full(topics.OBSERVED_MASK),))]
        frames = sum(1 for _ in read_bag(FLIGHT.bag, (full(topics.CAMERA_IMAGE),)))
        score = Score()
        for m in masks:
            t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 - heard.mission_start
            if t < 0:
                continue
            cells = np.asarray(m.data, dtype=np.int16).reshape(m.info.height, m.info.width)
            rows, cols = np.nonzero(cells >= 0)
            centres = np.column_stack((m.info.origin.position.x + (cols + 0.5) * m.info.resolution,
                                       m.info.origin.position.y + (rows + 0.5) * m.info.resolution))
            score.add(cells[rows, cols], world.in_shadow(centres, t))
        result = {"frames": frames, "masks": len(masks), "known_cells": score.known,
                  "true_shadow_cells": score.true_known, "iou": score.iou}
        (FLIGHT.out / "mask_result.json").write_text(json.dumps(result, indent=1))
        print(f"segmented masks against the truth: {result}")
        self.assertGreater(len(masks), 0.8 * frames)  # nearly every frame became a mask
        self.assertGreater(frames, 5 * 40)  # 5 Hz over the mission
        self.assertGreater(score.true_known, 200, result)
        self.assertGreaterEqual(score.iou, 0.8, result)
