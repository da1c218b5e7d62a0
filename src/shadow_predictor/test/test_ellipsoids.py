"""Masks → super-ellipsoids: PCA recovers known ellipses; coverage and area on a paper-like scene."""

import numpy as np
import pytest

from glintguard_common.superellipsoid import ObstacleArrays, gamma
from shadow_predictor.ellipsoids import ExtractionConfig, coverage_and_area, extract_obstacles
from shadow_predictor.raster import Raster


def ellipse_mask(grid: Raster, centre, a, b, yaw) -> np.ndarray:
    xs, ys = grid.centres()
    gx, gy = np.meshgrid(xs, ys)
    c, s = np.cos(yaw), np.sin(yaw)
    dx, dy = gx - centre[0], gy - centre[1]
    return ((c * dx + s * dy) / a) ** 2 + ((-s * dx + c * dy) / b) ** 2 <= 1.0


@pytest.mark.parametrize("centre,a,b,yaw", [((30.0, 20.0), 15.0, 6.0, 0.5), ((55.0, 40.0), 20.0, 12.0, -1.2),
                                            ((40.0, 40.0), 9.0, 4.0, 2.0)])
def test_pca_recovers_a_rasterised_ellipse(centre, a, b, yaw):
    cell = 0.5
    grid = Raster(np.zeros((160, 200)), (0.0, 0.0), cell)
    (o,) = extract_obstacles(grid.like(ellipse_mask(grid, centre, a, b, yaw)))
    np.testing.assert_allclose(o.center[:2], centre, atol=cell)
    np.testing.assert_allclose(o.semi_axes[:2], [a, b], atol=cell)
    err = (o.yaw - yaw + np.pi / 2) % np.pi - np.pi / 2  # an ellipse's axis has no sign
    assert abs(err) * a <= cell  # the end of the major axis within a cell
    assert list(o.exponents[:2]) == [1.0, 1.0]  # an ellipse, not the boxy section
    (boxy,) = extract_obstacles(grid.like(ellipse_mask(grid, centre, a, b, yaw)), BOXY)
    assert list(boxy.exponents[:2]) == [1.0, 1.0]  # still the ellipse, with the boxy section allowed


BOXY = ExtractionConfig(boxy=True)


def rectangle_mask(grid: Raster, centre, a, b, yaw) -> np.ndarray:
    xs, ys = grid.centres()
    gx, gy = np.meshgrid(xs, ys)
    c, s = np.cos(yaw), np.sin(yaw)
    dx, dy = gx - centre[0], gy - centre[1]
    return (np.abs(c * dx + s * dy) <= a) & (np.abs(-s * dx + c * dy) <= b)


@pytest.mark.parametrize("a,b,yaw", [(24.0, 19.0, 0.0), (30.0, 10.0, 0.7), (15.0, 12.0, -1.0)])
def test_a_rectangle_gets_the_boxy_section(a, b, yaw):
    cell = 0.5
    grid = Raster(np.zeros((200, 200)), (0.0, 0.0), cell)
    mask = grid.like(rectangle_mask(grid, (50.0, 50.0), a, b, yaw))
    (o,) = extract_obstacles(mask, BOXY)
    assert list(o.exponents[:2]) == [2.0, 2.0]
    (ellipse,) = extract_obstacles(mask)  # the default: ellipses only
    assert list(ellipse.exponents[:2]) == [1.0, 1.0]
    err = (o.yaw - yaw + np.pi / 2) % np.pi - np.pi / 2
    assert abs(err) * a <= 2 * cell
    # |u/a|^4 + |v/b|^4 ≤ 1 misses the corners: 7 % of a square outside the unit section, so its
    # semi-axes reach past the sides, but by less than the ellipse's √2 at 98 % coverage
    assert np.all(o.semi_axes[:2] >= [a, b]) and np.all(o.semi_axes[:2] <= 1.12 * np.array([a, b]) + cell)
    cover, area = coverage_and_area(mask, [o])
    assert cover >= 0.97 and area <= 1.2


def test_two_bank_shadows_leave_their_channel_open():
    # the narrow family cut to the water: 48 m × 38 m shadows on both sides of a 24 m channel
    cell = 2.0
    grid = Raster(np.zeros((60, 100)), (-100.0, -60.0), cell)
    mask = rectangle_mask(grid, (0.0, 31.0), 24.0, 19.0, 0.0) | rectangle_mask(grid, (0.0, -31.0), 24.0, 19.0, 0.0)
    obstacles = ObstacleArrays.from_obstacles(extract_obstacles(grid.like(mask), BOXY))
    xs = np.linspace(-24.0, 24.0, 97)
    for y in (-8.0, 0.0, 8.0):  # ±8 m: the channel less 4 m on either side
        pts = np.column_stack((xs, np.full_like(xs, y), np.full_like(xs, 80.0)))
        assert np.all(gamma(pts, obstacles) > 1.0), y


def test_paper_like_scene_is_covered_tightly():
    grid = Raster(np.zeros((300, 500)), (0.0, 0.0), 1.0)
    mask = np.zeros(grid.shape, dtype=bool)
    for centre, a, b, yaw in [((60, 60), 25, 10, 0.3), ((160, 200), 18, 14, 1.0), ((300, 80), 30, 8, -0.4),
                              ((420, 220), 15, 15, 0.0)]:
        mask |= ellipse_mask(grid, centre, a, b, yaw)
    mask[150:170, 250:330] = True  # an L-shaped tree shadow
    mask[150:230, 250:270] = True
    obstacles = extract_obstacles(grid.like(mask))
    cover, area = coverage_and_area(grid.like(mask), obstacles)
    assert cover >= 0.95
    assert area <= 1.6
    assert 5 <= len(obstacles) <= 10  # the paper extracts 7 to 8


def test_empty_and_all_shadow_masks():
    grid = Raster(np.zeros((60, 80)), (0.0, 0.0), 1.0)
    assert extract_obstacles(grid.like(np.zeros((60, 80), dtype=bool))) == []
    full = grid.like(np.ones((60, 80), dtype=bool))
    obstacles = extract_obstacles(full)
    assert obstacles and coverage_and_area(full, obstacles)[0] >= 0.95


def test_the_component_cache_changes_nothing_and_holds_only_the_last_frame():
    grid = Raster(np.zeros((60, 80)), (0.0, 0.0), 2.0)
    static = ellipse_mask(grid, (40.0, 30.0), 20.0, 6.0, 0.4) | ellipse_mask(grid, (120.0, 80.0), 10.0, 9.0, 0.0)
    cache: dict = {}
    for shift in (0.0, 0.0, 6.0, 12.0):  # a moving blob beside the static ones
        mask = grid.like(static | ellipse_mask(grid, (90.0 + shift, 30.0), 8.0, 5.0, 1.0))
        fresh = extract_obstacles(mask)
        cached = extract_obstacles(mask, cache=cache)
        assert [(o.center.tolist(), o.semi_axes.tolist(), o.yaw) for o in cached] == \
               [(o.center.tolist(), o.semi_axes.tolist(), o.yaw) for o in fresh]
        assert len(cache) == 3  # this frame's components, nothing older


def test_a_single_shadow_cell_becomes_an_obstacle_that_covers_it():
    cell = 2.0
    grid = Raster(np.zeros((20, 20)), (0.0, 0.0), cell)
    mask = np.zeros(grid.shape, dtype=bool)
    mask[7, 11] = True  # the cell [22, 24] × [14, 16] m
    (o,) = extract_obstacles(grid.like(mask))
    corners = np.array([[x, y, 80.0] for x in (22.0, 24.0) for y in (14.0, 16.0)])
    assert np.all(gamma(corners, ObstacleArrays.from_obstacles([o])) <= 1.0 + 1e-9)  # the whole cell inside
    assert extract_obstacles(grid.like(mask), ExtractionConfig(min_area_m2=8.0)) == []  # a floor drops it
