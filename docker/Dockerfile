# glintguard node suite on ROS 2 Jazzy (Ubuntu 24.04: Python 3.12, numpy 1.26, scipy 1.11).
#   docker compose -f docker/compose.yaml build      (from the repository root)
FROM ros:jazzy

SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive PIP_BREAK_SYSTEM_PACKAGES=1 PYTHONUNBUFFERED=1

# what Ubuntu and ROS package: the scientific stack at the image's versions, the message packages, RViz
RUN apt-get update && apt-get install -y --no-install-recommends \
        python3-pip python3-numpy python3-scipy python3-matplotlib python3-pandas python3-yaml python3-tqdm \
        python3-pytest python3-hypothesis \
        ros-jazzy-nav-msgs ros-jazzy-geometry-msgs ros-jazzy-visualization-msgs ros-jazzy-diagnostic-msgs \
        ros-jazzy-rviz2 ros-jazzy-launch-testing ros-jazzy-launch-testing-ros ros-jazzy-launch-pytest \
    && rm -rf /var/lib/apt/lists/*

# what they do not: pip, from the one list of the packages' dependencies (requirements.txt), and the
# test tools the packages' own tests use
COPY requirements.txt /tmp/requirements.txt
RUN pip3 install --no-cache-dir -r /tmp/requirements.txt "pytest-benchmark>=4.0" "fastkml>=1.0" "lxml>=4.9"

WORKDIR /ws
# the `glintguard` CLI (installed where `ros2 run` looks) and the .msg files rosbags needs, for the tests too;
# one OpenBLAS thread: the nodes' matrices are small, and an idle OpenBLAS pool spins (a tenth of a core)
ENV PATH=/ws/install/glintguard_sim/lib/glintguard_sim:${PATH} \
    GLINTGUARD_MSG_DIR=/ws/install/glintguard_msgs/share/glintguard_msgs/msg \
    OPENBLAS_NUM_THREADS=1
COPY src /ws/src
COPY pyproject.toml /ws/pyproject.toml
RUN source /opt/ros/jazzy/setup.bash \
    && colcon build --event-handlers console_direct- \
    && colcon test --event-handlers console_direct- --pytest-args -q \
    && colcon test-result --verbose

COPY docker/entrypoint.sh /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["bash"]
