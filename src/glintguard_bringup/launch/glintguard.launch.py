"""The glintguard node suite for one UAV: shadow predictor, DFAA, IFDS+MPC planner, MAVLink bridge (+ RViz).

ros2 launch glintguard_bringup glintguard.launch.py mission_file:=/data/mission.json \
    autopilot:=px4 connection_url:=udpin:0.0.0.0:14540 namespace:=uav1 use_sim_time:=false rviz:=true

Every node reads its YAML from ``config_dir`` (the package's config/ by default); the launch
arguments override the few values that differ per deployment. One file for every variant.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node, PushRosNamespace

NODES = (("shadow_predictor", "shadow_predictor_node"), ("dfaa_altitude", "dfaa_altitude_node"),
         ("ifds_planner", "ifds_planner_node"), ("sim_bridge", "sim_bridge_node"))


def generate_launch_description() -> LaunchDescription:
    share = get_package_share_directory("glintguard_bringup")
    args = [
        DeclareLaunchArgument("namespace", default_value="uav1", description="one namespace per UAV"),
        DeclareLaunchArgument("mission_file", description="mission JSON with the river (glintguard scenario)"),
        DeclareLaunchArgument("autopilot", default_value="auto", choices=["auto", "px4", "ardupilot"]),
        DeclareLaunchArgument("connection_url", default_value="udpin:0.0.0.0:14540",
                              description="pymavlink connection string of the flight controller"),
        DeclareLaunchArgument("allow_arming", default_value="false", choices=["true", "false"]),
        DeclareLaunchArgument("use_sim_time", default_value="false", choices=["true", "false"]),
        DeclareLaunchArgument("config_dir", default_value=os.path.join(share, "config"),
                              description="directory with <node>.yaml parameter files"),
        DeclareLaunchArgument("rviz", default_value="false", choices=["true", "false"]),
    ]
    sim_time = {"use_sim_time": LaunchConfiguration("use_sim_time")}
    mission = {"mission_file": LaunchConfiguration("mission_file")}
    overrides = {"sim_bridge": {"connection_url": LaunchConfiguration("connection_url"),
                                "bridge.autopilot": LaunchConfiguration("autopilot"),
                                "bridge.allow_arming": LaunchConfiguration("allow_arming")}}
    nodes = [Node(package=pkg, executable=exe, name=pkg, output="screen", emulate_tty=True,
                  parameters=[PathJoinSubstitution([LaunchConfiguration("config_dir"), f"{pkg}.yaml"]),
                              sim_time, {} if pkg == "sim_bridge" else mission, overrides.get(pkg, {})])
             for pkg, exe in NODES]
    rviz = Node(package="rviz2", executable="rviz2", arguments=["-d", os.path.join(share, "rviz", "glintguard.rviz")],
                parameters=[sim_time], condition=IfCondition(LaunchConfiguration("rviz")))
    return LaunchDescription(args + [GroupAction([PushRosNamespace(LaunchConfiguration("namespace")), *nodes, rviz])])
