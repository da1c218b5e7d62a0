"""ENU ↔ NED against known cases and round trips; mode encodings against the autopilots' documented values."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from sim_bridge.frames import (
    enu_to_ned,
    ned_to_enu,
    quat_enu_flu_to_ned_frd,
    quat_ned_frd_to_enu_flu,
    yaw_enu_to_ned,
    yaw_ned_to_enu,
)
from sim_bridge.modes import decode_mode, encode_mode, is_armed, mode_request

finite = st.floats(-1e4, 1e4, allow_nan=False)


@pytest.mark.parametrize("enu, ned", [([0, 1, 0], [1, 0, 0]),  # north
                                      ([1, 0, 0], [0, 1, 0]),  # east
                                      ([0, 0, 1], [0, 0, -1]),  # up
                                      ([3, -2, 50], [-2, 3, -50])])
def test_vectors_against_known_cases(enu, ned):
    np.testing.assert_array_equal(enu_to_ned(np.array(enu, float)), ned)
    np.testing.assert_array_equal(ned_to_enu(np.array(ned, float)), enu)


@pytest.mark.parametrize("yaw_enu, yaw_ned", [(0.0, np.pi / 2),  # facing east
                                              (np.pi / 2, 0.0),  # facing north
                                              (np.pi, -np.pi / 2),  # west
                                              (-np.pi / 2, np.pi)])  # south
def test_yaw_against_known_cases(yaw_enu, yaw_ned):
    assert np.cos(yaw_enu_to_ned(yaw_enu) - yaw_ned) == pytest.approx(1.0)
    assert np.cos(yaw_ned_to_enu(yaw_ned) - yaw_enu) == pytest.approx(1.0)


@given(st.lists(finite, min_size=3, max_size=3), st.floats(-10, 10))
def test_round_trips(v, yaw):
    v = np.array(v)
    np.testing.assert_array_equal(ned_to_enu(enu_to_ned(v)), v)
    assert np.cos(yaw_ned_to_enu(yaw_enu_to_ned(yaw)) - yaw) == pytest.approx(1.0)


@given(st.floats(-np.pi, np.pi), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0))
def test_attitude_matches_yaw_and_round_trips(yaw, pitch, roll):
    # a level vehicle with ENU yaw ψ has NED yaw π/2 − ψ, as MAVROS converts it
    q_ned = quat_enu_flu_to_ned_frd(Rotation.from_euler("z", yaw).as_quat())
    assert np.cos(Rotation.from_quat(q_ned).as_euler("ZYX")[0] - (np.pi / 2 - yaw)) == pytest.approx(1.0)
    q = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_quat()
    back = quat_ned_frd_to_enu_flu(quat_enu_flu_to_ned_frd(q))
    assert abs(np.dot(back, q)) == pytest.approx(1.0)  # q and −q are one attitude
    # the nose (FLU +x) points the same way in both conventions
    nose_enu = Rotation.from_quat(q).apply([1.0, 0.0, 0.0])
    nose_ned = Rotation.from_quat(quat_enu_flu_to_ned_frd(q)).apply([1.0, 0.0, 0.0])
    np.testing.assert_allclose(enu_to_ned(nose_enu), nose_ned, atol=1e-9)


@pytest.mark.parametrize("autopilot, mode, custom_mode", [
    ("px4", "OFFBOARD", 6 << 16),  # 393216 (px4_custom_mode.h: main mode in byte 2)
    ("px4", "POSCTL", 3 << 16),
    ("px4", "AUTO.LOITER", (4 << 16) | (3 << 24)),  # 50593792
    ("px4", "AUTO.MISSION", (4 << 16) | (4 << 24)),
    ("ardupilot", "GUIDED", 4),  # ArduCopter mode numbers
    ("ardupilot", "LOITER", 5),
    ("ardupilot", "STABILIZE", 0),
    ("ardupilot", "RTL", 6),
])
def test_modes_against_documented_encodings(autopilot, mode, custom_mode):
    assert encode_mode(autopilot, mode) == custom_mode
    assert decode_mode(autopilot, custom_mode) == mode


def test_mode_requests_and_armed_flag():
    r = mode_request("px4", "OFFBOARD")
    assert (r.param1, r.param2, r.param3) == (1.0, 6.0, 0.0)
    r = mode_request("px4", "AUTO.LOITER")
    assert (r.param1, r.param2, r.param3) == (1.0, 4.0, 3.0)
    assert mode_request("ardupilot", "GUIDED").param2 == 4.0
    assert decode_mode("ardupilot", 99).startswith("UNKNOWN") and decode_mode("px4", 42 << 16).startswith("UNKNOWN")
    with pytest.raises(ValueError):
        mode_request("px4", "GUIDED")
    with pytest.raises(ValueError):
        decode_mode("inav", 0)
    assert is_armed(128 | 1) and not is_armed(1)


@pytest.mark.parametrize("phase,link_ok,reason,ok,message", [
    ("commanding", True, "", True, "commanding"),
    ("commanding", False, "no heartbeat for 2.0 s", False, "no heartbeat for 2.0 s"),  # the link lost
    ("failed", True, "PreArm: GPS", False, "PreArm: GPS"),
    ("released", True, "", False, "released"),  # a pilot or a failsafe took the vehicle
])
def test_the_diagnosis_warns_on_a_lost_link_a_failure_and_a_release(phase, link_ok, reason, ok, message):
    from sim_bridge.bridge_config import BridgeStatus
    from sim_bridge.runtime import diagnose

    d = diagnose(BridgeStatus(phase, "px4", "OFFBOARD", True, link_ok, 0.25, False, reason, 3, 1, 100))
    assert (d.ok, d.message) == (ok, message)
    assert d.values["setpoint_age_s"] == "0.25" and d.values["rejected_setpoints"] == "3"
    assert all(isinstance(v, str) for v in d.values.values())  # diagnostic_msgs/KeyValue holds strings
