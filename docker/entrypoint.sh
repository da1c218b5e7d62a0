#!/bin/bash
# Source ROS 2 and the glintguard workspace, put the `glintguard` CLI on PATH, run the command.
set -e
source /opt/ros/jazzy/setup.bash
source /ws/install/setup.bash
export PATH="/ws/install/glintguard_sim/lib/glintguard_sim:${PATH}"
exec "$@"
