"""The rclpy tests: the real nodes in their own processes on a real ROS 2 Jazzy (``make test-ros``).

Every test here is marked ``ros``: ``make test`` runs them through tools/ros-test, with ROS 2
sourced and ros2_ws built. Without rclpy each module skips itself and says why.
"""

from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


@pytest.hookimpl(tryfirst=True)  # before -m selects
def pytest_collection_modifyitems(items) -> None:
    for item in items:
        if HERE in Path(str(item.path)).resolve().parents:
            item.add_marker(pytest.mark.ros)
