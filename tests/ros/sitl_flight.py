"""The dense mission through the ROS 2 graph against a real autopilot: ArduPilot's Copter SITL (or PX4's
SIH, GLINTGUARD_ROS_SITL=px4) from ../shared/sitl, booted here, the bridge node on its MAVLink port.

Opt-in, for the time budget of make test (a SITL boots in ~40 s and flies in real time): not named
test_*.py, so only ``make test-ros-sitl`` collects it (GLINTGUARD_ROS_SITL=ardupilot|px4
ROS_TESTS=tests/ros/sitl_flight.py). A module-level skip inside launch_testing's collection
would abort the collection of the whole directory."""

import json
import os
import unittest

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 Jazzy (rclpy) is not sourced: make test-ros runs these")
launch_testing = pytest.importorskip("launch_testing", reason="launch_testing comes with ROS 2")
AUTOPILOT = os.environ.get("GLINTGUARD_ROS_SITL", "ardupilot")

from glintguard_sim.live import sitl  # noqa: E402
from glintguard_sim.world import metrics  # noqa: E402

from .flight import Flight, assert_clean_exits, heard_to_the_goal, rate_hz  # noqa: E402

if sitl.available()[AUTOPILOT]:
    pytest.skip(f"no {AUTOPILOT} SITL here: {sitl.available()[AUTOPILOT]}", allow_module_level=True)
FLIGHT = Flight("dense", seed=3, port=0, autopilot=AUTOPILOT)


@pytest.mark.launch_test
def generate_test_description():
    return FLIGHT.launch_description(launch_testing.actions.ReadyToTest())


class TestSitlFlight(unittest.TestCase):
    def test_reaches_the_goal_outside_every_true_shadow(self) -> None:
        scenario = FLIGHT.scenario()
        heard = heard_to_the_goal(self, scenario)
        traj = heard.trajectory()
        obs = scenario.obstacle_arrays()
        gammas = metrics.true_gammas(traj[:, 1:4], traj[:, 0], obs)
        sent = np.array([r for r, _ in heard.setpoints if heard.start_wall <= r <= heard.goal_wall])
        result = {"autopilot": AUTOPILOT, "flight_time_s": float(traj[-1, 0]), "min_gamma": float(gammas.min()),
                  "min_obstacle_distance_m": float(metrics.min_obstacle_distance(traj[:, 1:4], traj[:, 0], obs)),
                  "setpoint_rate_hz": rate_hz(sent), "max_setpoint_gap_s": float(np.diff(sent).max())}
        (FLIGHT.out / "result.json").write_text(json.dumps(result, indent=1))
        print(f"dense seed {FLIGHT.seed} through ROS 2 against the {AUTOPILOT} SITL: {result}")
        self.assertGreater(gammas.min(), 1.0, f"a sample inside a true shadow: {result}")
        self.assertLess(abs(result["setpoint_rate_hz"] - 10.0), 0.5, result)


@launch_testing.post_shutdown_test()
class TestAfterTheFlight(unittest.TestCase):
    def test_every_process_exited_cleanly(self, proc_info, proc_output) -> None:
        FLIGHT.sitl.stop()
        assert_clean_exits(self, proc_info, proc_output)
