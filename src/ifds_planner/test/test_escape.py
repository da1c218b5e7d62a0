"""The escape manoeuvre (the MPC's fallback): its clearance measure and what it does with shadows
it cannot pass, against geometry and kinematics worked out by hand."""

import numpy as np
import pytest

from glintguard_common.river import River
from glintguard_common.state import FlightEnvelope, UAVState
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid, gamma
from ifds_planner.escape import Escape, EscapeConfig, clearance
from ifds_planner.viability import SurvivalMap

ENV = FlightEnvelope()  # V0 10 m/s, top speed 12 m/s, 4 m/s²
AHEAD = np.array([10.0, 0.0, 0.0])  # the reference flow: along +x


def uav(x=100.0, vx=10.0):
    return UAVState(0.0, [x, 0.0, 100.0], [vx, 0.0, 0.0], 0.0)


def disc(x, y, r, margin=6.0, velocity=(0.0, 0.0, 0.0)):
    """A round shadow column of radius r, expanded by the safety margin, centred at the UAV's height."""
    ob = SuperEllipsoid(center=[x, y, 100.0], semi_axes=[r, r, 300.0], exponents=[1, 1, 1], velocity=velocity)
    return ObstacleArrays.from_obstacles([ob]).with_margin(margin)


@pytest.mark.parametrize("distance, expected", [(3.0, 3.0), (0.5, 0.5), (6.0, 6.0), (20.0, 6.0), (-4.0, -4.0)])
def test_clearance_to_a_round_shadow_is_the_distance_to_its_edge_up_to_the_margin(distance, expected):
    obs = disc(0.0, 0.0, 10.0)
    path = np.array([[[10.0 + distance, 0.0, 100.0]], [[0.0, -(10.0 + distance), 100.0]]])  # (2, 1, 3)
    np.testing.assert_allclose(clearance(path, obs, np.zeros(1)), [[expected]] * 2, atol=1e-9)


def test_clearance_follows_the_shadow_s_motion_step_by_step():
    obs = disc(0.0, 0.0, 10.0, velocity=(2.0, 0.0, 0.0))
    path = np.tile([[20.0, 0.0, 100.0]], (1, 3, 1))  # a point that stays put while the shadow comes at it
    # edge at 10, 12, 14 m at t = 0, 1, 2 s: clearances 10 (capped at 6), 8 (6), 6
    np.testing.assert_allclose(clearance(path, obs, np.array([0.0, 1.0, 2.0])), [[6.0, 6.0, 6.0]])
    np.testing.assert_allclose(clearance(path, obs, np.array([0.0, 3.0, 6.0])), [[6.0, 4.0, -2.0]])


def test_without_shadows_the_escape_flies_the_reference_at_the_top_speed():
    velocity, path = Escape(ENV).plan(uav(), ObstacleArrays.from_obstacles([]), AHEAD)
    assert velocity[1] == pytest.approx(0.0, abs=1e-9) and velocity[0] > 10.0  # accelerating along +x
    assert np.all(np.diff(path[:, 0]) > 0) and np.max(np.linalg.norm(np.diff(path, axis=0), axis=1)) \
        == pytest.approx(ENV.max_speed * ENV.dt)


def test_a_shadow_rushing_head_on_turns_the_uav_back_and_it_keeps_out():
    """A wall across the river closes at 3 m/s from 25 m ahead of a UAV at 10 m/s. Forward, or
    stopping (12.5 m at 4 m/s²), it meets the wall; a UAV that brakes and turns back is faster than
    the wall (12 m/s against 3), so the best escape never enters it."""
    wall = SuperEllipsoid(center=[128.0, 0.0, 80.0], semi_axes=[3.0, 400.0, 200.0], exponents=[1, 2, 1],
                          velocity=[-3.0, 0.0, 0.0])
    obs = ObstacleArrays.from_obstacles([wall]).with_margin(6.0)
    velocity, path = Escape(ENV).plan(uav(), obs, AHEAD)
    c, a = obs.at(ENV.dt * np.arange(len(path)))
    assert np.all(gamma(path, obs, center=c, axes=a / obs.expansion) > 1.0)  # never in the shadow
    assert velocity[0] < 10.0 and path[-1, 0] < path[0, 0] + 12.5  # braking, and back behind a full stop


def test_a_shadow_overtaking_the_uav_is_outrun():
    """A round shadow 8 m behind the UAV follows it at 6 m/s: flying on at the top speed keeps the
    full margin, where slowing or turning would let it catch up."""
    obs = disc(80.0, 0.0, 12.0, velocity=(6.0, 0.0, 0.0))  # its edge at x = 92, the UAV at 100
    velocity, path = Escape(ENV).plan(uav(), obs, AHEAD)
    assert velocity[0] > 10.0 and abs(velocity[1]) < 1e-9
    assert np.min(clearance(path[None, 1:], obs, ENV.dt * np.arange(1, len(path)))) == pytest.approx(6.0)


def test_a_command_behind_the_uav_brakes_before_it_turns():
    """Straight back from 10 m/s: a turn at speed (ω_max 0.5 rad/s) would swing out on a 20 m
    radius, 40 m to the side. Braking along the heading to the crawl first stops within the
    braking distance v²/2a = 12.5 m, and the speed never rises before the heading is past 90°."""
    pos, vel = Escape(ENV).rollout(uav(), np.array([[-ENV.max_speed, 0.0, 0.0]]))
    speed = np.linalg.norm(vel[0, :, :2], axis=1)
    turned = int(np.argmax(vel[0, :, 0] < 0.0))  # the first step flown with a backward component
    assert turned > 0 and np.all(np.diff(speed[:turned]) <= 1e-9)
    assert speed[turned - 1] <= min(EscapeConfig().speeds) * ENV.cruise_speed + 1e-9
    assert np.max(pos[0, :, 0]) <= 100.0 + 12.5 + 1e-6
    assert np.max(np.abs(pos[0, :, 1])) < ENV.cruise_speed / ENV.max_turn_rate  # inside one turn radius


def test_from_inside_a_shadow_the_escape_takes_the_shortest_way_out():
    """A hovering UAV 6 m inside a round shadow of radius 20 m whose centre lies 14 m ahead, on the
    reference: every command starts at the same depth, and going on (more progress) only goes
    deeper or stays in longer. The quickest way out is straight back, away from the centre."""
    obs = disc(114.0, 0.0, 20.0)
    velocity, path = Escape(ENV).plan(uav(vx=0.0), obs, AHEAD)
    heading = np.degrees(np.arctan2(velocity[1], velocity[0]))
    assert abs(abs(heading) - 180.0) <= 360.0 / EscapeConfig().headings + 1e-9  # back, within one heading step
    out = np.argmax(np.linalg.norm(path[:, :2] - [114.0, 0.0], axis=1) > 20.0)
    assert 0 < out * ENV.dt <= 2.0  # 6 m from a standstill at 4 m/s², then at up to 12 m/s: about 1.7 s


def test_the_escape_keeps_its_command_between_equal_choices():
    """A shadow dead ahead on the centre line: passing left or right is mirror-equal, and the
    second cycle, already nudged to one side, must not flip to the other."""
    escape = Escape(ENV)
    obs = disc(130.0, 0.0, 10.0)
    v1, _ = escape.plan(uav(), obs, AHEAD)
    v2, _ = escape.plan(UAVState(0.1, [101.0, 0.01 * np.sign(v1[1]), 100.0], v1, 0.0), obs, AHEAD)
    assert np.sign(v2[1]) == np.sign(v1[1]) != 0


RIVER = River(np.array([[0.0, 0.0], [400.0, 0.0]]), np.array([30.0, 30.0]))  # 60 m wide along +x


def wall(x, vx=0.0):
    """A shadow across the whole river (the water's width, 6 m along it), cut by the banks as the
    predictor cuts what it sees, with the safety margin."""
    return SuperEllipsoid(center=[x, 0.0, 100.0], semi_axes=[3.0, 30.0, 300.0], exponents=[2, 2, 1],
                          velocity=[vx, 0.0, 0.0])


def test_with_the_bank_constraint_the_escape_stays_over_the_water_while_the_water_has_a_way_out():
    """A shadow across the river 27 m ahead of a UAV 10 m from the north bank: unconstrained, the
    escape keeps its full margin and its progress round the shadow's end over the land (the
    premise); kept to the water it keeps the full margin over the water, back from the shadow."""
    obs = ObstacleArrays.from_obstacles([wall(130.0)]).with_margin(6.0)
    start = UAVState(0.0, [100.0, 20.0, 100.0], [10.0, 0.0, 0.0], 0.0)
    _, free = Escape(ENV).plan(start, obs, AHEAD)
    _, kept = Escape(ENV, bank=(RIVER, 0.0)).plan(start, obs, AHEAD)
    assert np.max(free[:, 1]) > 30.0  # over the land
    assert np.all(RIVER.contains(kept[:, :2]))
    assert np.min(clearance(kept[None, 1:], obs, ENV.dt * np.arange(1, len(kept)))) == pytest.approx(6.0)


def test_with_the_bank_constraint_the_escape_takes_the_land_when_the_water_has_no_way_out():
    """Two shadows across the river close on a hovering UAV from 22 m ahead and behind at 6 m/s:
    they meet over it within 3.7 s, and no command over the water stays out. The 10 m to the bank
    and past the shadows' ends is the way out, with the bank constraint too."""
    obs = ObstacleArrays.from_obstacles([wall(125.0, -6.0), wall(75.0, 6.0)]).with_margin(6.0)
    start = UAVState(0.0, [100.0, 20.0, 100.0], [0.0, 0.0, 0.0], 0.0)
    _, path = Escape(ENV, bank=(RIVER, 0.0)).plan(start, obs, AHEAD)
    assert np.max(path[:, 1]) > 30.0
    c, a = obs.at(ENV.dt * np.arange(len(path)))
    assert np.all(gamma(path, obs, center=c, axes=a / obs.expansion) > 1.0)  # never in either shadow


def test_with_the_bank_constraint_the_escape_takes_the_land_when_it_buys_more_than_the_gain():
    """A round cloud shadow 6 m south of a hovering UAV drifts north at 4 m/s toward the bank 6 m
    beyond it. Over the water the UAV can only run along the bank, and the shadow comes within about
    1 m (the premise); north over the land it keeps more than ``land_gain_m`` more, and takes it."""
    obs = disc(100.0, 8.0, 10.0, velocity=(0.0, 4.0, 0.0))
    start = UAVState(0.0, [100.0, 24.0, 100.0], [0.0, 0.0, 0.0], 0.0)
    times = ENV.dt * np.arange(1, 1 + round(EscapeConfig().horizon_s / ENV.dt))

    def least(path):
        return float(np.min(clearance(path[None, 1:], obs, times)))

    _, water = Escape(ENV, EscapeConfig(land_gain_m=np.inf), bank=(RIVER, 0.0)).plan(start, obs, AHEAD)
    _, land = Escape(ENV, bank=(RIVER, 0.0)).plan(start, obs, AHEAD)
    assert np.all(RIVER.contains(water[:, :2])) and 0.0 <= least(water) < 2.0
    assert np.max(land[:, 1]) > 30.0
    assert least(land) >= least(water) + EscapeConfig().land_gain_m - EscapeConfig().clearance_step_m


def test_escape_config_refuses_a_stop_and_nonsense():
    for bad in ({"speeds": (0.0, 1.0)}, {"headings": 0}, {"horizon_s": 0.0}, {"clearance_step_m": 0.0},
                {"land_gain_m": -1.0}):
        with pytest.raises(ValueError):
            EscapeConfig(**bad)


def test_a_reversal_by_a_stop_comes_to_rest_within_the_braking_distance_and_flies_back():
    """Straight back from 10 m/s by a stop: at rest after v/a = 2.5 s and v²/2a = 12.5 m, within a
    step of it, then along −x, never to the side; the crawl-turn reversal of the same command is
    still ahead of its start after the 5 s."""
    back = np.array([[-ENV.max_speed, 0.0, 0.0]])
    pos, vel = Escape(ENV).rollout(uav(), back, stop=np.array([True]))
    speed = np.linalg.norm(vel[0, :, :2], axis=1)
    rest = int(np.argmax(vel[0, :, 0] <= 0.0))
    assert rest * ENV.dt == pytest.approx(10.0 / ENV.max_acceleration, abs=2 * ENV.dt)
    assert np.max(pos[0, :, 0]) == pytest.approx(100.0 + 12.5, abs=10.0 * ENV.dt)
    assert np.all(np.diff(speed[:rest]) <= 1e-9) and np.max(np.abs(pos[0, :, 1])) < 1e-9
    assert vel[0, -1, 0] < 0.0 and pos[0, -1, 0] < 100.0  # back past the start after 5 s
    turned, _ = Escape(ENV).rollout(uav(), back)
    assert turned[0, -1, 0] > 100.0


def test_the_escape_stops_to_reverse_only_where_that_lasts_longer():
    """A map on which everything ahead of x = 105 m is caught after 6 s: only a stop and a flight
    back keeps out to the horizon, and the escape takes it; on an open map it turns at the crawl
    or flies on, without a stop."""
    cell, step = 2.0, 0.5
    steps = np.full((31, 101, 101), 30, dtype=np.int16)
    x = np.arange(101) * cell
    for k in range(31):
        steps[k][:, x > 105.0] = max(12 - k, -1)
    trap = SurvivalMap(steps, np.array([0.0, -100.0]), cell, step)
    no_shadows = ObstacleArrays.from_obstacles([])
    velocity, path = Escape(ENV).plan(uav(), no_shadows, AHEAD, trap)
    assert path[-1, 0] <= 105.0 and velocity[0] < 10.0
    open_map = SurvivalMap(np.full_like(steps, 30), trap.origin, cell, step)
    _, ahead = Escape(ENV).plan(uav(), no_shadows, AHEAD, open_map)
    assert ahead[-1, 0] > 140.0
