"""Speed of one IFDS+MPC cycle (target: median ≤ 2 ms at N = 20 with 8 obstacles in range).

Run with `make bench`. The scaling cases show the cost against N and K.
"""

import numpy as np
import pytest

from glintguard_common.river import River
from glintguard_common.state import FlightEnvelope, UAVState
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid
from ifds_planner.mpc import IfdsMpcPlanner, MPCConfig
from ifds_planner.reference import CenterlineField


def setup(horizon: int, k: int):
    x = np.arange(0.0, 801.0, 2.0)
    river = River(np.stack((x, 15 * np.sin(x / 80)), axis=1), np.full(len(x), 50.0))
    rng = np.random.default_rng(0)
    obs = [SuperEllipsoid(center=[125 + 5 * i, rng.uniform(-35, 35), 80], semi_axes=[8, 6, 55],
                          exponents=[1, 2, 2], yaw=rng.uniform(0, 3), velocity=[0, 0.5, 0], obstacle_id=i)
           for i in range(k)]
    arrays = ObstacleArrays.from_obstacles(obs).with_margin(6.0)
    planner = IfdsMpcPlanner(CenterlineField(river), FlightEnvelope(), MPCConfig(horizon=horizon))
    state = UAVState(0.0, [100.0, 0.0, 100.0], [10.0, 0.0, 0.0])
    assert len(planner._in_range(state.position, arrays)) == k
    return planner, state, arrays


@pytest.mark.parametrize("horizon,k", [(20, 8)] + [(n, 8) for n in (5, 10, 30)] + [(20, k) for k in (1, 4)])
def test_mpc_step(benchmark, horizon, k):
    planner, state, obs = setup(horizon, k)
    result = benchmark(planner.plan, state, obs)
    assert np.all(np.isfinite(result.setpoint.velocity))
