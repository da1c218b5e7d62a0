"""The clouds' drift from the camera's frames: shadows drifting at a known velocity seen through a moving
footprint, the terrain's still shadows left out, featureless and noisy frames refused, and the tracks
that measure it."""

import numpy as np
import pytest

from glintguard_common.superellipsoid import SuperEllipsoid
from shadow_predictor.core import PredictorConfig, ShadowPredictorCore
from shadow_predictor.drift import Drift, DriftConfig, DriftEstimator, drift_report
from shadow_predictor.raster import Raster
from shadow_predictor.sun import SunPosition
from shadow_predictor.tracking import ShadowTracker, TrackerConfig

CELL = 2.0
GRID = Raster(np.ones((150, 250), dtype=bool), (0.0, 0.0), CELL)
XS, YS = np.meshgrid(*GRID.centres())
RATE_HZ = 5.0


def discs(rng: np.random.Generator, n: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Centres (n, 2) and radii (n,) of shadow discs over the grid."""
    return rng.uniform((0.0, 90.0), (320.0, 210.0), (n, 2)), rng.uniform(8.0, 16.0, n)


def frame(t: float, centres: np.ndarray, radii: np.ndarray, velocity: np.ndarray, footprint_x: float,
          still: np.ndarray | None = None) -> Raster:
    """The discs drifted to t, seen through a 120 m × 90 m footprint centred at (footprint_x, 150)."""
    moved = centres + velocity * t
    shadow = np.zeros(XS.shape, dtype=bool)
    for (cx, cy), r in zip(moved, radii, strict=True):
        shadow |= np.hypot(XS - cx, YS - cy) < r
    if still is not None:
        shadow |= still
    looks = np.where(shadow, 100, 0).astype(np.int8)
    looks[(np.abs(XS - footprint_x) > 60.0) | (np.abs(YS - 150.0) > 45.0)] = -1
    return GRID.like(looks)


def fly(estimator: DriftEstimator, velocity: np.ndarray, seconds: float, seed: int = 0,
        still: np.ndarray | None = None, excluded: np.ndarray | None = None) -> None:
    """Frames at 5 Hz from a footprint crossing the grid at 7.5 m/s."""
    centres, radii = discs(np.random.default_rng(seed))
    for k in range(int(seconds * RATE_HZ)):
        t = k / RATE_HZ
        estimator.observe(frame(t, centres, radii, velocity, 80.0 + 7.5 * t, still), t)
        estimator.measure(excluded)


@pytest.mark.parametrize("velocity", [(1.3, -2.7), (-3.5, 0.4), (0.0, 0.0), (2.2, 2.2)])
def test_the_drift_of_shadows_seen_through_a_moving_footprint(velocity):
    estimator = DriftEstimator(GRID)
    fly(estimator, np.array(velocity), 12.0)
    drift = estimator.drift(11.8)
    assert drift is not None
    # sub-cell: a cell over the 2 s baseline is 1 m/s; the measurement's resolution is a fraction of it
    assert np.linalg.norm(drift.velocity - velocity) <= 0.3
    assert np.all(np.linalg.eigvalsh(drift.covariance) > 0)


def test_still_terrain_shadows_left_out_do_not_hold_the_drift_back():
    still = (YS > 130.0) & (YS < 140.0) & ((XS // 30.0) % 2 == 0)  # a bank's patchy still shadow
    velocity = np.array([2.5, -1.5])
    estimator = DriftEstimator(GRID)
    fly(estimator, velocity, 12.0, seed=3, still=still, excluded=still)
    assert np.linalg.norm(estimator.drift(11.8).velocity - velocity) <= 0.3


def test_featureless_water_and_noise_give_no_drift():
    sunlit = DriftEstimator(GRID)
    noisy = DriftEstimator(GRID)
    rng = np.random.default_rng(1)
    for k in range(40):
        t = k / RATE_HZ
        sunlit.observe(GRID.like(np.zeros(GRID.shape, np.int8)), t)
        noisy.observe(GRID.like(np.where(rng.random(GRID.shape) < 0.5, 100, 0).astype(np.int8)), t)
        sunlit.measure()
        noisy.measure()
    assert sunlit.drift(7.8) is None and noisy.drift(7.8) is None


def test_the_drift_is_forgotten_after_its_timeout():
    estimator = DriftEstimator(GRID, DriftConfig(timeout_s=5.0))
    fly(estimator, np.array([1.0, 1.0]), 8.0)
    assert estimator.drift(7.8) is not None
    assert estimator.drift(7.8 + 5.1) is None


@pytest.mark.parametrize(("velocity", "words"), [((3.0, 0.0), "3.0 ± 0.5 m/s toward 090°"),
                                                ((0.0, -2.0), "2.0 ± 0.5 m/s toward 180°"),
                                                ((-1.0, 1.0), "1.4 ± 0.5 m/s toward 315°")])
def test_the_operators_report_gives_the_bearing_the_shadows_drift_toward(velocity, words):
    assert drift_report(Drift(np.array(velocity), np.diag([0.25, 0.09]))).endswith(words)


@pytest.mark.parametrize("bad", [dict(baseline_s=0.0), dict(window=0), dict(min_measurements=20),
                                 dict(min_minority=0.5), dict(min_correlation=1.5)])
def test_bad_drift_configs_are_refused(bad):
    with pytest.raises(ValueError):
        DriftConfig(**bad)


def test_a_velocity_measurement_pulls_a_track_toward_it_and_narrows_it():
    tracker = ShadowTracker(TrackerConfig(dt=0.2))
    tracker.step([SuperEllipsoid(center=[10.0, 10.0, 80.0], semi_axes=[8.0, 6.0, 50.0])], ["observed_shadow"])
    track = tracker.tracks[0]
    before, var_before = track.velocity.copy(), track.ekf.P[2, 2]
    measured, r = np.array([3.0, -2.0]), 0.3**2
    tracker.observe_drift(measured, np.eye(2) * r, ("observed_shadow",))
    # a scalar Kalman update per axis (the prior's velocity uncorrelated across axes): the gain P/(P + R)
    gain = var_before / (var_before + r)
    assert np.allclose(track.velocity, before + gain * (measured - before))
    assert track.ekf.P[2, 2] == pytest.approx(var_before * (1.0 - gain))
    tracker.observe_drift(measured, np.eye(2) * r, ("cloud_shadow",))  # not this track's kind: untouched
    assert np.allclose(track.velocity, before + gain * (measured - before))


def test_the_predictor_tracks_a_cut_cloud_shadow_with_its_drift():
    """One large shadow that the footprint never shows whole: its centroid moves with the footprint,
    the frames' match does not."""
    velocity = np.array([0.5, -3.0])
    errors = {}
    for enabled in (True, False):
        core = ShadowPredictorCore(GRID, dsm=GRID.like(np.zeros(GRID.shape)),
                                   config=PredictorConfig(drift=DriftConfig(enabled=enabled),
                                                          tracker=TrackerConfig(dt=1.0 / RATE_HZ)))
        centres, radii = np.array([[150.0, 230.0], [210.0, 220.0]]), np.array([40.0, 30.0])
        for k in range(int(10.0 * RATE_HZ)):
            t = k / RATE_HZ
            core.observe(frame(t, centres, radii, velocity, 60.0 + 7.5 * t), t)
            out = core.step(t, SunPosition(180.0, 60.0))
        assert (out.drift is not None) == enabled
        seen = list(out.obstacles)
        assert seen
        errors[enabled] = max(float(np.linalg.norm(o.velocity[:2] - velocity)) for o in seen)
    assert errors[True] <= 0.5
    assert errors[False] > 2 * errors[True]
