"""The bridge state machine against the vehicle simulator, message by message, on a simulated clock."""

import math

import numpy as np
import pytest

from glintguard_common.state import Setpoint
from sim_bridge.bridge import BridgeConfig
from sim_bridge.commands import CMD_ARM, CMD_SET_MODE
from sim_bridge.link import mavlink, read_key, setup_signing

from .conftest import planner_feed


def _phases(log):
    return [line.split(": ")[1].split(" -> ")[1] for line in log if line.startswith("bridge: ")]


def _commands(pair, command):
    return [t for t, m in pair.sent if m.get_type() == "COMMAND_LONG" and m.command == command]


def test_px4_prestreams_then_offboard_then_arms_and_takes_off(make_pair):
    pair = make_pair("px4")
    pair.run_until("commanding", each=planner_feed)
    assert _phases(pair.log) == ["wait_position", "params", "prestream", "set_mode", "arm", "takeoff",
                                 "commanding"]
    first_target = pair.targets()[0][0]
    assert _commands(pair, CMD_SET_MODE)[0] - first_target >= 1.0  # > 1 s of setpoints before OFFBOARD
    assert pair.vehicle.mode == "OFFBOARD" and pair.vehicle.armed
    assert -pair.vehicle.pos[2] >= 18.0
    pair.run(3.0, each=planner_feed)
    gaps = np.diff([t for t, _ in pair.targets(since=pair.t - 3.0)])
    assert gaps.max() <= 0.06  # streamed at 20 Hz while commanding
    assert pair.vehicle.vel[1] > 5.0 and abs(pair.vehicle.vel[0]) < 1.0  # 10 m/s east = NED +y


def test_ardupilot_waits_for_readiness_and_reasserts_guided_after_boot(make_pair):
    # position at 2 s, prearm checks pass at 8 s, when ArduPilot re-applies its initial mode
    pair = make_pair("ardupilot", vehicle=dict(position_s=2.0, boot_s=8.0))
    pair.run_until("commanding", each=planner_feed)
    arms = _commands(pair, CMD_ARM)
    assert len(arms) >= 3 and all(t < 8.0 for t in arms[:-1])  # refused while booting, retried
    backoff = np.diff(arms[:3])
    assert backoff[1] > backoff[0] * 1.5  # exponential backoff
    assert any("PreArm" in line for line in pair.log)  # the vehicle's reason is relayed
    assert "set_mode" in _phases(pair.log)[3:]  # went back to set_mode when STABILIZE came back
    assert pair.bridge.mode_sequence[:4] == ["STABILIZE", "GUIDED", "STABILIZE", "GUIDED"]
    assert pair.vehicle.takeoff_alt == pytest.approx(20.0)


def test_stale_setpoints_hold_then_ask_the_autopilot_to_hold(make_pair):
    pair = make_pair("ardupilot")
    pair.run_until("commanding", each=planner_feed)
    pair.run(2.0, each=planner_feed)
    stop = pair.t
    pair.run(1.0)  # the planner is gone
    late = [m for t, m in pair.targets(since=stop + 0.5 + 0.06)]
    assert late and all(abs(m.vx) + abs(m.vy) + abs(m.vz) == 0.0 for m in late)  # hold: zero velocity
    assert len({(round(m.x, 3), round(m.y, 3)) for m in late}) == 1  # at one fixed position
    pair.run(3.0)
    assert pair.bridge.phase.value == "hold_mode" and pair.vehicle.mode == "LOITER"
    n = len(pair.targets())
    pair.run(1.0)
    assert len(pair.targets()) == n  # no more targets once the autopilot holds


@pytest.mark.parametrize("flavour, pilot_mode", [("px4", "POSCTL"), ("ardupilot", "LOITER")])
def test_pilot_takes_over_and_the_bridge_stops(make_pair, flavour, pilot_mode):
    pair = make_pair(flavour)
    pair.run_until("commanding", each=planner_feed)
    pair.vehicle._set_mode(pilot_mode, pair.t)  # the pilot's switch (as a GCS command would do)
    pair.run(2.0, each=planner_feed)
    assert pair.bridge.phase.value == "released"
    n = len(pair.targets())
    pair.run(2.0, each=planner_feed)
    assert len(pair.targets()) == n and pair.vehicle.mode == pilot_mode  # never fights the pilot


def test_link_drop_is_reported_and_recovers(make_pair):
    pair = make_pair("px4")
    pair.run_until("commanding", each=planner_feed)
    pair.down.cut = True  # vehicle → bridge lost
    pair.run(3.5, each=planner_feed)
    assert not pair.bridge.link_ok and "link lost" in pair.bridge.reason
    pair.down.cut = False
    pair.run(1.5, each=planner_feed)
    assert pair.bridge.link_ok


@pytest.mark.parametrize("behaviour", ["refuses", "silent"])
def test_vehicle_that_refuses_or_never_acks_makes_a_clear_failure(make_pair, behaviour):
    pair = make_pair("px4", bridge=dict(ready_timeout_s=15.0))
    handle = pair.vehicle.handle
    if behaviour == "refuses":
        pair.vehicle._command = lambda msg, now: 4 if msg.command == CMD_SET_MODE else 0
    else:  # commands vanish: no COMMAND_ACK, no effect
        pair.vehicle.handle = lambda msg, now: None if msg.get_type() == "COMMAND_LONG" else handle(msg, now)
    pair.run(20.0)
    assert pair.bridge.phase.value == "failed" and "gave up" in pair.bridge.reason
    tries = np.diff(_commands(pair, CMD_SET_MODE))
    assert tries.max() <= 4.0 + 0.1 and tries[0] < tries[2]  # exponential backoff, capped


def test_signing_key_files(tmp_path):
    (tmp_path / "hex").write_text(KEY.hex() + "\n")
    (tmp_path / "raw").write_bytes(KEY)
    (tmp_path / "bad").write_text("not a key")
    assert read_key(tmp_path / "hex") == KEY and read_key(tmp_path / "raw") == KEY
    with pytest.raises(ValueError, match="64 hex digits"):
        read_key(tmp_path / "bad")


def test_broken_position_estimates_are_not_positions(make_pair):
    pair = make_pair("px4")
    pair.run(4.0)
    before = pair.bridge.telemetry.position.copy()
    pair.vehicle_mav.local_position_ned_send(0, float("nan"), 0.0, -10.0, 0.0, 0.0, 0.0)
    (msg,) = pair.down.drain(pair.bridge_mav)
    pair.bridge.handle(msg, pair.t)
    np.testing.assert_array_equal(pair.bridge.telemetry.position, before)
    assert np.all(np.isfinite(pair.bridge.telemetry.position))


def test_nan_and_out_of_fence_setpoints(make_pair):
    pair = make_pair("px4", bridge=dict(geofence=__import__("sim_bridge.safety", fromlist=["Geofence"]).Geofence(
        -50, 50, -50, 50, 0, 120, 12)))
    pair.run_until("commanding", each=planner_feed)
    assert not pair.bridge.set_setpoint(None, pair.t, [np.nan, 0, 50], [0, 0, 0])
    assert not pair.bridge.set_setpoint(None, pair.t, [0, 0, 50], [0, math.inf, 0])
    assert pair.bridge.rejected == 2
    assert pair.bridge.set_setpoint(Setpoint(pair.t, [500.0, 0, 200.0], [40.0, 0, 0], 0.0), pair.t)
    pair.run(0.2)
    m = pair.targets(since=pair.t - 0.1)[-1][1]
    assert (m.y, -m.z) == pytest.approx((50.0, 120.0)) and math.hypot(m.vx, m.vy) == pytest.approx(12.0)
    assert all(np.isfinite([m.x, m.y, m.z, m.vx, m.vy, m.vz, m.yaw]).all() for _, m in pair.targets())


def test_foreign_and_malformed_traffic_is_ignored(make_pair):
    pair = make_pair("px4")
    gcs = mavlink.MAVLink(pair.down, srcSystem=255, srcComponent=190)
    other = mavlink.MAVLink(pair.down, srcSystem=7, srcComponent=1)
    gcs.heartbeat_send(6, 8, 0, 0, 4)  # a ground station first: not a vehicle
    pair.down.write(bytes(np.random.default_rng(0).integers(0, 256, 500, dtype=np.uint8)))  # line noise
    pair.run(1.2)
    assert pair.bridge.target == (1, 1)
    other.heartbeat_send(2, 3, 0, 5, 4)  # a second vehicle (ArduPilot in GUIDED) is ignored
    other.local_position_ned_send(0, 999.0, 999.0, -50.0, 0, 0, 0)
    pair.run(3.0)
    assert pair.bridge.autopilot == "px4" and np.linalg.norm(pair.bridge.telemetry.position) < 1.0


def test_wrong_autopilot_is_refused(make_pair):
    pair = make_pair("ardupilot", bridge=dict(autopilot="px4"))
    pair.run(2.0)
    assert pair.bridge.phase.value == "failed" and "expected px4" in pair.bridge.reason


KEY = bytes(range(32))


@pytest.mark.parametrize("vehicle_key, allow_unsigned, engages", [
    (KEY, False, True),  # both signed with the same key
    (bytes(32), False, False),  # wrong key: every vehicle message rejected
    (None, False, False),  # unsigned vehicle, unsigned rejected
    (None, True, True),  # unsigned vehicle, unsigned allowed
])
def test_signing(make_pair, vehicle_key, allow_unsigned, engages):
    pair = make_pair("px4")
    setup_signing(pair.bridge_mav, KEY, allow_unsigned=allow_unsigned)
    if vehicle_key is not None:
        setup_signing(pair.vehicle_mav, vehicle_key, allow_unsigned=False)
    pair.run(4.0)
    assert (pair.bridge.target is not None) == engages
    if vehicle_key == KEY:
        assert pair.vehicle_mav.signing.goodsig_count > 0 and pair.bridge_mav.signing.goodsig_count > 0


def test_config_rejects_unsafe_values():
    with pytest.raises(ValueError):
        BridgeConfig(stream_hz=1.0)
    with pytest.raises(ValueError):
        BridgeConfig(setpoint_timeout_s=5.0, hold_mode_timeout_s=3.0)
    with pytest.raises(ValueError):
        BridgeConfig(autopilot="inav")
