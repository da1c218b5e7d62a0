"""The suite's nodes in one process: one interpreter, one DDS participant, one single-threaded executor
(what a ROS 2 component container does for C++ nodes). ``ros2 launch ... one_process:=true`` starts it;
by hand:

    ros2 run glintguard_bringup glintguard_suite shadow_predictor dfaa_altitude ifds_planner sim_bridge \\
        --ros-args -r __ns:=/uav1 --params-file suite.yaml

The parameter file keys each node by its full name (``/uav1/ifds_planner``): one process serves every
node, so a ``/**`` section would reach them all. Each node module is imported only when named, and only
what it imports is loaded. The nodes' callbacks are short (the planner's cycle is the longest), so one
thread keeps the 10 Hz of each.
"""

from __future__ import annotations

import importlib
import sys

import rclpy
import rclpy.executors  # noqa: F401  (node_params.run catches its ExternalShutdownException)
from rclpy.utilities import remove_ros_args

from glintguard_common import node_params

# node name → the module whose create() (or node class) makes it
NODES = {"shadow_predictor": ("shadow_predictor.node", "ShadowPredictorNode"),
         "shadow_segmenter": ("shadow_predictor.node", "ShadowSegmenterNode"),
         "dfaa_altitude": ("dfaa_altitude.node", "create"),
         "ifds_planner": ("ifds_planner.node", "create"),
         "sim_bridge": ("sim_bridge.node", "BridgeNode"),
         "shadow_camera": ("glintguard_sim.node", "ShadowCameraNode")}


def factory(name: str):
    """What makes node ``name`` (imported now); a clear error for a name the suite does not have."""
    if name not in NODES:
        raise SystemExit(f"glintguard_suite: no node {name!r} (the suite's: {', '.join(NODES)})")
    module, attr = NODES[name]
    return getattr(importlib.import_module(module), attr)


def main(args=None) -> None:
    argv = sys.argv if args is None else args
    names = remove_ros_args(argv)[1:]
    if not names:
        raise SystemExit(f"glintguard_suite: name the nodes to run, of {', '.join(NODES)}")
    node_params.run([factory(n) for n in names], rclpy, argv)
