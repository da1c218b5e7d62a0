"""Speed of one IFDS+MPC cycle, compiled (numba) and the numpy reference, in the same run.

Targets (compiled): median ≤ 1 ms at N = 20 with 8 obstacles in range and all 48 candidates, ≤ 0.3 ms
with no obstacle in range, for the optimiser's cycle (the survival map off); the survival map
(``ifds_planner.viability``, on in flight) ≤ 10 ms on its own. Run with `make bench`; the grid shows
the scaling in N and in K.
"""

import subprocess
import sys

import numpy as np
import pytest

from glintguard_common.river import River
from glintguard_common.state import FlightEnvelope, UAVState
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid
from ifds_planner.mpc import IfdsMpcPlanner, MPCConfig
from ifds_planner.reference import CenterlineField


def setup(horizon: int, k: int, compiled: bool = True, viability_horizon_s: float = 0.0):
    x = np.arange(0.0, 801.0, 2.0)
    river = River(np.stack((x, 15 * np.sin(x / 80)), axis=1), np.full(len(x), 50.0))
    rng = np.random.default_rng(0)
    obs = [SuperEllipsoid(center=[125 + 5 * i, rng.uniform(-35, 35), 80], semi_axes=[8, 6, 55],
                          exponents=[1, 2, 2], yaw=rng.uniform(0, 3), velocity=[0, 0.5, 0], obstacle_id=i)
           for i in range(k)]
    arrays = ObstacleArrays.from_obstacles(obs).with_margin(6.0)
    config = MPCConfig(horizon=horizon, compiled=compiled, viability_horizon_s=viability_horizon_s)
    planner = IfdsMpcPlanner(CenterlineField(river), FlightEnvelope(), config)
    state = UAVState(0.0, [100.0, 0.0, 100.0], [10.0, 0.0, 0.0])
    assert len(planner._in_range(state.position, arrays)) == k
    return planner, state, arrays


TARGETS_S = {(20, 8): 1e-3, (20, 0): 0.3e-3}  # compiled; the other cases show the scaling
CASES = [(20, 8), (20, 0)] + [(n, 8) for n in (5, 10, 30)] + [(20, k) for k in (1, 4)]


@pytest.mark.parametrize("backend", ["compiled", "numpy"])
@pytest.mark.parametrize("horizon,k", CASES)
def test_mpc_step(benchmark, target, horizon, k, backend):
    planner, state, obs = setup(horizon, max(k, 1), backend == "compiled")
    if k == 0:
        obs = obs.subset(np.zeros(0, dtype=int))
    benchmark.extra_info["candidates"] = planner.plan(state, obs).status.candidates  # also the warm-up
    result = benchmark(planner.plan, state, obs)
    assert np.all(np.isfinite(result.setpoint.velocity))
    if backend == "compiled" and (horizon, k) in TARGETS_S:
        target(TARGETS_S[horizon, k])


def test_first_compiled_cycle(benchmark):
    """What the first cycles of a fresh process cost (the kernel loaded from numba's on-disk cache, two
    cycles run): ``warm_up`` in a new interpreter, its own timing in extra_info (the benchmark's time
    includes the interpreter's start and the imports). Target: ≤ 5 s, inside the launch's first-setpoint time."""
    code = "from ifds_planner.warm import warm_up; print(warm_up())"
    seconds = []

    def fresh() -> None:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        seconds.append(float(out.stdout.split()[-1]))

    benchmark.pedantic(fresh, rounds=3, iterations=1)
    benchmark.extra_info["warm_up_s"] = seconds
    assert max(seconds) <= 5.0, seconds


@pytest.mark.parametrize("k", [8, 60])
def test_survival_map(benchmark, target, k):
    """The survival map alone (15 s in 30 layers of 2 m cells, the river's banks): what every cycle in
    flight adds to the optimiser's. Target ≤ 10 ms with the bench's 8 obstacles and with 60, a crowded
    reach of the physical family."""
    planner, state, obs = setup(20, 8, viability_horizon_s=MPCConfig().viability_horizon_s)
    if k > 8:
        rng = np.random.default_rng(1)
        obs = ObstacleArrays.from_obstacles([SuperEllipsoid(
            center=[rng.uniform(50, 250), rng.uniform(-45, 45), 80], semi_axes=rng.uniform(3, 15, 3) + [0, 0, 50],
            exponents=[1, 1, 1], yaw=rng.uniform(0, 3), velocity=[rng.uniform(-2, 2), rng.uniform(-2, 2), 0])
            for _ in range(k)]).with_margin(6.0)
    survival = benchmark(planner._viability.survival, state.position, obs)
    assert survival.seconds(state.position, 0.0) <= survival.horizon_s
    target(10e-3)


def test_mpc_step_with_the_survival_map(benchmark):
    """The whole cycle as flown: the optimiser and the survival map (no target of its own: the sum of
    the two above)."""
    planner, state, obs = setup(20, 8, viability_horizon_s=MPCConfig().viability_horizon_s)
    result = benchmark(planner.plan, state, obs)
    assert np.all(np.isfinite(result.setpoint.velocity))


def test_escape_step(benchmark, target):
    """One cycle of the escape manoeuvre alone (64 commands, each reversal also by a stop: 128 × 50
    steps, 8 obstacles; numpy): what a fallback cycle adds to the MPC's. Target ≤ 10 ms, a tenth of
    the 10 Hz period."""
    from ifds_planner.escape import Escape

    _, state, obs = setup(20, 8)
    escape = Escape(FlightEnvelope())
    velocity, _ = benchmark(escape.plan, state, obs, np.array([10.0, 0.0, 0.0]))
    assert np.all(np.isfinite(velocity))
    target(10e-3)
