"""Bridge speed (issue targets): setpoint in → MAVLink bytes out ≤ 2 ms median; 50 Hz for 60 s with no gap > 50 ms."""

import subprocess
import sys
import time

import numpy as np

from glintguard_common.state import Setpoint
from sim_bridge.bridge import BridgeConfig, BridgeCore
from sim_bridge.link import open_link, receive_all
from sim_bridge.loopback import Pair
from sim_bridge.vehicle_sim import VehicleConfig


def test_setpoint_to_mavlink_bytes(benchmark, target):
    pair = Pair("px4", BridgeConfig(allow_arming=True, takeoff_altitude_m=20.0), VehicleConfig(boot_s=2.0), [])
    while pair.bridge.phase.value != "commanding":
        pair.run(0.1)
    bridge, clock = pair.bridge, [pair.t]

    def one() -> int:
        clock[0] += 1.0 / bridge.config.stream_hz  # a target is due on every call
        before = len(pair.up.buffer)
        bridge.set_setpoint(Setpoint(clock[0], [10.0, 20.0, 100.0], [10.0, 0.0, 0.0], 0.3), clock[0])
        bridge.step(clock[0])
        return len(pair.up.buffer) - before

    assert benchmark(one) > 0  # bytes went out on every call
    target(2e-3)


def test_sustained_50_hz_streaming_for_60_s(benchmark, tmp_path):
    """Over UDP loopback to the vehicle simulator in its own process; gaps measured where the targets arrive."""
    port = 14600 + int(time.time()) % 200
    log = tmp_path / "targets.csv"
    vehicle = subprocess.Popen([sys.executable, "-m", "glintguard_sim.cli", "vehicle-sim", "--listen",
                                f"udpin:127.0.0.1:{port}", "--autopilot", "px4", "--boot-s", "2", "--duration", "120",
                                "--target-log", str(log)], stdout=subprocess.DEVNULL)

    def run() -> float:
        conn = open_link(f"udpout:127.0.0.1:{port}", 1, 191)
        bridge = BridgeCore(conn.mav, BridgeConfig(allow_arming=True, takeoff_altitude_m=10.0, stream_hz=50.0),
                            log=lambda _s: None)
        t0 = time.monotonic()
        start = None
        while True:
            now = time.monotonic() - t0
            for msg in receive_all(conn):
                bridge.handle(msg, now)
            if bridge.phase.value == "commanding":
                start = start if start is not None else now
                if now - start > 60.0:
                    break
                bridge.set_setpoint(Setpoint(now, [now, 0.0, 10.0], [1.0, 0.0, 0.0], 0.0), now)
            bridge.step(now)
            time.sleep(0.001)
        conn.close()
        return start

    start = benchmark.pedantic(run, rounds=1, iterations=1)
    vehicle.terminate()
    vehicle.wait(10)
    rows = np.genfromtxt(log, delimiter=",", names=True, dtype=None, encoding=None)
    t = np.array([r["t"] for r in rows if r["mode"] == "OFFBOARD"])
    t = t[t > start + 1.0]  # the commanding phase
    gaps = np.diff(t)
    print(f"\n50 Hz stream: {len(t)} targets in {t[-1] - t[0]:.1f} s, max gap {gaps.max() * 1e3:.1f} ms, "
          f"p99 {np.percentile(gaps, 99) * 1e3:.1f} ms")
    assert t[-1] - t[0] > 55.0 and gaps.max() <= 0.050
