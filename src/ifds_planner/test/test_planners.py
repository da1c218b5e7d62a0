"""MPC choice and constraints, fallback, baselines, reference fields, initial path (eq. 3-5 … 3-7)."""

import numpy as np
import pytest

from glintguard_common.river import River
from glintguard_common.state import FlightEnvelope, UAVState, wrap_angle
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid, gamma
from ifds_planner.baselines import PidPlanner, ifds_only_planner
from ifds_planner.core import PlannerCore
from ifds_planner.initial_path import PathField, random_initial_path, velocity_field
from ifds_planner.mpc import IfdsMpcPlanner, MPCConfig
from ifds_planner.reference import CenterlineField, LGVFOrbit

ENV = FlightEnvelope()


def state(x=100.0, y=0.0, vx=10.0, vy=0.0):
    return UAVState(0.0, [x, y, 100.0], [vx, vy, 0.0], float(np.arctan2(vy, vx)))


def column(x, y, r=10.0, **kw):
    return SuperEllipsoid(center=[x, y, 80.0], semi_axes=[r, r, 55.0], exponents=[1, 1, 2], **kw)


def test_mpc_passes_on_the_open_side(straight_river):
    planner = IfdsMpcPlanner(CenterlineField(straight_river), ENV)
    obs = ObstacleArrays.from_obstacles([column(135.0, 6.0)]).with_margin(6.0)  # centre left of the path
    result = planner.plan(state(), obs)
    assert result.status.feasible and not result.status.fallback_active
    assert result.setpoint.velocity[1] < 0  # turns right, away from the centre


def test_mpc_plan_respects_every_hard_constraint(straight_river):
    planner = IfdsMpcPlanner(CenterlineField(straight_river), ENV)
    obs = ObstacleArrays.from_obstacles([column(130.0, -2.0), column(160.0, 25.0, velocity=[0, -1, 0])])
    obs = obs.with_margin(6.0)
    result = planner.plan(state(), obs)
    path = result.predicted_path
    v = np.diff(path, axis=0) / ENV.dt
    psi = np.arctan2(v[:, 1], v[:, 0])
    theta = np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1]))
    assert np.all(np.abs(wrap_angle(np.diff(np.concatenate(([0.0], psi))))) <= ENV.max_turn_rate * ENV.dt + 1e-9)
    assert np.all((theta >= ENV.min_flight_path_angle - 1e-9) & (theta <= ENV.max_flight_path_angle + 1e-9))
    assert np.all((path[:, 2] >= ENV.min_altitude) & (path[:, 2] <= ENV.max_altitude))
    c, a = obs.at(ENV.dt * np.arange(len(path)))
    assert np.all(gamma(path, obs, center=c, axes=a) > 1.0)


@pytest.mark.parametrize("compiled", [True, False])
def test_an_obstacle_beyond_the_modulated_few_still_bounds_the_plan(straight_river, compiled):
    """Only the nearest obstacle modulates the field (max_obstacles 1); the one ahead, further by its
    surface, must still keep the chosen path out of it (and of its margin: Γ > 1 on the expanded one)."""
    planner = IfdsMpcPlanner(CenterlineField(straight_river), ENV, MPCConfig(max_obstacles=1, compiled=compiled))
    obs = ObstacleArrays.from_obstacles([column(100.0, 17.0, r=2.0), column(118.0, 0.0, r=2.0)]).with_margin(3.0)
    s = state()
    assert planner._in_range(s.position, obs).center[:, 1].tolist() == [17.0]  # the side one is modulated
    path = planner.plan(s, obs).predicted_path
    c, a = obs.at(ENV.dt * np.arange(len(path)))
    assert np.all(gamma(path, obs, center=c, axes=a) > 1.0)


def test_mpc_picks_the_cheapest_feasible_candidate(straight_river):
    planner = IfdsMpcPlanner(CenterlineField(straight_river), ENV)
    obs = ObstacleArrays.from_obstacles([column(140.0, 3.0)]).with_margin(6.0)
    s = state()
    params = planner.candidates(s, planner._in_range(s.position, obs))
    cost = planner.score(planner.rollout(s, planner._in_range(s.position, obs), params, None))
    best = int(np.argmin(cost))
    planner.reset()
    result = planner.plan(s, obs)
    expected = planner.rollout(s, planner._in_range(s.position, obs), params, None).velocities[best, 1]
    np.testing.assert_allclose(result.setpoint.velocity, expected)
    assert np.isfinite(cost[best]) and np.all(cost[np.isfinite(cost)] >= cost[best])


def _fly(planner, s, obs, steps):
    """Ideal tracking of the planner's setpoints: (C, 3) positions and the modes."""
    positions, modes = [], set()
    for _ in range(steps):
        result = planner.plan(s, obs)
        s = UAVState(s.t + ENV.dt, result.setpoint.position, result.setpoint.velocity, result.setpoint.yaw)
        positions.append(s.position)
        modes.add(result.status.mode)
    return np.array(positions), modes


@pytest.mark.parametrize("bank", [True, False])
def test_mpc_passes_a_shadow_by_the_bank_over_the_water(straight_river, bank):
    # the UAV 10 m inside the left bank (y = 50), a shadow ahead that reaches 2 m short of it with the
    # margin: its natural side (the left) lies over land, the way over the water is to the right
    obs = ObstacleArrays.from_obstacles([column(150.0, 30.0, r=12.0)]).with_margin(6.0)
    path, modes = _fly(IfdsMpcPlanner(CenterlineField(straight_river), ENV, MPCConfig(bank_constraint=bank)),
                       state(y=40.0), obs, 150)
    assert np.all(gamma(path, obs) > 1.0) and "fallback" not in modes
    if bank:
        assert np.all(np.abs(path[:, 1]) <= 50.0 + 1e-9)
    else:  # the test's premise: unconstrained, the left is the cheaper side
        assert path[:, 1].max() > 50.0


def test_mpc_over_land_comes_back_over_the_water(straight_river):
    # beyond the bank (after an escape): feasible as long as no rollout point gets further out
    planner = IfdsMpcPlanner(CenterlineField(straight_river), ENV, MPCConfig(bank_constraint=True))
    path, modes = _fly(planner, state(y=60.0), ObstacleArrays.from_obstacles([]), 100)
    assert modes == {"track"} and np.all(np.diff(np.abs(path[:, 1])) <= 1e-9) and abs(path[-1, 1]) < 50.0


@pytest.mark.parametrize("escape", [True, False])
def test_all_infeasible_gives_the_fallback(straight_river, escape):
    planner = IfdsMpcPlanner(CenterlineField(straight_river), ENV, MPCConfig(escape=escape))
    # a wall across the river rushing at the UAV faster than its top speed: nothing escapes it
    wall = SuperEllipsoid(center=[112.0, 0.0, 80.0], semi_axes=[3.0, 400.0, 200.0], velocity=[-15.0, 0, 0])
    result = planner.plan(state(), ObstacleArrays.from_obstacles([wall]))
    assert result.status.fallback_active and not result.status.feasible and result.status.mode == "fallback"
    assert np.all(np.isfinite(result.setpoint.velocity)) and np.all(np.isfinite(result.predicted_path))
    speed = np.linalg.norm(result.setpoint.velocity)
    if escape:  # one step of the vehicle model: the speed changes by at most a_max·ΔT
        assert abs(speed - 10.0) <= ENV.max_acceleration * ENV.dt + 1e-9
    else:
        assert speed <= 0.5 * 10.0 + 1e-9


def test_no_obstacles_tracks_the_river(straight_river):
    for planner in (IfdsMpcPlanner(CenterlineField(straight_river), ENV),
                    ifds_only_planner(CenterlineField(straight_river), ENV),
                    PidPlanner(CenterlineField(straight_river), ENV)):
        result = planner.plan(state(), ObstacleArrays.from_obstacles([]))
        np.testing.assert_allclose(result.setpoint.velocity, [10.0, 0.0, 0.0], atol=1e-6)


@pytest.mark.parametrize("exit_speed", [1.0, 2.0])
def test_from_inside_a_margin_every_feasible_plan_gets_out_at_the_exit_speed(straight_river, exit_speed):
    """A UAV 13 m from the centre of a 10 m shadow with a 6 m margin, flying round it: a plan that stays 13 m
    off is "no deeper than now", but the window's end must lie exit speed × N·ΔT further from the circle."""
    obs = ObstacleArrays.from_obstacles([column(100.0, 13.0)]).with_margin(6.0)
    start = state(100.0, 0.0, 10.0, 0.0)
    config = MPCConfig(exit_speed_m_s=exit_speed)
    result = IfdsMpcPlanner(CenterlineField(straight_river), ENV, config).plan(start, obs)
    gain = exit_speed * config.horizon * ENV.dt
    if result.status.feasible:
        end = result.predicted_path[-1, :2]
        assert np.hypot(end[0] - 100.0, end[1] - 13.0) >= 13.0 + gain - 1e-6
    # without the rule the cheapest plan ends less far out: the rule is what moves it
    loose = IfdsMpcPlanner(CenterlineField(straight_river), ENV, MPCConfig(exit_speed_m_s=0.0)).plan(start, obs)
    assert loose.status.feasible
    assert np.hypot(*(loose.predicted_path[-1, :2] - [100.0, 13.0])) < 13.0 + gain


def test_start_inside_an_obstacle_never_gives_nan(straight_river):
    core = PlannerCore(IfdsMpcPlanner(CenterlineField(straight_river), ENV), ENV)
    core.on_state(state())
    core.on_obstacles(ObstacleArrays.from_obstacles([column(100.0, 2.0)]), 0.0)
    result = core.tick(0.0)
    assert np.all(np.isfinite(result.setpoint.position)) and np.all(np.isfinite(result.setpoint.velocity))


def test_core_holds_on_stale_state_and_waits_for_a_first_state(straight_river):
    core = PlannerCore(PidPlanner(CenterlineField(straight_river), ENV), ENV)
    assert core.tick(0.0) is None
    core.on_state(state())
    result = core.tick(5.0)
    assert result.status.mode == "hold" and np.all(result.setpoint.velocity == 0)
    np.testing.assert_allclose(result.setpoint.position, [100.0, 0.0, 100.0])


def test_centerline_field_lateral_correction(straight_river):
    f = CenterlineField(straight_river)
    for e in (-40.0, -5.0, 0.0, 12.0):
        u = f(np.array([200.0, e, 100.0]))
        course = np.arctan2(u[1], u[0])
        assert course == pytest.approx(-f.approach_angle * 2 / np.pi * np.arctan(e / f.lateral_scale))
        assert np.linalg.norm(u) == pytest.approx(10.0)


def test_centerline_field_turns_onto_the_goal(straight_river):
    f = CenterlineField(straight_river, goal=(500.0, 0.0), goal_capture_m=40.0)
    plain = CenterlineField(straight_river)
    before = np.array([300.0, 20.0, 100.0])  # short of the capture zone: the plain field
    np.testing.assert_allclose(f(before), plain(before))
    past = np.array([540.0, 30.0, 100.0])  # beyond the goal: straight back at it
    u = f(past)
    np.testing.assert_allclose(u[:2] / np.linalg.norm(u[:2]), np.array([-40.0, -30.0]) / 50.0)
    half = np.array([480.0, 0.0, 100.0])  # half-way in, on the centerline: both point down the river
    np.testing.assert_allclose(f(half), plain(half))
    assert np.linalg.norm(f(past)) == pytest.approx(10.0)


def test_lgvf_orbit_is_tangent_on_the_circle_and_converges():
    f = LGVFOrbit(center=(0.0, 0.0), radius=50.0)
    ang = np.linspace(0, 2 * np.pi, 9)
    pts = np.stack((50 * np.cos(ang), 50 * np.sin(ang), np.full(9, 100.0)), 1)
    u = f(pts)
    np.testing.assert_allclose(np.sum(u[:, :2] * pts[:, :2], axis=1), 0.0, atol=1e-9)
    assert np.all(pts[:, 0] * u[:, 1] - pts[:, 1] * u[:, 0] > 0)  # counter-clockwise
    assert f(np.array([[200.0, 0, 100.0]]))[0, 0] < 0  # outside: inward


@pytest.mark.parametrize("goal", [[400.0, 50.0, 90.0], [-200.0, 0.0, 100.0]])  # ahead; behind the start
def test_random_initial_path_meets_eq_3_6(goal):
    path = random_initial_path(np.array([0.0, 0.0, 100.0]), np.array(goal), ENV, np.random.default_rng(3))
    np.testing.assert_allclose(path[-1], goal)
    v = velocity_field(path, ENV.dt)
    np.testing.assert_allclose(v, np.diff(path, axis=0) / ENV.dt)
    psi = np.arctan2(v[:-1, 1], v[:-1, 0])
    theta = np.arctan2(v[:-1, 2], np.hypot(v[:-1, 0], v[:-1, 1]))
    assert np.all(np.abs(wrap_angle(np.diff(psi))) <= ENV.max_turn_rate * ENV.dt + 1e-9)
    assert np.all((theta >= ENV.min_flight_path_angle - 1e-9) & (theta <= ENV.max_flight_path_angle + 1e-9))
    assert np.all((path[:, 2] >= ENV.min_altitude) & (path[:, 2] <= ENV.max_altitude))
    field = PathField(path, ENV.dt, 10.0)
    assert np.linalg.norm(field(path[:1])) == pytest.approx(10.0)


def test_mpc_rollouts_fly_the_dfaa_command_and_stay_in_the_band(straight_river):
    from glintguard_common.state import AltitudeCommand

    planner = IfdsMpcPlanner(CenterlineField(straight_river), ENV)
    empty = ObstacleArrays.from_obstacles([])
    descend = planner.plan(state(), empty, AltitudeCommand(0.0, 40.0, True, max_rate=3.0))
    z = descend.predicted_path[:, 2]
    assert np.all(np.diff(z) < 0) and z[-1] < 100.0 - 3.0  # the 2 s window sees the descent
    assert descend.setpoint.velocity[2] < 0 and descend.status.feasible
    # from just below the floor (a descent that undershot): feasible, and it climbs back
    low = UAVState(0.0, [100.0, 0.0, ENV.min_altitude - 0.05], [10.0, 0.0, -0.2], 0.0)
    result = planner.plan(low, empty, AltitudeCommand(0.0, ENV.min_altitude, True))
    assert result.status.feasible
    assert np.all(result.predicted_path[1:, 2] >= low.position[2] - 1e-9)
    # a column whose bottom the flow would dive under is never followed below h_min
    col = ObstacleArrays.from_obstacles([column(125.0, 1.0)]).with_margin(6.0)
    near_floor = UAVState(0.0, [100.0, 0.0, ENV.min_altitude], [10.0, 0.0, 0.0], 0.0)
    path = planner.plan(near_floor, col, AltitudeCommand(0.0, ENV.min_altitude, True)).predicted_path
    assert np.all(path[:, 2] >= ENV.min_altitude - 1e-9)


def test_the_node_core_flies_to_the_mission_goal(tmp_path, straight_river):
    import json

    from ifds_planner.core import PlannerNodeConfig, build_planner_core

    river = {"centerline": straight_river.centerline.tolist(), "half_width": straight_river.half_width.tolist()}
    for goal, expected in (([500.0, 0.0, 100.0], (500.0, 0.0)), (None, None)):
        mission = tmp_path / "mission.json"
        mission.write_text(json.dumps({"river": river} | ({"goal": goal} if goal else {})))
        core = build_planner_core(PlannerNodeConfig(mission_file=str(mission)))
        assert core.planner.field.goal == expected
    mission.write_text(json.dumps({"river": river, "goal": "north"}))
    with pytest.raises(ValueError, match="goal"):
        build_planner_core(PlannerNodeConfig(mission_file=str(mission)))


def _drifting(center, velocity, oid=0):
    return ObstacleArrays.from_obstacles([SuperEllipsoid(center=center, semi_axes=[8.0, 8.0, 55.0],
                                                         velocity=velocity, obstacle_id=oid)])


def test_the_centre_filter_follows_a_drifting_obstacle_without_lag_and_averages_noise():
    """ĉ ← ĉ + α(z − ĉ) after predicting along the reported velocity: exact measurements of a constant drift
    pass unchanged, and white noise of σ leaves σ·√(α/(2 − α)) (the filter's steady-state variance)."""
    from ifds_planner.core import CoreConfig

    river = River(np.array([[0.0, 0.0], [400.0, 0.0]]), np.array([50.0, 50.0]))
    env = FlightEnvelope()
    core = PlannerCore(PidPlanner(CenterlineField(river), env), env, CoreConfig(centre_filter_gain=0.1))
    v = np.array([0.6, -0.3, 0.0])
    for k in range(50):
        t = 0.1 * k
        core.on_obstacles(_drifting(np.array([100.0, 5.0, 80.0]) + v * t, v), t)
    np.testing.assert_allclose(core.obstacles.center[0], np.array([100.0, 5.0, 80.0]) + v * 4.9, atol=1e-9)
    rng = np.random.default_rng(3)
    errors = []
    for k in range(50, 4050):
        t = 0.1 * k
        truth = np.array([100.0, 5.0, 80.0]) + v * t
        core.on_obstacles(_drifting(truth + np.append(rng.normal(0.0, 3.0, 2), 0.0), v), t)
        errors.append(core.obstacles.center[0, :2] - truth[:2])
    assert np.std(errors[100:]) == pytest.approx(3.0 * np.sqrt(0.1 / 1.9), rel=0.1)
    core.on_obstacles(_drifting([0.0, 0.0, 80.0], [0.0, 0.0, 0.0], oid=7), 500.0)  # a new id: taken as measured
    np.testing.assert_array_equal(core.obstacles.center[0], [0.0, 0.0, 80.0])
