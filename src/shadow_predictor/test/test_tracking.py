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
    seen = []  # (t, {id: sign of its x velocity}) of every frame with both tracks confirmed
    for k in range(60):
        t = 0.1 * k
        a = np.array([0.0 + 3.0 * t, 0.0]) + rng.normal(0, 0.3, 2)
        b = np.array([18.0 - 3.0 * t, 1.0]) + rng.normal(0, 0.3, 2)
        confirmed = tracker.step([blob(*a, a=4.0, b=3.0), blob(*b, a=4.0, b=3.0)])
        if len(confirmed) == 2:
            seen.append((t, {c.id: np.sign(c.velocity[0]) for c in confirmed}))
    before = [ids for t, ids in seen if t < 2.5]
    after = [ids for t, ids in seen if t > 3.5]
    assert before and after  # both tracks held on each side of the crossing at t = 3 s
    assert sorted(before[-1].values()) == [-1.0, 1.0]  # one moving each way
    assert all(ids == before[-1] for ids in after)  # each keeps its id (and its direction) through it


def test_tracks_are_confirmed_then_deleted():
    tracker = ShadowTracker()
    assert tracker.step([blob(0, 0)]) == [] and tracker.step([blob(0, 0)]) == []
    assert len(tracker.step([blob(0, 0)])) == 1
    for _ in range(6):
        tracker.step([])
    assert tracker.tracks == []
    assert tracker.step([]) == []


def _revealed(config: TrackerConfig) -> list[list]:
    """A 40 m × 20 m shadow whose visible part grows by 2 m of semi-axis a frame as a camera's
    footprint slides over it (the centre shifting with it), as the predictor sees it at 5 Hz."""
    tracker = ShadowTracker(config)
    out = []
    for k in range(10):
        a = min(6.0 + 2.0 * k, 20.0)
        out.append(tracker.step([blob(100.0 - 20.0 + a, 0.0, a=a, b=min(4.0 + k, 10.0))]))
    return out


def test_a_shadow_growing_into_view_stays_one_confirmed_track():
    confirmed = _revealed(TrackerConfig(dt=0.2))
    assert all(len(c) == 1 for c in confirmed[2:])  # published from its third frame on, without a gap
    assert len({c[0].id for c in confirmed[2:]}) == 1
    final = confirmed[-1][0]
    assert abs(final.ekf.x[4] - 20.0) < 1.0 and abs(final.ekf.x[0] - 100.0) < 1.0  # the last look's extent
    assert np.hypot(*final.velocity) < 2.0  # the reveal is not taken for a drift of 10 m/s


def test_without_the_overlap_pass_the_growing_shadow_goes_unpublished():
    confirmed = _revealed(TrackerConfig(dt=0.2, overlap=False))
    assert any(len(c) == 0 for c in confirmed[2:])  # the gate alone loses it: the reason for the pass


def test_the_overlap_pass_leaves_separate_shadows_apart():
    tracker = ShadowTracker(TrackerConfig(dt=0.2))
    for _ in range(3):
        tracker.step([blob(0.0, 0.0, a=5.0, b=3.0)])
    # a new shadow 30 m off: outside the gate and not overlapping, so a new, tentative track
    tracker.step([blob(0.0, 0.0, a=5.0, b=3.0), blob(30.0, 0.0, a=5.0, b=3.0)])
    assert sorted(t.hits for t in tracker.tracks) == [1, 4]


def test_the_pieces_of_a_confirmed_shadow_are_published_in_the_frame_it_splits():
    tracker = ShadowTracker(TrackerConfig(dt=0.2))
    for k in range(5):  # a 20 m × 12 m shadow drifting at 1 m/s along x
        tracker.step([blob(0.2 * k, 0.0, a=20.0, b=12.0)])
    # the extraction now splits it in three (as k-means does when its outline changes)
    pieces = [blob(x, y, a=7.0, b=6.0) for x, y in ((-12.0, 0.0), (1.0, 4.0), (13.0, -2.0))]
    confirmed = tracker.step(pieces)
    centres = sorted(round(float(t.ekf.x[0])) for t in confirmed)
    assert centres == [-12, 1, 13]  # every piece, not only the one the old track took
    assert all(abs(t.velocity[0] - 1.0) < 0.5 for t in confirmed)  # with the shadow's drift


def test_a_new_shadow_beside_a_confirmed_one_is_not_confirmed_at_once():
    tracker = ShadowTracker(TrackerConfig(dt=0.2))
    for _ in range(4):
        tracker.step([blob(0.0, 0.0, a=20.0, b=12.0)])
    confirmed = tracker.step([blob(0.0, 0.0, a=20.0, b=12.0), blob(0.0, 40.0, a=7.0, b=6.0)])
    assert [round(float(t.ekf.x[1])) for t in confirmed] == [0]  # the one 40 m off waits for its hits
