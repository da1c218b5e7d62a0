"""The survival map (viability.py) against pockets whose closing time is worked out by hand, and the
escape's use of it."""

import math

import numpy as np
import pytest

from glintguard_common.river import River
from glintguard_common.state import FlightEnvelope, UAVState
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid
from ifds_planner.escape import Escape
from ifds_planner.viability import SurvivalMap, Viability, ViabilityConfig

ENV = FlightEnvelope()  # top speed 12 m/s: the grid's vehicle flies 2/3 of it, 8 m/s
RIVER = River(np.array([[0.0, 0.0], [600.0, 0.0]]), np.array([30.0, 30.0]))  # 60 m wide along +x
BUFFER = 2.0 * math.sqrt(0.5)  # half a cell's diagonal
STEP = ViabilityConfig().step_s


def walls(gap_m, speed, half_length=30.0, x=300.0):
    """Two shadows across the river (``half_length`` either side of its centreline), ``gap_m`` apart
    around x, closing on each other at ``speed`` each."""
    def wall(side):
        return SuperEllipsoid(center=[x + side * (gap_m / 2 + 3.0), 0.0, 100.0], semi_axes=[3.0, half_length, 300.0],
                              exponents=[2, 2, 1], velocity=[-side * speed, 0.0, 0.0])
    return ObstacleArrays.from_obstacles([wall(1), wall(-1)])


def test_the_open_water_is_survivable_to_the_horizon():
    far = walls(60.0, 0.0, x=560.0)  # beyond every layer's reach of a UAV at x = 300
    surv = Viability(RIVER, ENV.max_speed).survival(np.array([300.0, 0.0, 100.0]), far)
    points = np.array([[300.0, 0.0], [350.0, 20.0], [250.0, -25.0]])
    np.testing.assert_allclose(surv.seconds(points, 0.0), surv.horizon_s)
    assert surv.horizon_s == pytest.approx(ViabilityConfig().horizon_s)


def test_a_pocket_closing_on_the_uav_is_survivable_until_it_closes():
    """Walls across the river 60 m apart close at 3 m/s each: their near edges meet at the middle after
    30/3 = 10 s, or (30 − the buffer)/3 = 9.5 s on the grid, and the banks leave no way round them."""
    surv = Viability(RIVER, ENV.max_speed).survival(np.array([300.0, 0.0, 100.0]), walls(60.0, 3.0))
    closing = (30.0 - BUFFER) / 3.0
    assert closing - 2 * STEP <= surv.seconds(np.array([300.0, 0.0]), 0.0) <= closing + STEP


def test_without_the_banks_the_pocket_is_left_round_the_walls_ends():
    """The same walls, the land free (the MPC without its bank constraint): 30 m to a wall's end is
    30/8 = 3.8 s at the grid's speed, well before the pocket closes."""
    surv = Viability(None, ENV.max_speed).survival(np.array([300.0, 0.0, 100.0]), walls(60.0, 3.0))
    assert surv.seconds(np.array([300.0, 0.0]), 0.0) == pytest.approx(surv.horizon_s)


def test_a_wall_faster_than_the_vehicle_catches_it_when_the_distances_say():
    """A wall across the river at 12 m/s, d = 40 m behind a UAV that flees along the river at the
    lattice's 8 m/s (two cells of 2 m a step of 0.5 s): caught after (d − the buffer)/(12 − 8) ≈ 9.6 s."""
    chaser = ObstacleArrays.from_obstacles([SuperEllipsoid(center=[257.0, 0.0, 100.0], semi_axes=[3.0, 30.0, 300.0],
                                                           exponents=[2, 2, 1], velocity=[12.0, 0.0, 0.0])])
    surv = Viability(RIVER, ENV.max_speed).survival(np.array([300.0, 0.0, 100.0]), chaser)
    caught = (40.0 - BUFFER) / (12.0 - 8.0)
    assert caught - 2 * STEP <= surv.seconds(np.array([300.0, 0.0]), 0.0) <= caught + STEP


def test_the_land_and_the_shadows_are_not_survivable():
    surv = Viability(RIVER, ENV.max_speed).survival(np.array([300.0, 0.0, 100.0]), walls(60.0, 0.0))
    inside, land = np.array([330.0, 0.0]), np.array([300.0, 40.0])
    assert surv.seconds(inside, 0.0) < 0.0 and surv.seconds(land, 0.0) < 0.0


def test_a_point_is_read_at_the_layer_at_or_after_its_time():
    """A wall arrives at a point at t = 2 s: at t ≤ 2 s the point is occupied after t, never before."""
    wall = ObstacleArrays.from_obstacles([SuperEllipsoid(center=[280.0, 0.0, 100.0], semi_axes=[3.0, 30.0, 300.0],
                                                         exponents=[2, 2, 1], velocity=[5.0, 0.0, 0.0])])
    surv = Viability(RIVER, ENV.max_speed).survival(np.array([300.0, 0.0, 100.0]), wall)
    point = np.array([300.0, 0.0])  # the wall's edge (283 m + the buffer) reaches it after (17 − 1.4)/5 = 3.1 s
    for t in (0.0, 0.7, 1.5):
        assert surv.seconds(point, t) >= t


def test_the_escape_puts_the_longer_survival_before_progress():
    """A map on which everything beyond x = 130 m is caught after 6 s, everything before it lives to
    the horizon: of the commands that keep out for the 5 s of their rollouts, the escape takes one that
    ends before x = 130 m, although the reference flow goes on along +x."""
    cell, step = 2.0, 0.5
    steps = np.full((31, 101, 101), 30, dtype=np.int16)
    x = np.arange(101) * cell  # the map's columns from x = 0
    for k in range(31):
        steps[k][:, x > 130.0] = max(12 - k, -1)
    surv = SurvivalMap(steps, np.array([0.0, -100.0]), cell, step)
    state = UAVState(0.0, [100.0, 0.0, 100.0], [10.0, 0.0, 0.0], 0.0)
    no_shadows = ObstacleArrays.from_obstacles([])
    _, ahead = Escape(ENV).plan(state, no_shadows, np.array([10.0, 0.0, 0.0]))
    _, kept = Escape(ENV).plan(state, no_shadows, np.array([10.0, 0.0, 0.0]), surv)
    assert ahead[-1, 0] > 130.0  # the premise: without the map it flies on
    assert kept[-1, 0] <= 130.0


@pytest.mark.parametrize("speed, survives", [(8.0, True), (12.0, False)])
def test_a_vehicle_counts_as_surviving_only_from_where_it_can_have_stopped(speed, survives):
    """A shadow across the river, its near edge (grown by the buffer) 15 m ahead. Braking at 4 m/s²
    stops a UAV at 8 m/s in v²/2a = 8 m, short of it, and then the open water behind is the way out;
    from 12 m/s the stop takes 18 m, into the shadow, although the grid's vehicle could turn at once."""
    wall = ObstacleArrays.from_obstacles([SuperEllipsoid(center=[315.0 + 3.0 + BUFFER, 0.0, 100.0],
                                                         semi_axes=[3.0, 30.0, 300.0], exponents=[2, 2, 1])])
    surv = Viability(RIVER, ENV.max_speed).survival(np.array([300.0, 0.0, 100.0]), wall)
    here = np.array([[300.0, 0.0]])
    assert surv.seconds(here, 0.0)[0] == pytest.approx(surv.horizon_s)  # the grid turns at once
    value = surv.after_braking(here, np.array([[speed, 0.0]]), 0.0, ENV.max_acceleration)[0]
    assert (value == pytest.approx(surv.horizon_s)) if survives else value < speed / ENV.max_acceleration
