"""Scenarios (determinism, JSON truth), metrics against hand-computed trajectories."""

import json

import numpy as np
import pytest

from glintguard_common.camera import CAMERAS
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid
from glintguard_sim.world import metrics
from glintguard_sim.world.coverage import coverage
from glintguard_sim.world.scenario import FAMILIES, Scenario, generate


@pytest.mark.parametrize("family", FAMILIES)
def test_same_seed_same_scenario_and_json_round_trip(family, tmp_path):
    a, b = generate(family, 7), generate(family, 7)
    assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())
    assert json.dumps(a.to_dict()) != json.dumps(generate(family, 8).to_dict())
    a.save(tmp_path / "s.json")
    assert Scenario.load(tmp_path / "s.json").to_dict() == a.to_dict()


def _gamma_from_json(doc: dict, point: np.ndarray, t: float) -> np.ndarray:
    """The documented obstacle model, written from the JSON text alone."""
    out = []
    for o in doc["obstacles"]:
        c = np.array(o["centre0"]) + np.array(o["velocity"]) * t
        s = np.maximum(np.array(o["semi_axes0"]) + np.array(o["growth"]) * t, 0.5)
        d = point - c
        cy, sy = np.cos(o["yaw"]), np.sin(o["yaw"])
        q = np.array([cy * d[0] + sy * d[1], -sy * d[0] + cy * d[1], d[2]])
        out.append(np.sum(np.abs(q / s) ** (2 * np.array(o["exponents"]))))
    return np.array(out)


def test_json_is_enough_to_recompute_the_truth():
    sc = generate("dense", 3)
    doc = json.loads(json.dumps(sc.to_dict()))
    rng = np.random.default_rng(0)
    for t in (0.0, 17.3, 55.0):
        for p in sc.start + rng.uniform([-10, -60, -30], [500, 60, 20], (5, 3)):
            c, a = sc.obstacle_arrays().at(t)
            from glintguard_common.superellipsoid import gamma
            np.testing.assert_allclose(gamma(p, sc.obstacle_arrays(), center=c, axes=a), _gamma_from_json(doc, p, t))


@pytest.mark.parametrize("seed", range(5))
def test_dense_blocks_the_centerline_and_start_is_clear(seed):
    sc = generate("dense", seed)
    obs = sc.obstacle_arrays()
    s = np.arange(20.0, sc.river.length - 20.0, 1.0)
    pts = np.column_stack((sc.river.point_at(s), np.full(len(s), sc.survey_altitude)))
    g = metrics.true_gammas(pts, s / 10.0, obs)  # flying the centerline at V0
    assert np.any(g <= 1.0), "a naive centerline flight must collide in the dense family"
    assert np.all(metrics.true_gammas(sc.start[None], np.zeros(1), obs) > 1.0)


def test_bad_family_and_seed():
    with pytest.raises(ValueError):
        generate("crowded", 1)
    with pytest.raises(ValueError):
        generate("dense", -1)


def test_metrics_straight_line():
    t = np.arange(0, 10.01, 0.1)
    pos = np.column_stack((10 * t, np.zeros_like(t), np.full_like(t, 100.0)))
    vel = np.tile([10.0, 0, 0], (len(t), 1))
    assert metrics.path_length(pos) == pytest.approx(100.0)
    assert metrics.smoothness(vel, 0.1) == pytest.approx(0.0)


def test_metrics_circle():
    r, v, dt, duration = 50.0, 10.0, 0.1, 20.0
    w = v / r
    t = np.arange(0, duration + 1e-9, dt)
    pos = np.column_stack((r * np.cos(w * t), r * np.sin(w * t), np.full_like(t, 100.0)))
    vel = np.column_stack((-v * np.sin(w * t), v * np.cos(w * t), np.zeros_like(t)))
    assert metrics.path_length(pos) == pytest.approx(v * duration, rel=1e-3)
    assert metrics.smoothness(vel, dt) == pytest.approx(w**2 * duration, rel=1e-6)  # ∫ψ̇² dt


def test_climb_counts_in_smoothness():
    t = np.arange(0, 5.0 + 1e-9, 0.1)
    theta = 0.02 * t  # θ̇ = 0.02 rad/s
    vel = np.column_stack((10 * np.cos(theta), np.zeros_like(t), 10 * np.sin(theta)))
    assert metrics.smoothness(vel, 0.1) == pytest.approx(0.02**2 * 5.0, rel=1e-6)


def test_min_distance_and_collision():
    obs = ObstacleArrays.from_obstacles([SuperEllipsoid(center=[0, 0, 0], semi_axes=[10, 10, 10],
                                                        velocity=[1, 0, 0])])
    t = np.array([0.0, 5.0])
    pos = np.array([[0.0, 25.0, 0.0], [5.0, 13.0, 0.0]])  # the obstacle has moved to x = 5 at t = 5
    assert metrics.min_obstacle_distance(pos, t, obs) == pytest.approx(3.0, abs=1e-4)
    assert np.all(metrics.true_gammas(pos, t, obs) > 1.0)
    inside = np.array([[5.0, 5.0, 0.0]])
    assert metrics.min_obstacle_distance(inside, t[1:], obs) == 0.0
    assert metrics.true_gammas(inside, t[1:], obs)[0, 0] <= 1.0


@pytest.mark.parametrize("family, seed", [("dense", 3), ("sparse", 1)])
def test_the_culled_shadow_mask_equals_every_cell_at_every_step(family, seed):
    """coverage.shadow_mask skips the steps where an obstacle cannot reach the footprint, compiled or
    with numpy; evaluating every obstacle at every cell and step (the definition) must give the same mask."""
    from glintguard_common.camera import CAMERAS
    from glintguard_common.superellipsoid import section_value
    from glintguard_sim.flight.closed_loop import run_episode
    from glintguard_sim.world.coverage import shadow_mask

    episode = run_episode(generate(family, seed), "pid")
    cells, _ = CAMERAS[episode.config.camera].footprint_grid(episode.positions, episode.yaws)
    obs = episode.scenario.obstacle_arrays()
    centers, axes = obs.at(episode.times)
    full = np.zeros(cells.shape[:2], dtype=bool)
    for k in range(len(obs)):
        full |= section_value(cells, centers[:, None, k], axes[:, None, k], obs.exponents[k], obs.yaw[k]) <= 1.0
    assert full.any()  # the flight's footprint met shadows
    for compiled in (True, False):
        np.testing.assert_array_equal(shadow_mask(cells, episode.times, obs, compiled), full)


@pytest.mark.parametrize("family, seed", [("dense", 3), ("sparse", 1), ("narrow", 0)])
def test_the_compiled_coverage_counts_the_same_cells_as_the_grid(family, seed):
    """The compiled coverage never stores the footprint grid; its clear-water count must be the
    numpy grid's (footprint cells ∩ water raster ∩ not shadow) at every step, to the bit."""
    from glintguard_sim.flight.closed_loop import run_episode
    from glintguard_sim.world.coverage import WaterRaster

    episode = run_episode(generate(family, seed), "ifds_mpc")
    water = WaterRaster.from_river(episode.scenario.river)
    area, ratio = episode.coverage(water)
    ref_area, ref_ratio = coverage(episode.positions, episode.yaws, episode.times, CAMERAS[episode.config.camera],
                                  water, episode.scenario.obstacle_arrays(), compiled=False)
    assert 0.0 < ratio.min() < ratio.max() <= 1.0  # shadow, banks and open water all met
    np.testing.assert_array_equal(ratio, ref_ratio)
    np.testing.assert_array_equal(area, ref_area)
