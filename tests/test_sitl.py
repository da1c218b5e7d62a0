"""The real autopilots of ../shared/sitl (ArduPilot Copter SITL, PX4 SITL with its SIH quadrotor), flown by
``glintguard fly`` and the bridge: one short dense mission each, then the failsafes on the same vehicle.

Per autopilot, in this order (one SITL boot):
1. a 25 s dense mission (calm): no shadow entered, targets at ≥ 19 Hz with no gap over 100 ms, the
   engagement settings verified on the vehicle;
2. the whole pipeline gone (fly returned, nothing streams): PX4's offboard-loss failsafe holds (Hold,
   COM_OBL_RC_ACT = 5, never the default descent in Position mode), ArduPilot's GUIDED stops on its own;
3. the planner killed under a live bridge: the bridge holds within 0.5 s, then asks for the
   autopilot's own hold;
4. NaN and out-of-geofence setpoints: never sent;
5. the MAVLink link cut for 4 s and restored (a relay dropping every byte): the bridge reports the
   loss and holds; PX4's failsafe holds and clears itself when the stream returns, ArduPilot's
   GUIDED stops on its own; the bridge never asks for a mode;
6. a pilot taking over from another ground station: the bridge stops commanding at once.

Where the SITLs are not here, every test is skipped with the reason (users who bring their own SITL:
docs/bridge.md).
"""

import time

import numpy as np
import pytest

from glintguard_sim.flight.closed_loop import SimConfig
from glintguard_sim.live import sitl
from glintguard_sim.live.fly import MAX_TARGET_GAP_S, FlyConfig, fly
from glintguard_sim.live.sitl_campaign import Flight
from sim_bridge.safety import Geofence

from .sitl_harness import Commander, GroundStation, Proxy, entry_speed, finite, horizontal_drift

pytestmark = [pytest.mark.live, pytest.mark.sitl]
AVAILABLE = sitl.available()
HOLD = {"px4": "AUTO.LOITER", "ardupilot": "LOITER"}
COMMAND = {"px4": "OFFBOARD", "ardupilot": "GUIDED"}
GCS_URL = {"px4": "udpin:127.0.0.1:14550", "ardupilot": "tcp:127.0.0.1:5762"}
FENCE = Geofence(-400.0, 900.0, -400.0, 400.0, 0.0, 120.0, 12.0)


@pytest.fixture(scope="module", params=["ardupilot", "px4"])
def vehicle(request, tmp_path_factory):
    autopilot = request.param
    if AVAILABLE[autopilot]:
        pytest.skip(f"{autopilot} SITL not available here: {AVAILABLE[autopilot]}")
    scratch = tmp_path_factory.mktemp(autopilot)
    v = sitl.start_ardupilot(scratch / "sitl") if autopilot == "ardupilot" else sitl.start_px4(scratch / "sitl")
    gcs = GroundStation(GCS_URL[autopilot], autopilot)
    yield v, gcs, scratch
    gcs.close()
    v.stop()


def _engaged(v, url: str | None = None) -> Commander:
    c = Commander(url or v.url, v.autopilot, 40.0, geofence=FENCE)
    c.wait_for("commanding", 90.0, feed_speed=3.0)
    return c


def test_short_mission_against_the_real_autopilot(vehicle):
    v, gcs, scratch = vehicle
    summary = fly(Flight(v.autopilot, "calm", 1).mission(),
                  FlyConfig(v.url, v.autopilot, max_flight_s=25.0, engage_timeout_s=150.0), scratch / "fly",
                  SimConfig(vehicle="point_mass"), log=lambda _line: None)
    assert summary["bridge_phase"] == "commanding" and summary["flight_time_s"] >= 24.0, summary["reason"]
    assert not summary["collided"] and summary["min_obstacle_distance_m"] > 0.0
    assert summary["setpoint_rate_hz"] >= 19.0 and summary["max_setpoint_gap_s"] <= MAX_TARGET_GAP_S
    params = summary["vehicle_parameters"]
    if v.autopilot == "px4":
        assert params["COM_OBL_RC_ACT"] == 5.0  # read back from the vehicle after the set
    else:
        assert (params["WPNAV_SPEED"], params["WPNAV_ACCEL"], params["PSC_JERK_XY"]) == (1200.0, 500.0, 20.0)
    targets = np.loadtxt(scratch / "fly" / "targets.csv", delimiter=",", skiprows=1)
    assert finite(targets) and len(targets) > 400


def test_with_the_whole_pipeline_gone_the_autopilot_holds(vehicle):
    v, gcs, _ = vehicle
    c = _engaged(v)
    try:
        gcs.request_position()  # the ground station listens from here on (ArduPilot opens its port late)
        c.fly(3.0, 4.0)  # the bridge streams 4 m/s targets, then it and the planner are gone at once
    finally:
        c.close()
    gone = time.monotonic()
    # PX4 notices after COM_OF_LOSS_T (1 s) and holds; ArduPilot's GUIDED stops after GUID_TIMEOUT (set to 1 s)
    gcs.poll(7.0)
    travelled = horizontal_drift(gcs.history, gone)
    entry = entry_speed(gcs.history, gone, 0.5)
    since = time.monotonic()
    gcs.poll(3.0)
    z = [p[2] for t, _m, p in gcs.history if t >= since and p is not None]
    assert gcs.mode == ("AUTO.LOITER" if v.autopilot == "px4" else "GUIDED"), gcs.mode
    # at rest (PX4's Hold creeps back to its hold point at ~0.5 m/s)
    assert np.linalg.norm(gcs.velocity[:2]) < 1.0 and horizontal_drift(gcs.history, since) < 2.5
    assert np.ptp(z) < 1.0  # holding its altitude, not descending
    # on at the entry speed for the 1 s timeout and up to 0.5 s of detection, then braking at no less than
    # 2.5 m/s² (both set up to 3–5 m/s²), +2 m: 25 m from cruise speed; ArduPilot's default 3 s, 39 m
    assert travelled < entry * 1.5 + entry**2 / (2 * 2.5) + 2.0, (travelled, entry)


def test_planner_killed_the_bridge_holds_then_the_autopilot(vehicle):
    v, gcs, _ = vehicle
    c = _engaged(v)
    try:
        c.fly(4.0, 4.0)
        stopped = c.clock()
        hold_at = c.wait_for("hold_mode", 5.0) - stopped
        late = c.targets_since(stopped + 0.5 + 0.06)
        assert len(late) and np.all(late[:, 4:] == 0.0)  # zero velocity, no acceleration: a hold
        assert np.ptp(late[:, 1:4], axis=0).max() < 1e-6  # at one position
        assert 2.5 <= hold_at <= 3.6  # hold_mode_timeout_s after the last setpoint: the autopilot's hold
        deadline = time.monotonic() + 5.0
        while gcs.mode != HOLD[v.autopilot] and time.monotonic() < deadline:
            gcs.poll(0.2)
        assert gcs.mode == HOLD[v.autopilot]
    finally:
        c.close()


def test_nan_and_out_of_fence_setpoints_are_never_sent(vehicle):
    v, _, _ = vehicle
    c = _engaged(v)
    try:
        since = c.clock()
        assert not c.feed(0.0, [np.nan, 0.0, 100.0], [1.0, 0.0, 0.0])
        assert not c.feed(0.0, [0.0, 0.0, 100.0], [np.inf, 0.0, 0.0])
        pos = c.core.telemetry.position
        assert c.feed(0.0, [5000.0, pos[1], pos[2]], [0.0, 0.0, 0.0])  # clamped into the fence, not refused
        time.sleep(0.3)
        sent = c.targets_since(since)
        assert c.core.rejected == 2 and c.core.clamped >= 1
        assert finite(sent) and np.all(sent[:, 1] <= FENCE.x_max) and np.all(sent[:, 3] <= FENCE.max_altitude)
        c.feed(0.0)  # and back to a hold where it is (ArduPilot would fly on to its last target)
        time.sleep(0.3)
    finally:
        c.close()


def test_link_cut_and_restored(vehicle):
    v, gcs, _ = vehicle
    port = 5790 if v.autopilot == "ardupilot" else 14541
    proxy = Proxy("tcp", 5760, port) if v.autopilot == "ardupilot" else Proxy("udp", 14540, port)
    url = f"tcp:127.0.0.1:{port}" if v.autopilot == "ardupilot" else f"udpin:127.0.0.1:{port}"
    c = _engaged(v, url)
    try:
        c.fly(2.0, 3.0)
        proxy.cut = True
        cut_at = time.monotonic()
        while time.monotonic() - cut_at < 4.0:
            c.feed(3.0)  # the planner goes on; nothing reaches the vehicle
            gcs.poll(0.1)
        assert not c.core.link_ok and c.core.hold_position is not None  # reported, and holding, not blind
        modes_in_cut = gcs.modes_since(cut_at)
        proxy.cut = False
        restored = c.clock()
        c.fly(3.0, 3.0)
        gcs.poll(1.0)
        assert c.core.link_ok and c.core.phase.value == "commanding"
        assert c.core.mode_sequence[-1] == COMMAND[v.autopilot]
        if v.autopilot == "px4":
            # PX4 held (COM_OBL_RC_ACT = 5) while the stream was gone, and cleared its own failsafe when it came back
            assert "AUTO.LOITER" in modes_in_cut and gcs.mode == "OFFBOARD"
        else:  # GUIDED rode it out (GUID_TIMEOUT stopped the copter)
            assert modes_in_cut == {"GUIDED"} and gcs.mode == "GUIDED"
        assert len(c.targets_since(restored + 2.0)) >= 15  # the planner's targets flow again
    finally:
        c.close()
        proxy.close()


def test_a_pilot_taking_over_is_never_fought(vehicle):
    v, gcs, _ = vehicle
    c = _engaged(v)
    try:
        gcs.poll(1.5)  # the ground station on the link (PX4 adopts its first heartbeat's sender) before it acts
        c.fly(2.0, 3.0)
        asked = time.monotonic()
        gcs.set_mode(HOLD[v.autopilot])
        c.wait_for("released", 5.0, feed_speed=3.0)
        released = c.clock()
        c.fly(3.0, 3.0)  # the planner goes on asking
        assert len(c.targets_since(released + 0.1)) == 0
        gcs.poll(1.5)
        # still the pilot's mode, from when the ground station itself read it: nothing switched it back
        assert gcs.modes_since(gcs.read_mode_at(HOLD[v.autopilot], asked, 5.0)) == {HOLD[v.autopilot]}, c.lines
        assert any("pilot or failsafe" in line for line in c.lines)
    finally:
        c.close()
