"""EKF tracker: velocity of constant-velocity blobs, ids kept through a crossing, track lifecycle."""

import numpy as np

from glintguard_common.superellipsoid import SuperEllipsoid
from shadow_predictor.tracking import ShadowTracker, TrackerConfig


def blob(x, y, a=10.0, b=6.0):
    return SuperEllipsoid(center=[x, y, 80.0], semi_axes=[a, b, 55.0])


def test_recovers_a_drift_velocity_from_noisy_measurements():
    rng = np.random.default_rng(0)
    tracker = ShadowTracker()
    v = np.array([1.2, -0.7])
    for k in range(31):  # 3 s at 10 Hz
        c = np.array([100.0, 50.0]) + v * 0.1 * k + rng.normal(0, 0.5, 2)
        tracker.step([blob(*c)])
    (track,) = tracker.tracks
    assert np.linalg.norm(track.velocity - v) <= 0.3
    (pred,) = tracker.predicted_obstacles(2.0)
    truth = np.array([100.0, 50.0]) + v * 5.0  # 2 s after the last measurement
    assert np.linalg.norm(pred.at(2.0).center[:2] - truth) <= 1.5
    assert pred.semi_axes[0] > 10.0  # inflated by the predicted uncertainty


def test_ids_survive_crossing_blobs():
    tracker = ShadowTracker(TrackerConfig(position_noise_m=0.3))
    rng = np.random.default_rng(1)
    ids = None
    for k in range(60):
        t = 0.1 * k
        a = np.array([0.0 + 3.0 * t, 0.0]) + rng.normal(0, 0.3, 2)
        b = np.array([18.0 - 3.0 * t, 1.0]) + rng.normal(0, 0.3, 2)
        confirmed = tracker.step([blob(*a, a=4.0, b=3.0), blob(*b, a=4.0, b=3.0)])
        if len(confirmed) == 2:
            by_x_velocity = {t.id: np.sign(t.velocity[0]) for t in confirmed}
            ids = ids or by_x_velocity
            assert by_x_velocity == ids  # the rightward track keeps its id after they cross at t = 3 s


def test_tracks_are_confirmed_then_deleted():
    tracker = ShadowTracker()
    assert tracker.step([blob(0, 0)]) == [] and tracker.step([blob(0, 0)]) == []
    assert len(tracker.step([blob(0, 0)])) == 1
    for _ in range(6):
        tracker.step([])
    assert tracker.tracks == []
    assert tracker.step([]) == []
