"""The glintguard node suite for one UAV: shadow predictor, DFAA, IFDS+MPC planner, MAVLink bridge
(+ the simulated shadow camera, + RViz).

ros2 launch glintguard_bringup glintguard.launch.py mission_file:=/data/mission.json \
    autopilot:=px4 connection_url:=udpin:0.0.0.0:14540 namespace:=uav1 use_sim_time:=false \
    sim_camera:=true sun_utc:=2024-07-15T04:00:00 rviz:=true

camera_output:=image (with sim_camera:=true) renders camera frames instead of perfect masks, and
the shadow segmenter turns them into the predictor's observed masks; on a real UAV, start
shadow_segmenter_node on the camera driver's camera/image_raw and camera/camera_info.

The survey is refused here at night or with the sun below its minimum (at the wall clock, or at
sun_utc), at a geographic mission's site (``glintguard mission import``) or, for a generated mission,
at the predictor's latitude/longitude; the bridge places a geographic mission by the autopilot's GPS
origin.

Every node reads its YAML from ``config_dir`` (the package's config/ by default). The mission file
and the vehicle set the few values that differ per flight (glintguard_common.deployment): the map
origin, the geofence, the take-off altitude and the flight envelope matched to the vehicle's
calibrated model. One file for every variant.
"""

import os
import subprocess
import sys
from datetime import UTC, datetime, timedelta

from ament_index_python.packages import get_package_share_directory
from glintguard_bringup.params_file import one_process_params
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, OpaqueFunction, SetEnvironmentVariable
from launch_ros.actions import Node, PushRosNamespace

from glintguard_common.deployment import node_overrides

NODES = (("shadow_predictor", "shadow_predictor_node"), ("dfaa_altitude", "dfaa_altitude_node"),
         ("ifds_planner", "ifds_planner_node"), ("sim_bridge", "sim_bridge_node"))
CAMERA = ("glintguard_sim", "shadow_camera_node", "shadow_camera")
SEGMENTER = ("shadow_predictor", "shadow_segmenter_node", "shadow_segmenter")
FLAGS = ("allow_arming", "use_sim_time", "rviz", "sim_camera", "one_process")


def _time_offset(sun_utc: str) -> float:
    """Seconds from now to ``sun_utc`` (ISO 8601, UTC): the predictor's sun is that instant's."""
    if not sun_utc:
        return 0.0
    when = datetime.fromisoformat(sun_utc)
    when = when.replace(tzinfo=UTC) if when.tzinfo is None else when
    return when.timestamp() - datetime.now(UTC).timestamp()


def _refusal(mission_file: str, sun_utc: str, config_dir: str) -> str:
    """Why the survey cannot be flown now (or at ``sun_utc``): night, a sun too low; "" if it can. The
    place is the mission's site, or for a generated mission the predictor's latitude/longitude. Checked
    in a short-lived process: this one lives as long as the flight, and numpy, pyproj and the site's
    raster would stay loaded in it for one check."""
    when = datetime.now(UTC) + timedelta(seconds=_time_offset(sun_utc))
    run = subprocess.run([sys.executable, "-m", "shadow_predictor.site", mission_file,
                          os.path.join(config_dir, "shadow_predictor.yaml"), when.isoformat()],
                         capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"the survey's sun could not be checked: {run.stderr.strip()[-800:]}")
    return run.stdout.strip()


def _suite(context) -> list:
    arg = {name: context.launch_configurations[name] for name in context.launch_configurations}
    refusal = _refusal(arg["mission_file"], arg["sun_utc"], arg["config_dir"])
    if refusal:
        raise RuntimeError(f"the survey is refused: {refusal}")
    flag = {name: arg[name] == "true" for name in FLAGS}
    autopilot = arg["autopilot"]
    vehicle = arg["vehicle"] if arg["vehicle"] != "auto" else (autopilot if autopilot != "auto" else "point_mass")
    per_node = node_overrides(arg["mission_file"], vehicle)
    per_node["sim_bridge"].update({"connection_url": arg["connection_url"], "bridge.autopilot": autopilot,
                                   "bridge.allow_arming": flag["allow_arming"]})
    for name in ("shadow_predictor", "shadow_segmenter"):
        per_node.setdefault(name, {})["time_offset_s"] = _time_offset(arg["sun_utc"])
    images = arg["camera_output"] == "image"
    per_node["shadow_camera"] = {"output": arg["camera_output"]}
    # no ~/get_type_description service: one fewer entity in the executor's wait set at every wake-up
    common = {"use_sim_time": flag["use_sim_time"], "start_type_description_service": False}
    mission = {"mission_file": arg["mission_file"]}
    share = get_package_share_directory("glintguard_bringup")

    def sources(name: str) -> list:
        """A node's parameters in order (later wins): its YAML, then the launch's values."""
        return [os.path.join(arg["config_dir"], f"{name}.yaml"), common,
                {} if name == "sim_bridge" else mission, per_node.get(name, {})]

    def node(pkg: str, exe: str, name: str) -> Node:
        return Node(package=pkg, executable=exe, name=name, output="screen", emulate_tty=True,
                    parameters=sources(name))

    suite = [(pkg, exe, pkg) for pkg, exe in NODES] + ([SEGMENTER] if flag["sim_camera"] and images else [])
    if flag["one_process"]:  # the camera stays a process of its own: on a UAV it is the camera's driver
        names = [name for _, _, name in suite]
        params = {name: sources(name) for name in names}
        nodes = [Node(package="glintguard_bringup", executable="glintguard_suite", output="screen", emulate_tty=True,
                      arguments=names, ros_arguments=["--params-file", one_process_params(params, arg["namespace"])])]
    else:
        nodes = [node(*n) for n in suite]
    if flag["sim_camera"]:
        nodes.append(node(*CAMERA))
    if flag["rviz"]:
        nodes.append(Node(package="rviz2", executable="rviz2", parameters=[common],
                          arguments=["-d", os.path.join(share, "rviz", "glintguard.rviz")]))
    # numpy's OpenBLAS starts a thread per core that spins after each call; the nodes' matrices are small, and
    # one thread does them as fast while sparing a tenth of a core (docs/containers.md)
    one_blas_thread = SetEnvironmentVariable("OPENBLAS_NUM_THREADS", "1")
    return [GroupAction([PushRosNamespace(arg["namespace"]), one_blas_thread, *nodes])]


def generate_launch_description() -> LaunchDescription:
    share = get_package_share_directory("glintguard_bringup")
    boolean = {"choices": ["true", "false"], "default_value": "false"}
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value="uav1", description="one namespace per UAV"),
        DeclareLaunchArgument("mission_file", description="mission JSON with the river (glintguard scenario)"),
        DeclareLaunchArgument("autopilot", default_value="auto", choices=["auto", "px4", "ardupilot"]),
        DeclareLaunchArgument("vehicle", default_value="auto", choices=["auto", "px4", "ardupilot", "point_mass"],
                              description="calibrated model the planner's envelope is matched to (auto: the "
                                          "autopilot's; point_mass: the YAML's envelope as it is)"),
        DeclareLaunchArgument("connection_url", default_value="udpin:0.0.0.0:14540",
                              description="pymavlink connection string of the flight controller"),
        DeclareLaunchArgument("allow_arming", **boolean),
        DeclareLaunchArgument("use_sim_time", **boolean),
        DeclareLaunchArgument("config_dir", default_value=os.path.join(share, "config"),
                              description="directory with <node>.yaml parameter files"),
        DeclareLaunchArgument("sim_camera", **boolean,
                              description="start the simulated shadow camera on the mission's true shadows"),
        DeclareLaunchArgument("camera_output", default_value="mask", choices=["mask", "image"],
                              description="the simulated camera's output: perfect shadow masks, or rendered "
                                          "frames for the shadow segmenter"),
        DeclareLaunchArgument("sun_utc", default_value="",
                              description="ISO 8601 UTC instant whose sun the predictor uses (default: the clock's)"),
        DeclareLaunchArgument("rviz", **boolean),
        DeclareLaunchArgument("one_process", **boolean,
                              description="the suite's nodes in one process and one executor (a companion "
                                          "computer's footprint); the simulated camera stays apart"),
        OpaqueFunction(function=_suite),
    ])
