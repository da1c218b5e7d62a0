"""A dense mission flown through the ROS 2 graph (launch_testing): the shadow camera sees the true
shadows, the predictor tracks them, the planner avoids them, the bridge streams to the vehicle
simulator. While it flies, ``ros2 bag record -s mcap`` records every topic; after it, the recorded
inputs are played into the planner and DFAA nodes alone (test_replay.py checks the bag)."""

import json
import unittest

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 Jazzy (rclpy) is not sourced: make test-ros runs these")
launch_testing = pytest.importorskip("launch_testing", reason="launch_testing comes with ROS 2")

from glintguard_sim import metrics  # noqa: E402

from .flight import ENGAGE_S, Flight, listen, rate_hz, vehicle_target_times  # noqa: E402

FLIGHT = Flight("dense", seed=3, port=14581)
HEARD = {}


@pytest.mark.launch_test
def generate_test_description():
    return FLIGHT.launch_description(launch_testing.actions.ReadyToTest())


class TestDenseFlight(unittest.TestCase):
    def test_reaches_the_goal_outside_every_true_shadow_at_10_hz(self) -> None:
        scenario = FLIGHT.scenario()
        heard = listen(scenario, ENGAGE_S + scenario.time_limit)
        HEARD["flight"] = heard
        self.assertFalse(np.isnan(heard.mission_start), "the bridge never reported commanding")
        self.assertFalse(np.isnan(heard.goal_wall), "the UAV did not reach the goal")
        traj = heard.trajectory()
        obs = scenario.obstacle_arrays()
        gammas = metrics.true_gammas(traj[:, 1:4], traj[:, 0], obs)
        min_dist = metrics.min_obstacle_distance(traj[:, 1:4], traj[:, 0], obs)
        sent = np.array([r for r, _ in heard.setpoints if heard.start_wall <= r <= heard.goal_wall])
        result = {"flight_time_s": float(traj[-1, 0]), "min_obstacle_distance_m": float(min_dist),
                  "min_gamma": float(gammas.min()), "odometry_samples": len(traj),
                  "setpoint_rate_hz": rate_hz(sent), "max_setpoint_gap_s": float(np.diff(sent).max())}
        (FLIGHT.out / "result.json").write_text(json.dumps(result, indent=1))
        print(f"dense seed {FLIGHT.seed} through ROS 2: {result}")
        self.assertGreater(gammas.min(), 1.0, f"a sample inside a true shadow: {result}")
        self.assertGreater(len(traj), 200)
        self.assertLess(abs(result["setpoint_rate_hz"] - 10.0), 0.5, result)


@launch_testing.post_shutdown_test()
class TestAfterTheFlight(unittest.TestCase):
    def test_every_process_exited_cleanly(self, proc_info) -> None:
        launch_testing.asserts.assertExitCodes(proc_info, allowable_exit_codes=[0, -2, 130])

    def test_mavlink_targets_reached_the_vehicle_at_20_hz(self) -> None:
        t = vehicle_target_times(FLIGHT.target_log)  # all of GUIDED: take-off, mission, hold at the goal
        rate = rate_hz(t)
        print(f"MAVLink targets at the vehicle: {rate:.2f} Hz, max gap {np.diff(t).max():.3f} s")
        self.assertGreaterEqual(rate, 19.0)
