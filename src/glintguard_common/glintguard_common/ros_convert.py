"""ROS 2 messages ⇄ glintguard domain types, written once against the messages' field structure.

No ROS import here. Reading needs only attribute access. Building takes
``types``: a lookup from a full type name ("geometry_msgs/msg/Vector3") to a
constructor that accepts the fields as keywords and defaults the rest:
rclpy's generated classes are such constructors (``rclpy_types``), and
glintguard_sim.bags.rosbag makes them from a rosbags typestore, so the same code
writes live topics and rosbag2 files. Frames: map (ENU) and base_link (FLU);
Odometry's twist is in base_link, as REP-105 says.
"""

from __future__ import annotations

import array
import importlib
import math
from collections.abc import Callable
from functools import cache

import numpy as np
from scipy.spatial.transform import Rotation

from glintguard_common.state import AltitudeCommand, Setpoint, UAVState
from glintguard_common.superellipsoid import ObstacleArrays

TypeLookup = Callable[[str], Callable[..., object]]
KINDS = ("shadow", "terrain_shadow", "cloud_shadow", "observed_shadow", "glint")  # ShadowObstacle.KIND_* order
KIND_COLORS = {"shadow": (0.3, 0.3, 0.3), "terrain_shadow": (0.35, 0.25, 0.1), "cloud_shadow": (0.4, 0.4, 0.6),
               "observed_shadow": (0.1, 0.1, 0.1), "glint": (1.0, 0.9, 0.2)}


@cache
def rclpy_types(name: str):
    """The generated class of ``pkg/msg/Name`` (only in a ROS 2 environment), imported once."""
    pkg, _, cls = name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), cls)


# -- small pieces -------------------------------------------------------------------------
def to_time(t: float, types: TypeLookup):
    sec = math.floor(t)
    return types("builtin_interfaces/msg/Time")(sec=int(sec), nanosec=min(int(round((t - sec) * 1e9)), 999_999_999))


def from_time(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def header(t: float, types: TypeLookup, frame_id: str = "map"):
    return types("std_msgs/msg/Header")(stamp=to_time(t, types), frame_id=frame_id)


def vector3(v, types: TypeLookup):
    return types("geometry_msgs/msg/Vector3")(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def point(v, types: TypeLookup):
    return types("geometry_msgs/msg/Point")(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def xyz(msg) -> np.ndarray:
    return np.array([msg.x, msg.y, msg.z], dtype=float)


def yaw_quaternion(yaw: float, types: TypeLookup):
    return types("geometry_msgs/msg/Quaternion")(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def quaternion_yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def pose(position, yaw: float, types: TypeLookup):
    return types("geometry_msgs/msg/Pose")(position=point(position, types), orientation=yaw_quaternion(yaw, types))


def _rotation(q) -> Rotation:
    n = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    return Rotation.from_quat([q.x, q.y, q.z, q.w]) if n > 1e-9 else Rotation.identity()


# -- odometry ⇄ state ---------------------------------------------------------------------
def state_to_odometry(state: UAVState, types: TypeLookup, frame_id: str = "map", child: str = "base_link"):
    """A level attitude at the state's yaw; the twist in base_link."""
    body_v = Rotation.from_euler("z", state.yaw).inv().apply(state.velocity)
    return types("nav_msgs/msg/Odometry")(
        header=header(state.t, types, frame_id), child_frame_id=child,
        pose=types("geometry_msgs/msg/PoseWithCovariance")(pose=pose(state.position, state.yaw, types),
                                                          covariance=np.zeros(36)),
        twist=types("geometry_msgs/msg/TwistWithCovariance")(
            twist=types("geometry_msgs/msg/Twist")(linear=vector3(body_v, types), angular=vector3((0, 0, 0), types)),
            covariance=np.zeros(36)))


def transform(t: float, parent: str, child: str, translation, rotation: Rotation, types: TypeLookup):
    """geometry_msgs/TransformStamped: ``child``'s pose in ``parent`` (tf2's convention)."""
    x, y, z, w = rotation.as_quat()
    return types("geometry_msgs/msg/TransformStamped")(
        header=header(t, types, parent), child_frame_id=child, transform=types("geometry_msgs/msg/Transform")(
            translation=vector3(translation, types),
            rotation=types("geometry_msgs/msg/Quaternion")(x=float(x), y=float(y), z=float(z), w=float(w))))


def state_to_transform(state: UAVState, types: TypeLookup, frame_id: str = "map", child: str = "base_link"):
    """map → base_link: the state's position and a level attitude at its yaw, as its odometry."""
    return transform(state.t, frame_id, child, state.position, Rotation.from_euler("z", state.yaw), types)


def tf_message(transforms: list, types: TypeLookup):
    return types("tf2_msgs/msg/TFMessage")(transforms=list(transforms))


def odometry_to_state(msg) -> UAVState:
    """Raises ValueError on non-finite values (UAVState validates)."""
    q = msg.pose.pose.orientation
    velocity = _rotation(q).apply(xyz(msg.twist.twist.linear))
    return UAVState(from_time(msg.header.stamp), xyz(msg.pose.pose.position), velocity, quaternion_yaw(q))


# -- planner I/O --------------------------------------------------------------------------
def setpoint_to_msg(sp: Setpoint, types: TypeLookup, frame_id: str = "map"):
    return types("glintguard_msgs/msg/Setpoint")(
        header=header(sp.t, types, frame_id), position=point(sp.position, types),
        velocity=vector3(sp.velocity, types), yaw=float(sp.yaw), yaw_rate=float(sp.yaw_rate))


def msg_to_setpoint(msg) -> Setpoint:
    return Setpoint(from_time(msg.header.stamp), xyz(msg.position), xyz(msg.velocity), msg.yaw, msg.yaw_rate)


def altitude_to_msg(cmd: AltitudeCommand, types: TypeLookup):
    return types("glintguard_msgs/msg/AltitudeCommand")(
        header=header(cmd.t, types), target_altitude=float(cmd.target_altitude), active=bool(cmd.active),
        effective_width=float(cmd.effective_width_m), gsd=float(cmd.gsd_m), k_h=float(cmd.k_h),
        max_rate=float(cmd.max_rate))


def msg_to_altitude(msg) -> AltitudeCommand:
    return AltitudeCommand(from_time(msg.header.stamp), msg.target_altitude, bool(msg.active), msg.effective_width,
                           msg.gsd, msg.k_h, msg.max_rate)


def status_to_msg(status, t: float, types: TypeLookup, inputs: tuple[float, float, float] | None = None):
    """``status``: an ifds_planner PlannerStatus (duck-typed: no planner import here); ``inputs``: the
    stamps of the state, obstacles and altitude command the cycle used (PlannerCore.input_stamps;
    a non-finite one is written as 0, none)."""
    stamps = [to_time(s if math.isfinite(s) else 0.0, types) for s in (inputs or (0.0, 0.0, 0.0))]
    return types("glintguard_msgs/msg/PlannerStatus")(
        header=header(t, types), mode=status.mode, feasible=bool(status.feasible),
        fallback_active=bool(status.fallback_active), step_time=float(status.step_time_s),
        candidates=int(status.candidates), best_cost=float(status.best_cost), message=status.message,
        state_stamp=stamps[0], obstacles_stamp=stamps[1], altitude_stamp=stamps[2])


def path_to_msg(points: np.ndarray, t: float, dt: float, types: TypeLookup):
    """nav_msgs/Path of (N, 3) predicted positions, one every ``dt`` from ``t``."""
    poses = [types("geometry_msgs/msg/PoseStamped")(header=header(t + i * dt, types), pose=pose(p, 0.0, types))
             for i, p in enumerate(np.asarray(points, dtype=float))]
    return types("nav_msgs/msg/Path")(header=header(t, types), poses=poses)


# -- obstacles ----------------------------------------------------------------------------
def obstacles_to_msg(obs: ObstacleArrays, t: float, horizon_s: float, types: TypeLookup,
                     kinds: list[str] | None = None, covariances: np.ndarray | None = None):
    """ShadowObstacleArray of obstacles described at time ``t``; covariances (K, 3, 3) or NaN."""
    kinds = kinds or ["shadow"] * len(obs)
    items = []
    for k in range(len(obs)):
        cov = np.full(9, np.nan) if covariances is None else np.asarray(covariances[k], dtype=float).reshape(9)
        items.append(types("glintguard_msgs/msg/ShadowObstacle")(
            id=int(obs.ids[k]), kind=KINDS.index(kinds[k]) if kinds[k] in KINDS else 0,
            pose=pose(obs.center[k], float(obs.yaw[k]), types), semi_axes=vector3(obs.semi_axes[k], types),
            exponents=vector3(obs.exponents[k], types), expansion=vector3(obs.expansion[k], types),
            velocity=vector3(obs.velocity[k], types), growth=vector3(obs.growth[k], types), covariance=cov))
    return types("glintguard_msgs/msg/ShadowObstacleArray")(header=header(t, types), horizon_s=float(horizon_s),
                                                            obstacles=items)


def msg_to_obstacles(msg) -> tuple[ObstacleArrays, float, list[str]]:
    """(obstacles, the time they are described at, kinds). Invalid entries raise ValueError."""
    from glintguard_common.superellipsoid import SuperEllipsoid

    out, kinds = [], []
    for o in msg.obstacles:
        out.append(SuperEllipsoid(center=xyz(o.pose.position), semi_axes=xyz(o.semi_axes), exponents=xyz(o.exponents),
                                  yaw=quaternion_yaw(o.pose.orientation), expansion=xyz(o.expansion),
                                  velocity=xyz(o.velocity), growth=xyz(o.growth), obstacle_id=int(o.id)))
        kinds.append(KINDS[o.kind] if o.kind < len(KINDS) else "shadow")
    return ObstacleArrays.from_obstacles(out), from_time(msg.header.stamp), kinds


def obstacle_markers(obs: ObstacleArrays, t: float, horizon_s: float, types: TypeLookup,
                     kinds: list[str] | None = None):
    """RViz MarkerArray: each obstacle as an ellipsoid (expanded extents) coloured by kind, and a
    fainter copy where it is predicted at the end of the horizon (namespace "predicted")."""
    kinds = kinds or ["shadow"] * len(obs)
    markers = [types("visualization_msgs/msg/Marker")(header=header(t, types), ns="shadows", id=0, action=3)]  # clear
    for ns, dt, alpha in (("shadows", 0.0, 0.6), ("predicted", horizon_s, 0.2)):
        centers, axes = obs.at(dt)
        for k in range(len(obs)):
            r, g, b = KIND_COLORS.get(kinds[k], KIND_COLORS["shadow"])
            markers.append(types("visualization_msgs/msg/Marker")(
                header=header(t, types), ns=ns, id=int(obs.ids[k]), type=2, action=0,  # SPHERE, ADD
                pose=pose(centers[k], float(obs.yaw[k]), types), scale=vector3(2.0 * axes[k], types),
                color=types("std_msgs/msg/ColorRGBA")(r=r, g=g, b=b, a=alpha),
                lifetime=types("builtin_interfaces/msg/Duration")(sec=1, nanosec=0)))
    return types("visualization_msgs/msg/MarkerArray")(markers=markers)


def mask_to_occupancy(frame: np.ndarray, origin: tuple[float, float], cell: float, t: float, types: TypeLookup):
    """An int8 (rows northward) grid → nav_msgs/OccupancyGrid in the map frame (−1 unknown, 0 free, 100 shadow)."""
    frame = np.ascontiguousarray(frame, dtype=np.int8)
    rows, cols = frame.shape
    info = types("nav_msgs/msg/MapMetaData")(
        map_load_time=to_time(t, types), resolution=float(cell), width=cols, height=rows,
        origin=pose((origin[0], origin[1], 0.0), 0.0, types))
    # rclpy's int8[] fields take an array.array; rosbags' take a numpy array
    data = array.array("b", frame.tobytes()) if types is rclpy_types else frame.ravel()
    return types("nav_msgs/msg/OccupancyGrid")(header=header(t, types), info=info, data=data)


def occupancy_to_frame(msg) -> tuple[np.ndarray, tuple[float, float], float]:
    """nav_msgs/OccupancyGrid → (int8 frame (rows northward), south-west origin, cell): −1 unknown (any
    negative value), 100 shadow (≥ 50), 0 sunlit. Only unrotated grids are accepted (ValueError otherwise)."""
    info = msg.info
    q = info.origin.orientation
    if abs(quaternion_yaw(q)) > 1e-6 or info.width == 0 or info.height == 0 or not info.resolution > 0:
        raise ValueError("observed mask must be a non-empty, unrotated occupancy grid")
    data = np.asarray(msg.data, dtype=np.int16).reshape(info.height, info.width)
    frame = np.where(data < 0, -1, np.where(data >= 50, 100, 0)).astype(np.int8)
    return frame, (float(info.origin.position.x), float(info.origin.position.y)), float(info.resolution)


def diagnostics(name: str, level_ok: bool, message: str, values: dict, t: float, types: TypeLookup):
    """diagnostic_msgs/DiagnosticArray with one status (OK or WARN) and key/value pairs."""
    cls = types("diagnostic_msgs/msg/DiagnosticStatus")
    status = cls(
        level=cls.OK if level_ok else cls.WARN, name=name, message=message, hardware_id="mavlink",
        values=[types("diagnostic_msgs/msg/KeyValue")(key=str(k), value=str(v)) for k, v in values.items()])
    return types("diagnostic_msgs/msg/DiagnosticArray")(header=header(t, types), status=[status])


NAVSAT_STATUS_NO_FIX, NAVSAT_STATUS_FIX, NAVSAT_SERVICE_GPS = -1, 0, 1


def navsatfix(lat: float, lon: float, alt_ellipsoid: float, fix_type: int, t: float, types: TypeLookup,
              frame_id: str = "base_link"):
    """sensor_msgs/NavSatFix: altitude above the WGS 84 ellipsoid (NaN if unknown), covariance unknown."""
    status = types("sensor_msgs/msg/NavSatStatus")(
        status=NAVSAT_STATUS_FIX if fix_type >= 3 else NAVSAT_STATUS_NO_FIX, service=NAVSAT_SERVICE_GPS)
    return types("sensor_msgs/msg/NavSatFix")(header=header(t, types, frame_id), status=status, latitude=float(lat),
                                             longitude=float(lon), altitude=float(alt_ellipsoid),
                                             position_covariance=np.zeros(9), position_covariance_type=0)


def string(text: str, types: TypeLookup):
    return types("std_msgs/msg/String")(data=text)
