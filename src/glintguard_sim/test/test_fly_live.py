"""``glintguard fly`` against ``glintguard vehicle-sim`` in their own processes, over UDP loopback.

Both autopilot flavours fly the dense scenario of seed 3 at once (wall clock,
about 95 s). At the goal the planner stops on purpose: the bridge must hold by
itself within its 0.5 s setpoint timeout, then hand over to the autopilot's hold.
"""

import csv
import json
import socket
import subprocess
import sys

import numpy as np
import pytest

from glintguard_sim.live.fly import MAX_TARGET_GAP_S

FLAVOURS = ("px4", "ardupilot")
pytestmark = pytest.mark.live


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    cli = [sys.executable, "-m", "glintguard_sim.cli"]
    runs = {}
    for flavour in FLAVOURS:
        out = tmp_path_factory.mktemp(flavour)
        port = _free_udp_port()
        vehicle = subprocess.Popen(cli + ["vehicle-sim", "--listen", f"udpin:127.0.0.1:{port}", "--autopilot", flavour,
                                          "--boot-s", "3", "--duration", "400", "--target-log",
                                          str(out / "targets.csv")], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        fly = subprocess.Popen(cli + ["fly", "--connect", f"udpout:127.0.0.1:{port}", "--autopilot", flavour,
                                      "--scenario", "dense", "--seed", "3", "--out", str(out / "fly")],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        runs[flavour] = (out, vehicle, fly)
    results = {}
    for flavour, (out, vehicle, fly) in runs.items():
        log = fly.communicate(timeout=400)[0].decode()
        vehicle.terminate()
        vehicle.communicate(timeout=20)
        summary = json.loads((out / "fly" / "summary.json").read_text())
        with (out / "targets.csv").open() as fh:
            targets = list(csv.DictReader(fh))
        results[flavour] = (summary, targets, log)
    return results


@pytest.mark.parametrize("flavour", FLAVOURS)
def test_reaches_the_goal_without_collision(flights, flavour):
    summary, _, log = flights[flavour]
    assert summary["success"] and summary["reached_goal"] and not summary["collided"], log[-2000:]
    assert summary["autopilot"] == flavour


@pytest.mark.parametrize("flavour", FLAVOURS)
def test_setpoints_stream_at_20_hz_without_gaps(flights, flavour):
    summary, _, _ = flights[flavour]
    assert summary["setpoint_rate_hz"] >= 19.0  # the bridge streams at 20 Hz in its own thread
    assert summary["max_setpoint_gap_s"] <= MAX_TARGET_GAP_S


@pytest.mark.parametrize("flavour, sequence", [("px4", ["AUTO.LOITER", "OFFBOARD", "AUTO.LOITER"]),
                                               ("ardupilot", ["STABILIZE", "GUIDED", "LOITER"])])
def test_mode_and_arming_sequence(flights, flavour, sequence):
    summary, targets, log = flights[flavour]
    assert summary["mode_sequence"] == sequence
    phases = [line.split(" -> ")[1].split(":")[0] for line in log.splitlines() if line.startswith("bridge: ")]
    expected = ["wait_position", "params", "prestream", "set_mode", "arm", "takeoff", "commanding", "hold_mode"]
    assert phases == [p for p in expected if flavour == "px4" or p != "prestream"]
    if flavour == "px4":  # > 1 s of setpoints before the vehicle entered OFFBOARD
        t = np.array([float(r["t"]) for r in targets])
        first_offboard = t[[r["mode"] == "OFFBOARD" for r in targets]][0]
        assert first_offboard - t[0] >= 1.0


@pytest.mark.parametrize("flavour", FLAVOURS)
def test_the_bridge_holds_when_the_planner_stops(flights, flavour):
    summary, targets, _ = flights[flavour]
    assert summary["hold_after_planner_stop_s"] is not None
    assert summary["hold_after_planner_stop_s"] <= 0.5 + 0.1
    v = np.array([[float(r[k]) for k in ("vx_ned", "vy_ned", "vz_ned")] for r in targets])
    t = np.array([float(r["t"]) for r in targets])
    p = np.array([[float(r[k]) for k in ("x_ned", "y_ned", "z_ned")] for r in targets])
    moving = np.flatnonzero(np.linalg.norm(v, axis=1) > 0)
    last = moving[-1]
    assert last < len(t) - 1 and np.all(v[last + 1:] == 0.0)  # hold targets (zero velocity) to the end
    assert np.all(np.ptp(p[last + 1:], axis=0) < 1e-6)  # all at one position
    # the planner's last setpoint first went out where the run of its velocity ending at `last` began (its position
    # moves on); the same rounded velocity may also have been sent earlier in the flight, so only that run counts
    changed = np.flatnonzero(np.any(v[1:last + 1] != v[:last], axis=1))
    first_of_last = changed[-1] + 1 if changed.size else 0
    assert t[last + 1] - t[first_of_last] <= 0.5 + 0.1
