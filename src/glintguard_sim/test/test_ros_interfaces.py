"""Our .msg files in the Jazzy typestore, the converters through CDR, and bag record → replay."""

import math

import numpy as np
import pytest
from rosbags.typesys import get_types_from_msg
from scipy.spatial.transform import Rotation

from glintguard_common import ros_convert as rc
from glintguard_common import ros_image as ri
from glintguard_common.pinhole import Pinhole
from glintguard_common.state import AltitudeCommand, Setpoint, UAVState
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid, gamma
from glintguard_common.topics import ALL, ALTITUDE, OBSTACLES, ODOM, SETPOINT, STATUS, TF, TF_STATIC
from glintguard_sim.bags.record import record, replay, setpoints
from glintguard_sim.bags.rosbag import BagWriter, bag_qos, msg_dir, read_bag, rosbags_types, typestore
from glintguard_sim.flight.closed_loop import SimConfig, initial_state, make_planner
from glintguard_sim.world.scenario import generate
from ifds_planner.core import PlannerCore
from ifds_planner.plan import PlannerStatus

STORE = typestore()
T = rosbags_types(STORE)


def cdr(msg, msgtype):
    """Serialise and parse back: a field of the wrong type or a missing field fails here."""
    return STORE.deserialize_cdr(STORE.serialize_cdr(msg, msgtype), msgtype)


def test_every_msg_file_is_registered_and_a_broken_one_fails():
    names = sorted(f.stem for f in msg_dir().glob("*.msg"))
    assert names == ["AltitudeCommand", "PlannerStatus", "Setpoint", "ShadowObstacle", "ShadowObstacleArray"]
    for n in names:
        assert f"glintguard_msgs/msg/{n}" in STORE.types
    assert rc.KINDS.index("glint") == STORE.types["glintguard_msgs/msg/ShadowObstacle"].KIND_GLINT
    assert STORE.types["glintguard_msgs/msg/PlannerStatus"].MODE_FALLBACK == "fallback"
    with pytest.raises(Exception):  # noqa: B017 - rosbags raises its own parse error
        get_types_from_msg("float64 x\ngeometry_msgs/Vector3 [bad name]\n", "glintguard_msgs/msg/Broken")
    for topic in ALL:
        assert topic.msgtype in STORE.types, topic


def test_odometry_round_trip_with_the_twist_in_base_link():
    state = UAVState(12.25, [1.0, 2.0, 80.0], [4.0, 5.0, 0.5], 0.7)
    msg = cdr(rc.state_to_odometry(state, T), ODOM.msgtype)
    assert (msg.header.frame_id, msg.child_frame_id) == ("map", "base_link")
    c, s = math.cos(0.7), math.sin(0.7)  # body = R(−ψ)·world
    np.testing.assert_allclose(rc.xyz(msg.twist.twist.linear), [c * 4 + s * 5, -s * 4 + c * 5, 0.5])
    back = rc.odometry_to_state(msg)
    np.testing.assert_allclose(back.velocity, state.velocity)
    assert back.t == pytest.approx(12.25) and back.yaw == pytest.approx(0.7)
    msg.pose.pose.position.x = float("nan")
    with pytest.raises(ValueError):
        rc.odometry_to_state(msg)


def test_the_body_transform_is_the_odometry_pose():
    state = UAVState(12.25, [1.0, 2.0, 80.0], [4.0, 5.0, 0.5], 0.7)
    tf = cdr(rc.tf_message([rc.state_to_transform(state, T)], T), TF.msgtype).transforms[0]
    assert (tf.header.frame_id, tf.child_frame_id) == ("map", "base_link")
    np.testing.assert_allclose(rc.xyz(tf.transform.translation), state.position)
    assert rc.quaternion_yaw(tf.transform.rotation) == pytest.approx(0.7)


@pytest.mark.parametrize("tilt", [0.0, 0.5])
def test_the_camera_mount_points_its_optical_axes_as_rep_103_says(tilt):
    """Optical frame: z along the view (down, pitched ``tilt`` forward), x to the body's right (−y)."""
    tf = cdr(rc.tf_message([ri.camera_mount_transform(3.0, tilt, T)], T), TF_STATIC.msgtype).transforms[0]
    assert (tf.header.frame_id, tf.child_frame_id) == ("base_link", "camera_optical_frame")
    q = tf.transform.rotation
    r = Rotation.from_quat([q.x, q.y, q.z, q.w])
    np.testing.assert_allclose(r.apply([0, 0, 1]), [math.sin(tilt), 0.0, -math.cos(tilt)], atol=1e-12)
    np.testing.assert_allclose(r.apply([1, 0, 0]), [0.0, -1.0, 0.0], atol=1e-12)


def test_setpoint_altitude_status_path_round_trips():
    sp = Setpoint(3.5, [1, 2, 90], [9, 1, -2], 0.1, 0.05)
    back = rc.msg_to_setpoint(cdr(rc.setpoint_to_msg(sp, T), SETPOINT.msgtype))
    np.testing.assert_allclose(back.position, sp.position) and np.testing.assert_allclose(back.velocity, sp.velocity)
    assert (back.t, back.yaw, back.yaw_rate) == pytest.approx((3.5, 0.1, 0.05))
    cmd = AltitudeCommand(4.0, 40.0, True, math.nan, 0.06)
    back = rc.msg_to_altitude(cdr(rc.altitude_to_msg(cmd, T), "glintguard_msgs/msg/AltitudeCommand"))
    assert back.active and back.target_altitude == 40.0 and math.isnan(back.effective_width_m)
    from ifds_planner.plan import PlannerStatus

    st = cdr(rc.status_to_msg(PlannerStatus("fallback", False, True, 0.007, 48, math.inf, "stale"), 4.0, T),
             "glintguard_msgs/msg/PlannerStatus")
    assert (st.mode, st.feasible, st.fallback_active, st.candidates, st.message) == ("fallback", False, True, 48,
                                                                                      "stale")
    path = cdr(rc.path_to_msg(np.array([[0, 0, 100], [1, 0, 100]]), 4.0, 0.1, T), "nav_msgs/msg/Path")
    assert len(path.poses) == 2 and rc.from_time(path.poses[1].header.stamp) == pytest.approx(4.1)


def test_obstacles_round_trip_with_kinds_and_covariance():
    obs = ObstacleArrays.from_obstacles([
        SuperEllipsoid(center=[10, 20, 80], semi_axes=[12, 6, 55], exponents=[2, 1, 2], yaw=0.4,
                       expansion=[1.5, 2, 1.1], velocity=[1, -0.5, 0], growth=[0.1, 0, 0], obstacle_id=7),
        SuperEllipsoid(center=[-5, 0, 80], semi_axes=[3, 3, 55], obstacle_id=9)])
    cov = np.stack((np.diag([1.0, 2.0, 3.0]), np.eye(3)))
    msg = cdr(rc.obstacles_to_msg(obs, 5.0, 2.0, T, ["cloud_shadow", "glint"], cov), OBSTACLES.msgtype)
    back, stamp, kinds = rc.msg_to_obstacles(msg)
    assert stamp == 5.0 and kinds == ["cloud_shadow", "glint"] and msg.horizon_s == 2.0
    for f in ("center", "semi_axes", "exponents", "expansion", "velocity", "growth"):
        np.testing.assert_allclose(getattr(back, f), getattr(obs, f), err_msg=f)
    np.testing.assert_allclose(np.cos(back.yaw - obs.yaw), 1.0)
    np.testing.assert_array_equal(back.ids, [7, 9])
    np.testing.assert_allclose(np.asarray(msg.obstacles[0].covariance).reshape(3, 3), cov[0])
    markers = cdr(rc.obstacle_markers(obs, 5.0, 2.0, T, kinds), "visualization_msgs/msg/MarkerArray")
    assert [m.ns for m in markers.markers].count("predicted") == 2
    assert markers.markers[1].scale.x == pytest.approx(2 * 12 * 1.5)  # the expanded extent
    diag = cdr(rc.diagnostics("bridge", False, "link lost", {"armed": True}, 1.0, T),
               "diagnostic_msgs/msg/DiagnosticArray")
    assert diag.status[0].level == 1 and diag.status[0].values[0].value == "True"


def test_an_observed_frame_round_trips_with_its_unknown_cells():
    """−1 unknown, 0 sunlit, 100 shadow; another occupancy value is read as shadow from 50 up."""
    frame = np.array([[-1, 0, 100], [30, 70, -1]], dtype=np.int8)
    msg = cdr(rc.mask_to_occupancy(frame, (10.0, -4.0), 2.0, 3.5, T), "nav_msgs/msg/OccupancyGrid")
    back, origin, cell = rc.occupancy_to_frame(msg)
    np.testing.assert_array_equal(back, [[-1, 0, 100], [0, 100, -1]])
    assert origin == (10.0, -4.0) and cell == 2.0 and rc.from_time(msg.header.stamp) == 3.5


def test_unknown_fields_are_refused():
    with pytest.raises(TypeError, match="no field"):
        T("glintguard_msgs/msg/Setpoint")(yaw_acceleration=1.0)


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp("bags")
    info = record(generate("dense", 3), root / "rec")
    out = replay(root / "rec", root / "rep")
    return root / "rec", root / "rep", info, out


def test_record_writes_every_topic_with_its_qos(bags):
    rec, _, info, _ = bags
    assert info["success"]
    topics = {topic for topic, _, _ in read_bag(rec)}
    assert topics == {"uav/odom", "shadows/obstacles", "shadows/markers", "dfaa/altitude_command",
                      "planner/setpoint", "planner/predicted_path", "planner/status"}
    qos = bag_qos(rec)
    assert qos["uav/odom"][0].reliability.name == "BEST_EFFORT"
    assert qos["shadows/obstacles"][0].durability.name == "TRANSIENT_LOCAL"
    assert qos["planner/setpoint"][0].reliability.name == "RELIABLE" and qos["planner/setpoint"][0].depth == 1
    with pytest.raises(FileExistsError):
        record(generate("dense", 3), rec)


def test_replay_reproduces_the_setpoints_at_10_hz_collision_free(bags):
    rec, rep, _, out = bags
    a, b = setpoints(rec), setpoints(rep)
    assert out["dropped_messages"] == 0 and len(b) == len(a) > 100
    np.testing.assert_allclose(b, a, atol=1e-9)  # the cores are deterministic given their inputs
    assert np.all(np.isfinite(b))
    np.testing.assert_allclose(np.diff(b[:, 0]), 0.1, atol=1e-6)  # one setpoint per 10 Hz tick
    # every replayed setpoint lies outside every recorded obstacle at that time (λ = 1)
    recorded = {round(t, 6): m for topic, t, m in read_bag(rec) if topic == OBSTACLES.name}
    for row in b:
        obs, stamp, _ = rc.msg_to_obstacles(recorded[round(row[0], 6)])
        if len(obs):
            assert gamma(row[1:4], obs, t=0.1).min() > 1.0


def test_a_replayed_tick_has_no_altitude_command_when_the_live_one_had_none(tmp_path):
    """The recorder can log DFAA's first command before a tick that had not heard it: the tick's status
    names none (a zero stamp), so the replayed tick plans without it, like the live one did."""
    scenario, cfg = generate("dense", 3), SimConfig()
    state = initial_state(scenario, cfg.envelope.cruise_speed)
    low = AltitudeCommand(0.01, target_altitude=cfg.envelope.min_altitude, active=True)
    writer = BagWriter(tmp_path / "live", (ODOM, ALTITUDE, STATUS))
    writer.write(ODOM, 0.0, rc.state_to_odometry(state, T))
    writer.write(ALTITUDE, 0.01, rc.altitude_to_msg(low, T))
    status = PlannerStatus(mode="track", feasible=True, fallback_active=False)
    writer.write(STATUS, 0.02, rc.status_to_msg(status, 0.02, T, (0.0, -math.inf, -math.inf)))
    writer.write(STATUS, 0.12, rc.status_to_msg(status, 0.12, T, (0.0, -math.inf, 0.01)))
    writer.close()
    scenario.save(tmp_path / "live" / "scenario.json")
    replay(tmp_path / "live", tmp_path / "replayed", cfg)

    expected = PlannerCore(make_planner("ifds_mpc", scenario, cfg), cfg.envelope, cfg.core_config())
    expected.on_state(state)
    rows = []
    for t, command in ((0.02, None), (0.12, low)):
        expected.on_altitude(command)
        sp = expected.tick(t).setpoint
        rows.append((t, *sp.position, *sp.velocity))
    np.testing.assert_allclose(setpoints(tmp_path / "replayed"), rows, atol=1e-12)
    assert rows[0][6] != rows[1][6]  # the command changes the vertical velocity: the case is not vacuous


@pytest.mark.parametrize("encoding, dtype, channels", [("mono8", np.uint8, 1), ("mono16", np.uint16, 1),
                                                         ("bgr8", np.uint8, 3), ("16UC4", np.uint16, 4),
                                                         ("32FC1", np.float32, 1), ("64FC2", np.float64, 2)])
def test_images_round_trip_through_cdr(encoding, dtype, channels):
    rng = np.random.default_rng(3)
    img = (rng.uniform(0, 200, (7, 5, channels))).astype(dtype)
    msg = cdr(ri.array_to_image(img, 4.5, T, encoding), "sensor_msgs/msg/Image")
    assert (msg.height, msg.width, msg.encoding, msg.step) == (7, 5, encoding, 5 * channels * img.itemsize)
    np.testing.assert_array_equal(ri.image_to_array(msg), img)


def test_big_endian_and_padded_rows_are_read_as_written():
    img = np.arange(12, dtype=np.uint16).reshape(3, 4) * 300
    rows = [np.concatenate((r.astype(">u2").view(np.uint8), np.zeros(6, np.uint8))) for r in img]  # 6 bytes pad
    msg = T("sensor_msgs/msg/Image")(height=3, width=4, encoding="mono16", is_bigendian=1, step=14,
                                     data=np.concatenate(rows))
    np.testing.assert_array_equal(ri.image_to_array(cdr(msg, "sensor_msgs/msg/Image"))[..., 0], img)
    msg.data = msg.data[:-10]
    with pytest.raises(ValueError):
        ri.image_to_array(msg)
    with pytest.raises(ValueError):
        ri.image_to_array(T("sensor_msgs/msg/Image")(height=1, width=1, encoding="yuv422", step=2,
                                                     data=np.zeros(2, np.uint8)))


def test_camera_info_round_trips_to_the_pinhole_with_binning():
    cam = Pinhole(200, 150, 166.7, 166.6, 99.5, 74.5, (-0.1, 0.01, 0.0, 0.0, 0.0))
    msg = cdr(ri.pinhole_to_camera_info(cam, 2.0, T), "sensor_msgs/msg/CameraInfo")
    assert msg.distortion_model == "plumb_bob" and msg.header.frame_id == ri.OPTICAL_FRAME
    assert ri.camera_info_to_pinhole(msg) == cam
    msg.binning_x = msg.binning_y = 2  # the published image is half the calibrated one
    half = ri.camera_info_to_pinhole(msg)
    assert (half.width, half.height, half.fx, half.cy) == (100, 75, pytest.approx(83.35), pytest.approx(37.25))
    msg.binning_x = msg.binning_y = 0
    msg.distortion_model = "equidistant"
    with pytest.raises(ValueError):
        ri.camera_info_to_pinhole(msg)
