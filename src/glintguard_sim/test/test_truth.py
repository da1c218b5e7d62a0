"""One truth interface for both kinds of world (glintguard_sim.world.truth): the ellipsoid families' obstacles and
the physical family's raster answer the same questions the same way."""

import numpy as np
import pytest

from glintguard_sim.world.scenario import generate
from glintguard_sim.world.truth import DEFAULT_SUN, EllipsoidTruth, truth_of


@pytest.fixture(scope="module")
def dense():
    return generate("dense", 3)


def test_an_ellipsoid_truth_is_in_shadow_at_an_obstacles_centre_and_not_far_from_every_one(dense):
    truth = truth_of(dense)
    assert isinstance(truth, EllipsoidTruth) and truth.sun == DEFAULT_SUN
    o = dense.obstacles[0]
    assert truth.in_shadow(np.array([o.center[:2]]), 0.0).all()
    far = np.array([dense.river.centerline.min(axis=0) - 140.0])  # inside the grid, outside every obstacle
    assert not truth.in_shadow(far, 0.0).any() and not truth.on_water(far).any()
    assert truth.on_water(np.array([dense.river.point_at(5.0)])).all()


def test_a_track_through_an_obstacle_collides_and_one_far_away_keeps_its_distance(dense):
    truth = truth_of(dense)
    o = dense.obstacles[0]
    through = np.array([[o.center[0], o.center[1], 80.0]] * 2)
    assert truth.flight(through, np.zeros(2)) == (True, 0.0)
    far = np.array([[1e5, 1e5, 80.0]] * 2)
    collided, distance = truth.flight(far, np.zeros(2))
    assert not collided and distance > 1e4


def test_the_raster_world_is_its_own_truth():
    physical = generate("physical", 4)
    truth = truth_of(physical)
    assert truth is physical.world and truth.wind == (physical.world.wind_speed, physical.world.wind_toward_deg)
    xs, ys = physical.world.water.centres()
    cells = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)[::37]
    shadow, shaded, water = truth.in_shadow(cells, 0.0), truth.shaded(cells, 0.0), truth.on_water(cells)
    assert shadow.any() and np.array_equal(shadow, shaded & water)  # a shadow obstacle is shadowed water
    assert (shaded & ~water).any()  # the bank's trees shade the land too
