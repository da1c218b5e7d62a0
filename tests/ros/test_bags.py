"""The bags ``glintguard record`` writes (rosbags, no ROS needed) are real rosbag2 bags: ``ros2 bag
info`` reads them, and ``ros2 bag play`` publishes their messages to rclpy subscribers."""

import re
import subprocess
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 Jazzy (rclpy) is not sourced: make test-ros runs these")

from glintguard_common import ros_convert as rc  # noqa: E402
from glintguard_common import topics  # noqa: E402
from glintguard_sim.bags.rosbag import read_bag  # noqa: E402

from .graph import Driver, ros2, wait_for  # noqa: E402

RATE = 10.0  # ros2 bag play speed


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    bag = tmp_path_factory.mktemp("record") / "dense3"
    run = subprocess.run(["glintguard", "record", "--scenario", "dense", "--seed", "3", "--out", str(bag)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    counts: dict[str, int] = {}
    for topic, _, _ in read_bag(bag):
        counts[topic] = counts.get(topic, 0) + 1
    return bag, counts


def test_ros2_bag_info_reads_every_topic_with_its_count(recorded):
    bag, counts = recorded
    info = ros2("bag", "info", str(bag))
    assert "Storage id:        mcap" in info, info
    listed = {m.group(1): int(m.group(2)) for m in re.finditer(r"Topic: (\S+) \| Type: \S+ \| Count: (\d+)", info)}
    assert listed == counts


def test_ros2_bag_play_publishes_the_recorded_messages(recorded, tmp_path):
    bag, counts = recorded
    driver = Driver("glintguard_bag_listener")
    qos = rclpy.qos.QoSProfile(depth=1000, reliability=rclpy.qos.ReliabilityPolicy.RELIABLE)
    try:
        got = driver.collect(rc.rclpy_types(topics.SETPOINT.msgtype), "/" + topics.SETPOINT.name, qos)
        play = subprocess.Popen(["ros2", "bag", "play", str(bag), "--rate", str(RATE)],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        duration = max(t for _, t, _ in read_bag(bag, (topics.SETPOINT.name,)))
        assert play.wait(duration / RATE + 60.0) == 0, play.stdout.read()
        assert wait_for(lambda: len(got) >= counts[topics.SETPOINT.name], 5.0)
    finally:
        time.sleep(0.2)
        driver.close()
    assert len(got) == counts[topics.SETPOINT.name]
    played = np.array([(*rc.xyz(m.position), *rc.xyz(m.velocity)) for _, m in got])
    stored = np.array([(*rc.xyz(m.position), *rc.xyz(m.velocity))
                       for _, _, m in read_bag(bag, (topics.SETPOINT.name,))])
    np.testing.assert_array_equal(played, stored)  # the same numbers, in the same order
