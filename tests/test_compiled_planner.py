"""The compiled IFDS+MPC cycle (ifds_planner.kernel) against the numpy reference it replaces.

On planning problems recorded from a dense flight (every cycle's state, perceived obstacles, DFAA command
and the planner's memory of passing sides and last parameters) and on random ones (curved rivers, some
sampled finely enough that the window takes River.project's nearest-vertex path, 0–8 obstacles of mixed
exponents, moving and growing, goals inside the capture zone, DFAA commands, starts near and beyond the
banks), both planners must choose
the same candidate, with costs, setpoints and the remembered state equal within 1e-9.
"""

import copy
from dataclasses import replace

import numpy as np
import pytest

from glintguard_common.river import River
from glintguard_common.state import AltitudeCommand, FlightEnvelope, UAVState
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid
from glintguard_sim.flight.closed_loop import SimConfig, run_episode
from glintguard_sim.world.scenario import generate
from ifds_planner import kernel
from ifds_planner.mpc import IfdsMpcPlanner, MPCConfig
from ifds_planner.reference import CenterlineField

TOL = 1e-9


def _pair(field, envelope, config):
    return (IfdsMpcPlanner(field, envelope, replace(config, compiled=True)),
            IfdsMpcPlanner(field, envelope, replace(config, compiled=False)))


def _assert_same_cycle(compiled, reference, state, obstacles, altitude):
    obs = reference._in_range(state.position, obstacles)
    params = reference.candidates(state, obs)
    a = compiled._kernel.evaluate(state, obs, params, altitude)
    assert a is not None, "the kernel declined the problem: the planner would fall back to numpy"
    b = reference.evaluate(state, obs, params, altitude)
    finite = np.isfinite(b.cost)
    np.testing.assert_array_equal(np.isfinite(a.cost), finite)
    np.testing.assert_allclose(a.cost[finite], b.cost[finite], rtol=TOL, atol=TOL)
    assert reference.choose(a) == reference.choose(b)
    np.testing.assert_allclose(a.positions, b.positions, rtol=TOL, atol=TOL)
    ra, rb = compiled.plan(state, obstacles, altitude), reference.plan(state, obstacles, altitude)
    for name in ("position", "velocity"):
        np.testing.assert_allclose(getattr(ra.setpoint, name), getattr(rb.setpoint, name), rtol=TOL, atol=TOL)
    assert abs(ra.setpoint.yaw - rb.setpoint.yaw) <= TOL and abs(ra.setpoint.yaw_rate - rb.setpoint.yaw_rate) <= TOL
    assert (ra.status.mode, ra.status.feasible) == (rb.status.mode, rb.status.feasible)
    assert compiled._sides == reference._sides
    np.testing.assert_array_equal(compiled._last, reference._last)


@pytest.fixture(scope="module")
def recorded():
    """Every 5th cycle of dense seed 7 flown by the numpy planner, with the planner's memory before it."""
    problems = []
    original = IfdsMpcPlanner.plan

    def recording(self, state, obstacles, altitude=None):
        if self.optimise and len(problems) < 400:
            problems.append((state, obstacles, altitude, copy.deepcopy(self._sides), copy.deepcopy(self._last)))
        return original(self, state, obstacles, altitude)

    scenario = generate("dense", 7)
    cfg = SimConfig(mpc=MPCConfig(compiled=False))
    IfdsMpcPlanner.plan = recording
    try:
        run_episode(scenario, "ifds_mpc", cfg)
    finally:
        IfdsMpcPlanner.plan = original
    field = CenterlineField(scenario.river, cfg.envelope.cruise_speed, scenario.survey_altitude,
                            goal=(float(scenario.goal[0]), float(scenario.goal[1])))
    return field, cfg, problems[::5]


def test_the_compiled_cycle_equals_the_reference_on_a_recorded_flight(recorded):
    field, cfg, problems = recorded
    assert len(problems) >= 40 and any(len(p[1]) for p in problems)
    compiled, reference = _pair(field, cfg.envelope, cfg.mpc)
    for state, obstacles, altitude, sides, last in problems:
        for planner in (compiled, reference):
            planner._sides, planner._last = dict(sides), None if last is None else last.copy()
        _assert_same_cycle(compiled, reference, state, obstacles, altitude)
    assert kernel.rollout_score.signatures, "the kernel ran as Python, not compiled by numba"


def _random_problem(rng: np.random.Generator):
    spacing = rng.choice([0.4, 2.0, 15.0])  # 0.4 m: the window exceeds 128 vertices (nearest-vertex search)
    x = np.arange(0.0, 600.0 + spacing, spacing)
    river = River(np.stack((x, rng.uniform(5, 40) * np.sin(x / rng.uniform(40, 150))), axis=1),
                  rng.uniform(30, 70) + 10 * np.cos(x / 90.0))
    goal = (float(rng.uniform(140, 200)), 0.0) if rng.random() < 0.5 else None
    field = CenterlineField(river, goal=goal)
    s = rng.uniform(60, 160)
    xy = river.point_at(s) + rng.normal(0, 10, 2)
    heading = rng.uniform(-np.pi, np.pi) if rng.random() < 0.2 else 0.0
    speed = rng.uniform(0.0, 12.0) if rng.random() < 0.3 else 10.0
    state = UAVState(0.0, [xy[0], xy[1], rng.uniform(30, 118)],
                     [speed * np.cos(heading), speed * np.sin(heading), rng.uniform(-1, 1)])
    # a fifth of them around the start, whose margin the UAV begins inside (the exit rule binds)
    ahead = (0.0, 8.0) if rng.random() < 0.2 else (10.0, 70.0)
    obstacles = [SuperEllipsoid(center=[xy[0] + rng.uniform(*ahead), xy[1] + rng.uniform(-30, 30), 80.0],
                                semi_axes=[rng.uniform(3, 15), rng.uniform(3, 15), 55.0],
                                exponents=[rng.choice([1.0, 2.0, 1.5]), rng.choice([1.0, 2.0]), 2.0],
                                yaw=rng.uniform(0, np.pi), velocity=[rng.normal(0, 1), rng.normal(0, 1), 0.0],
                                growth=[rng.normal(0, 0.2), rng.normal(0, 0.2), 0.0], obstacle_id=i)
                 for i in range(int(rng.integers(0, 9)))]
    obs = ObstacleArrays.from_obstacles(obstacles).with_margin(float(rng.uniform(0, 6)))
    altitude = [None, float(rng.uniform(40, 100)), AltitudeCommand(0.0, float(rng.uniform(40, 100)), True)][
        int(rng.integers(0, 3))]
    # a bank margin of 30 m puts the random starts near (or beyond) the bank: the constraint binds
    config = MPCConfig(horizon=int(rng.choice([5, 20, 30])), rho=float(rng.choice([1.5, 1.2])),
                       exit_speed_m_s=float(rng.choice([0.0, 1.0, 3.0])),
                       bank_constraint=bool(rng.random() < 0.8), bank_margin_m=float(rng.choice([0.0, 30.0])))
    return field, config, state, obs, altitude


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_cycle_equals_the_reference_on_random_problems(seed):
    rng = np.random.default_rng(seed)
    for _ in range(25):
        field, config, state, obs, altitude = _random_problem(rng)
        compiled, reference = _pair(field, FlightEnvelope(), config)
        sides = {int(i): float(rng.choice([0.0, np.pi])) for i in obs.ids if rng.random() < 0.3}
        for planner in (compiled, reference):
            planner._sides = dict(sides)
        _assert_same_cycle(compiled, reference, state, obs, altitude)
        _assert_same_cycle(compiled, reference, state, obs, altitude)  # a second cycle: with the memory of the first
