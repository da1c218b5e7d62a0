"""The CEM refinement of the grid's winner (ifds_planner.refine): it moves toward a known optimum,
never returns a candidate costlier than the one it started from, and a refined plan is as feasible
and reproducible as the grid's."""

from types import SimpleNamespace

import numpy as np
import pytest

from glintguard_common.state import FlightEnvelope, UAVState
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid, gamma
from ifds_planner.mpc import IfdsMpcPlanner, MPCConfig
from ifds_planner.reference import CenterlineField
from ifds_planner.refine import changes, refine

OPTIMUM = {"rho": np.array([3.0, 0.8]), "sigma": np.array([1.5, 2.5]), "speed": 0.85}


def bowl(cand):
    """A quadratic bowl in log ρ, log σ and the speed scale with its minimum 0 at OPTIMUM."""
    cost = (np.sum(np.log(cand["rho"] / OPTIMUM["rho"]) ** 2 + np.log(cand["sigma"] / OPTIMUM["sigma"]) ** 2,
                   axis=1) + (cand["speed"] - OPTIMUM["speed"]) ** 2)
    return SimpleNamespace(cost=cost)


def start():
    params = {"rho": np.array([[1.5, 1.5]]), "sigma": np.array([[1.0, 1.0]]), "speed": np.array([1.0]),
              "theta": np.zeros((1, 2)), "switches": np.zeros(1)}
    return params, float(bowl(params).cost[0])


def test_cem_moves_toward_the_optimum_and_never_returns_worse():
    params, cost0 = start()
    won = refine(bowl, params, 0, cost0, np.random.default_rng(1), rounds=4, samples=32, elite=4,
                 max_speed_scale=1.0)
    assert won is not None
    cand, ev, i = won
    assert ev.cost[i] < 0.3 * cost0  # most of the way down the bowl
    assert np.all(cand["theta"] == 0.0)  # the sides are the grid winner's
    # started at the optimum, nothing beats it: the grid winner stays
    at_opt = {"rho": OPTIMUM["rho"][None], "sigma": OPTIMUM["sigma"][None], "speed": np.array([OPTIMUM["speed"]]),
              "theta": np.zeros((1, 2)), "switches": np.zeros(1)}
    assert refine(bowl, at_opt, 0, 0.0, np.random.default_rng(1), 3, 24, 4, 1.0) is None


def test_a_refined_plan_is_feasible_no_costlier_than_the_grid_and_reproducible(straight_river):
    env = FlightEnvelope()
    obs = ObstacleArrays.from_obstacles([
        SuperEllipsoid(center=[135.0, 4.0, 80.0], semi_axes=[10.0, 8.0, 55.0], exponents=[1, 1, 2]),
        SuperEllipsoid(center=[165.0, -12.0, 80.0], semi_axes=[8.0, 8.0, 55.0], exponents=[2, 2, 2],
                       velocity=[0.0, 0.5, 0.0])]).with_margin(6.0)
    s = UAVState(0.0, [100.0, 0.0, 100.0], [10.0, 0.0, 0.0])
    grid = IfdsMpcPlanner(CenterlineField(straight_river), env).plan(s, obs)
    refined = [IfdsMpcPlanner(CenterlineField(straight_river), env, MPCConfig(refine_rounds=3)).plan(s, obs)
               for _ in range(2)]
    assert refined[0].status.feasible and refined[0].status.best_cost <= grid.status.best_cost
    np.testing.assert_array_equal(refined[0].setpoint.velocity, refined[1].setpoint.velocity)
    path = refined[0].predicted_path
    c, a = obs.at(env.dt * np.arange(len(path)))
    assert np.all(gamma(path, obs, center=c, axes=a) > 1.0) and np.all(np.isfinite(path))


def test_slowing_down_is_a_switch_and_the_return_to_full_speed_is_not():
    """The hysteresis keeps the MPC from chattering between speed scales, but must not hold a slower
    one: from a hover both scales' rollouts start alike, and a paid return to V0 locked 0.6·V0."""
    last = {"rho": np.array([[1.5]]), "sigma": np.array([[1.0]]), "speed": np.array([0.6])}
    faster = {"rho": np.array([[1.5]]), "sigma": np.array([[1.0]]), "speed": np.array([1.0])}
    assert changes(faster, last)[0] == 0.0
    assert changes(last, faster)[0] == pytest.approx(1.0)  # 0.4 of the speed scale down: one switch
