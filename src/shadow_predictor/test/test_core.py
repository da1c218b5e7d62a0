"""The whole predictor on a drifting-cloud scene: velocity, 2-s prediction, stable ids, night, bad grids."""

import numpy as np
import pytest

from glintguard_common.river import River
from shadow_predictor.core import ShadowPredictorCore
from shadow_predictor.raster import Raster
from shadow_predictor.shadows import Cloud, water_mask
from shadow_predictor.sun import SunPosition

SUN = SunPosition(200.0, 55.0)


def scene():
    x = np.arange(0.0, 301.0, 2.0)
    river = River(np.stack((x, np.full_like(x, 100.0)), axis=1), np.full(len(x), 60.0))
    grid = Raster(np.zeros((200, 300)), (0.0, 0.0), 1.0)
    return grid, water_mask(grid, river)


def blob(cx, cy, a, b):
    """A cloud outline: a 24-gon ellipse."""
    th = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
    return np.column_stack((cx + a * np.cos(th), cy + b * np.sin(th)))


def test_drifting_clouds_are_tracked_with_their_wind_velocity():
    grid, water = scene()
    core = ShadowPredictorCore(water)
    wind = np.array([2.0, 0.5])
    offset = Cloud(blob(0.0, 0.0, 1.0, 1.0), 800.0, wind).shadow_outline(SUN).mean(axis=0)
    # clouds placed so that their shadows start on the river at (60, 90) and (170, 110)
    clouds = [Cloud(blob(60.0, 90.0, 14.0, 9.0) - offset, 800.0, wind),
              Cloud(blob(170.0, 110.0, 10.0, 7.0) - offset, 800.0, wind)]
    rng = np.random.default_rng(0)
    ids_seen = []
    for k in range(31):  # 3 s at 10 Hz, with ±1 cell of jitter in the observed cloud positions
        jitter = [Cloud(c.outline + rng.normal(0, 0.7, 2), c.base_height_m, c.velocity) for c in clouds]
        out = core.step(0.1 * k, SUN, jitter)
        ids_seen.append(sorted(o.obstacle_id for o in out.obstacles))
    assert len(out.obstacles) == 2
    assert all(ids == ids_seen[-1] for ids in ids_seen[10:])  # no id swaps once confirmed
    for o in out.obstacles:
        assert np.linalg.norm(o.velocity[:2] - wind) <= 0.3
    # 2 s ahead, against the true shadow centres
    truth = [c.shadow_outline(SUN, 3.0 + 2.0).mean(axis=0) for c in clouds]
    for o in out.obstacles:
        predicted = o.at(2.0).center[:2]
        assert min(np.linalg.norm(predicted - c) for c in truth) <= 1.5


def test_night_and_mismatched_grids():
    grid, water = scene()
    out = ShadowPredictorCore(water).step(0.0, SunPosition(0.0, -10.0))
    assert out.night and out.obstacles == []
    with pytest.raises(ValueError):
        ShadowPredictorCore(water, dsm=Raster(np.zeros((10, 10)), (0.0, 0.0), 1.0))


def test_tracks_carry_their_kind_and_covariance():
    grid, water = scene()  # river 40–160 m north, along x
    dsm = np.zeros(grid.shape)
    dsm[170:175, 20:80] = 25.0  # a tree belt on the north bank; a sun in the north casts it onto the water
    sun = SunPosition(0.0, 40.0)
    offset = Cloud(blob(0.0, 0.0, 1.0, 1.0), 900.0, [1.0, 0.0]).shadow_outline(sun).mean(axis=0)
    core = ShadowPredictorCore(water, dsm=grid.like(dsm))
    for k in range(5):
        out = core.step(0.1 * k, sun, [Cloud(blob(220.0, 80.0, 12.0, 8.0) - offset, 900.0, [1.0, 0.0])])
    assert sorted(t.kind for t in out.tracks) == ["cloud_shadow", "terrain_shadow"]
    for t in out.tracks:
        assert t.covariance.shape == (8, 8)
        np.testing.assert_allclose(t.covariance, t.covariance.T)
        assert np.all(np.linalg.eigvalsh(t.covariance) > 0)


def test_the_nodes_runtime_tracks_an_observed_shadow_by_day_and_refuses_the_night():
    from datetime import UTC, datetime

    from shadow_predictor.core import PredictorNodeConfig
    from shadow_predictor.runtime import PredictorRuntime

    grid, water = scene()
    # the node's clock + time_offset_s is the sun's UTC instant: noon and midnight at the paper's site (UTC+8)
    noon = datetime(2024, 7, 15, 4, 0, tzinfo=UTC).timestamp()
    x = np.arange(0.0, 301.0, 2.0)
    river = River(np.stack((x, np.full_like(x, 100.0)), axis=1), np.full(len(x), 60.0))
    runtime = PredictorRuntime(PredictorNodeConfig(grid_cell_m=1.0, time_offset_s=noon), river)
    xs, ys = runtime.core.water.centres()
    gx, gy = np.meshgrid(xs, ys)
    mask = np.where((gx - 120.0) ** 2 / 15.0 ** 2 + (gy - 100.0) ** 2 / 8.0 ** 2 <= 1, 100, 0).astype(np.int8)
    for k in range(5):
        runtime.on_mask(runtime.core.water.like(mask), 0.2 * k)
        out = runtime.tick(0.2 * k)
    assert out.refusal == "" and len(out.obstacles) == 1 and out.kinds == ["observed_shadow"]
    np.testing.assert_allclose(out.obstacles.center[0, :2], [120.0, 100.0], atol=2.0)
    assert out.covariance.shape == (1, 3, 3) and out.covariance[0, 2].tolist() == [0.0, 0.0, 0.0]
    night = PredictorRuntime(PredictorNodeConfig(grid_cell_m=1.0, time_offset_s=noon + 12 * 3600.0), river)
    assert "night" in night.tick(0.0).refusal
    with pytest.raises(ValueError):  # a mask on another grid
        runtime.on_mask(Raster(np.zeros((5, 5), dtype=np.int8), (0.0, 0.0), 1.0), 1.0)
