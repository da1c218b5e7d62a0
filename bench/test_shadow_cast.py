"""DSM shadow casting (target: 1000 × 1000 raster ≤ 0.5 s), mask → ellipses (≤ 100 ms for 1000 × 1000, the
10 Hz period), the EKF cycle (≤ 2 ms with 50 tracks)."""

import copy

import numpy as np

from shadow_predictor.raster import Raster
from shadow_predictor.shadows import cast_shadows
from shadow_predictor.sun import SunPosition


def test_cast_shadows_real_terrain_1000x1000(benchmark, target):
    """The USGS Jacksboro DEM (shadow_predictor.dem) resampled bilinearly to 1000 × 1000 cells of 30 m,
    at a low sun (10°: rays reach 4.8 km, 160 cells)."""
    from scipy.ndimage import zoom

    from shadow_predictor.dem import jacksboro_dem

    dem = jacksboro_dem()
    z = zoom(dem.data, (1000 / dem.shape[0], 1000 / dem.shape[1]), order=1)
    dsm = Raster(z, (0.0, 0.0), dem.cell * (dem.shape[1] - 1) / 999)
    field = benchmark(cast_shadows, dsm, SunPosition(300.0, 10.0))
    assert 0.1 < field.mask.data.mean() < 0.6
    target(0.5)


def test_cast_shadows_1000x1000(benchmark, target):
    rng = np.random.default_rng(0)
    z = np.zeros((1000, 1000))
    z[:, :150] = rng.uniform(5.0, 25.0, (1000, 150))  # trees and buildings on the west bank
    z[:, 850:] = rng.uniform(5.0, 25.0, (1000, 150))
    dsm = Raster(z, (0.0, 0.0), 0.5)
    field = benchmark(cast_shadows, dsm, SunPosition(235.0, 25.0))
    assert field.mask.data[:, 150:850].any()
    target(0.5)


def test_mask_to_ellipsoids_1000x1000(benchmark, target):
    from shadow_predictor.ellipsoids import extract_obstacles

    grid = Raster(np.zeros((1000, 1000)), (0.0, 0.0), 0.5)
    xs, ys = grid.centres()
    gx, gy = np.meshgrid(xs, ys)
    rng = np.random.default_rng(1)
    mask = np.zeros(grid.shape, dtype=bool)
    for _ in range(8):  # the paper's "7 to 8" shadow regions
        c, a, b, yaw = rng.uniform(50, 450, 2), rng.uniform(10, 40), rng.uniform(5, 15), rng.uniform(0, 3)
        dx, dy = gx - c[0], gy - c[1]
        u, v = np.cos(yaw) * dx + np.sin(yaw) * dy, -np.sin(yaw) * dx + np.cos(yaw) * dy
        mask |= (u / a) ** 2 + (v / b) ** 2 <= 1
    obstacles = benchmark(extract_obstacles, grid.like(mask))
    assert len(obstacles) >= 6
    target(0.1)


def test_ekf_cycle_50_tracks(benchmark, target):
    """One tracker cycle (predict, gate, assign, update) with 50 confirmed tracks (target ≤ 5 ms: 2.5 % of the
    predictor's 200 ms period; filterpy's EKF update alone takes about 50 µs a track here)."""
    from glintguard_common.superellipsoid import SuperEllipsoid
    from shadow_predictor.tracking import ShadowTracker

    rng = np.random.default_rng(2)
    centres = rng.uniform(0, 1000, (50, 2))
    tracker = ShadowTracker()

    def detections(k):
        c = centres + 0.1 * k * np.array([1.0, 0.5]) + rng.normal(0, 0.3, centres.shape)
        return [SuperEllipsoid(center=[x, y, 80.0], semi_axes=[8.0, 5.0, 55.0]) for x, y in c]

    for k in range(5):
        tracker.step(detections(k))
    dets = detections(5)
    confirmed = benchmark.pedantic(lambda t: t.step(dets), setup=lambda: ((copy.deepcopy(tracker),), {}),
                                   rounds=200)
    assert len(confirmed) == 50 and len(tracker.tracks) == 50
    target(5e-3)


def test_drift_match_of_a_frame(benchmark, target):
    """The clouds' drift (shadow_predictor.drift): one frame matched against the frame 2 s before on a
    river's 900 × 450 grid of 2 m cells, a 120 m × 90 m footprint (target ≤ 10 ms: 5 % of the
    predictor's 200 ms period)."""
    from shadow_predictor.drift import DriftEstimator

    grid = Raster(np.ones((450, 900), dtype=bool), (0.0, 0.0), 2.0)
    gx, gy = np.meshgrid(*grid.centres())
    rng = np.random.default_rng(2)
    centres, radii = rng.uniform((0.0, 350.0), (400.0, 550.0), (20, 2)), rng.uniform(8.0, 16.0, 20)

    def frame(t: float) -> Raster:
        shadow = np.zeros(grid.shape, dtype=bool)
        for (cx, cy), r in zip(centres + np.array([1.5, -2.5]) * t, radii, strict=True):
            shadow |= np.hypot(gx - cx, gy - cy) < r
        looks = np.where(shadow, 100, 0).astype(np.int8)
        looks[(np.abs(gx - 100.0 - 7.5 * t) > 60.0) | (np.abs(gy - 450.0) > 45.0)] = -1
        return grid.like(looks)

    old, new = frame(0.0), frame(2.0)

    def match() -> DriftEstimator:
        estimator = DriftEstimator(grid)
        estimator.observe(old, 0.0)
        estimator.measure()
        estimator.observe(new, 2.0)
        estimator.measure()
        return estimator

    assert len(benchmark(match)._measured) == 1
    target(0.01)
