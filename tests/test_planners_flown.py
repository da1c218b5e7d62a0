"""The planners flown closed-loop by the simulator's point-mass vehicle (glintguard_sim.flight.vehicle): behaviour
that only shows over many cycles. Here, not in ifds_planner's tests, which import nothing above that package."""

import numpy as np
import pytest

from glintguard_common.river import River
from glintguard_common.state import FlightEnvelope, UAVState
from glintguard_common.superellipsoid import ObstacleArrays
from glintguard_sim.flight.vehicle import PointMassVehicle
from ifds_planner.baselines import PidPlanner, ifds_only_planner
from ifds_planner.mpc import IfdsMpcPlanner
from ifds_planner.reference import CenterlineField

ENV = FlightEnvelope()


def _straight_river(length_m: float) -> River:
    """Along +x, 100 m wide."""
    x = np.arange(0.0, length_m + 1.0, 2.0)
    return River(np.stack((x, np.zeros_like(x)), axis=1), np.full(len(x), 50.0))


def state(x: float, y: float) -> UAVState:
    return UAVState(0.0, [x, y, 100.0], [10.0, 0.0, 0.0], 0.0)


def test_pid_converges_to_the_centerline():
    river = _straight_river(1500.0)
    planner = PidPlanner(CenterlineField(river), ENV)
    vehicle = PointMassVehicle(ENV, state(x=50.0, y=30.0))
    for _ in range(900):
        vehicle.step(planner.plan(vehicle.state, ObstacleArrays.from_obstacles([])).setpoint, ENV.dt)
    assert abs(vehicle.state.position[1]) < 1.0


@pytest.mark.parametrize("algorithm", ["pid", "ifds", "ifds_mpc"])
def test_a_uav_pushed_past_the_goal_turns_back_to_it(algorithm):
    straight_river = _straight_river(600.0)
    f = CenterlineField(straight_river, goal=(500.0, 0.0))
    planner = {"pid": lambda: PidPlanner(f, ENV), "ifds": lambda: ifds_only_planner(f, ENV),
               "ifds_mpc": lambda: IfdsMpcPlanner(f, ENV)}[algorithm]()
    vehicle = PointMassVehicle(ENV, state(x=480.0, y=35.0))  # 35 m aside, 20 m short, flying on
    closest = np.inf
    for _ in range(600):
        vehicle.step(planner.plan(vehicle.state, ObstacleArrays.from_obstacles([])).setpoint, ENV.dt)
        closest = min(closest, float(np.hypot(*(vehicle.state.position[:2] - [500.0, 0.0]))))
    assert closest < 15.0  # the campaign's goal radius
    assert vehicle.state.position[0] < 600.0  # never out past the river's end
