"""PoseHistory: the pose at a sensor's stamp, against hand-computed interpolations."""

import math

import numpy as np
import pytest

from glintguard_common.pose_history import PoseHistory


def test_a_pose_between_two_is_interpolated_in_position_and_along_the_shorter_arc_in_yaw():
    history = PoseHistory()
    history.add(10.0, np.array([0.0, 0.0, 40.0]), math.radians(170))
    history.add(10.1, np.array([1.0, -2.0, 39.0]), math.radians(-170))  # 20° on, across ±180°
    position, yaw = history.at(10.025, tolerance_s=0.3)
    np.testing.assert_allclose(position, [0.25, -0.5, 39.75])
    assert math.degrees(yaw) == pytest.approx(175.0)
    position, _ = history.at(10.1, tolerance_s=0.3)
    np.testing.assert_allclose(position, [1.0, -2.0, 39.0])


def test_beyond_the_history_the_nearest_pose_serves_only_within_the_tolerance():
    history = PoseHistory()
    history.add(5.0, np.zeros(3), 0.0)
    history.add(5.1, np.ones(3), 0.5)
    assert history.at(5.3, tolerance_s=0.3)[1] == 0.5
    assert history.at(4.8, tolerance_s=0.3)[1] == 0.0
    assert history.at(5.5, tolerance_s=0.3) is None
    assert PoseHistory().at(0.0, tolerance_s=1.0) is None


def test_a_late_pose_takes_its_place_and_old_ones_are_forgotten():
    history = PoseHistory(span_s=1.0)
    for t in (0.0, 0.2, 0.1):  # 0.1 arrives last
        history.add(t, np.array([t, 0.0, 0.0]), 0.0)
    np.testing.assert_allclose(history.at(0.15, 0.05)[0], [0.15, 0.0, 0.0])
    history.add(1.15, np.zeros(3), 0.0)  # 0.0 and 0.1 fall out of the last second
    assert history.at(0.05, tolerance_s=0.05) is None
    assert history.newest_t == 1.15


def test_a_gap_in_the_odometry_is_not_bridged():
    history = PoseHistory()
    history.add(0.0, np.zeros(3), 0.0)
    history.add(1.0, np.full(3, 10.0), 0.0)
    assert history.at(0.5, tolerance_s=0.3) is None  # 0.5 s from either: no pose to trust
    np.testing.assert_allclose(history.at(0.9, tolerance_s=0.3)[0], 10.0)  # the nearest, within 0.3 s


@pytest.mark.parametrize("t, position, yaw", [(math.nan, np.zeros(3), 0.0), (0.0, np.array([0.0, math.inf, 0.0]), 0.0),
                                              (0.0, np.zeros(2), 0.0), (0.0, np.zeros(3), math.nan)])
def test_a_bad_pose_is_refused(t, position, yaw):
    with pytest.raises(ValueError, match="finite"):
        PoseHistory().add(t, position, yaw)
