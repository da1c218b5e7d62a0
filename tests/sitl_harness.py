"""What the real-autopilot tests need around a SITL: the bridge in its own loop, a second link acting as the
ground station (to watch the vehicle and to take it over), and a link that can be cut.

``Proxy`` relays one MAVLink link (TCP for ArduPilot, UDP for PX4) and drops every byte while ``cut``:
a real loss of the link in both directions, not a paused reader.
"""

from __future__ import annotations

import math
import select
import socket
import threading
import time

import numpy as np

from glintguard_common.state import Setpoint
from sim_bridge.bridge import BridgeConfig, Phase
from sim_bridge.frames import ned_to_enu
from sim_bridge.link import open_link, receive_all
from sim_bridge.modes import decode_mode, mode_request
from sim_bridge.runtime import BridgeLoop, BridgeNodeConfig, BridgeRuntime


class Proxy:
    """Relay ``listen_port`` (loopback) ⇄ the vehicle's link; ``cut`` drops everything both ways."""

    def __init__(self, kind: str, vehicle_port: int, listen_port: int) -> None:
        self.kind, self.vehicle_port, self.listen_port = kind, vehicle_port, listen_port
        self.cut = False
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._tcp if kind == "tcp" else self._udp, daemon=True)
        self._ready = threading.Event()
        self._thread.start()
        self._ready.wait(5.0)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=3.0)

    def _pump(self, pairs: dict) -> None:
        """Move data between the sockets of ``pairs`` (socket → (send function)) until stopped."""
        while not self._stop.is_set():
            ready, _, _ = select.select(list(pairs), [], [], 0.05)
            for sock in ready:
                try:
                    data, addr = sock.recvfrom(65536)
                except OSError:
                    return
                if data and not self.cut:
                    pairs[sock](data, addr)

    def _tcp(self) -> None:
        server = socket.create_server(("127.0.0.1", self.listen_port))
        self._ready.set()
        client, _ = server.accept()
        vehicle = socket.create_connection(("127.0.0.1", self.vehicle_port))
        self._pump({client: lambda d, _a: vehicle.sendall(d), vehicle: lambda d, _a: client.sendall(d)})
        for s in (client, vehicle, server):
            s.close()

    def _udp(self) -> None:
        # the vehicle sends to vehicle_port (we bind it); our bridge listens on listen_port
        from_vehicle = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        from_vehicle.bind(("127.0.0.1", self.vehicle_port))
        to_bridge = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        to_bridge.bind(("127.0.0.1", 0))
        vehicle_addr: list = []
        self._ready.set()

        def up(data, addr):
            if not vehicle_addr:
                vehicle_addr.append(addr)
            to_bridge.sendto(data, ("127.0.0.1", self.listen_port))

        def down(data, _addr):
            if vehicle_addr:
                from_vehicle.sendto(data, vehicle_addr[0])

        self._pump({from_vehicle: up, to_bridge: down})
        from_vehicle.close()
        to_bridge.close()


class GroundStation:
    """A second MAVLink link acting as a ground station (ArduPilot tcp 5762, PX4's GCS link on udp 14550).

    Like a real GCS it reads the link all the time, in its own thread, and sends a heartbeat every second
    (PX4 adopts its first sender as the GCS). A reader that paused would let the kernel's socket buffer
    fill (PX4 streams ~400 messages/s on this link) and drop the newest messages, so a later read would
    report a mode that is seconds old. ``history`` holds (arrival time, mode, position) per message.
    """

    def __init__(self, url: str, autopilot: str) -> None:
        self.url, self.autopilot = url, autopilot
        self.mode, self.position, self.velocity = "UNKNOWN", None, np.zeros(3)
        self.history: list[tuple[float, str, np.ndarray | None]] = []
        self.notes: list[tuple[float, str]] = []  # the vehicle's acks and status texts, as received
        self._conn = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def _start(self) -> None:
        """Connect on first use (ArduPilot opens 5762 late in its boot), then listen in the background."""
        if self._thread is None:
            self._conn = open_link(self.url, 255, 190)  # MAV_COMP_ID_MISSIONPLANNER, as a GCS
            self._thread = threading.Thread(target=self._listen, daemon=True)
            self._thread.start()

    def _listen(self) -> None:
        next_heartbeat = 0.0
        while not self._stop.is_set():
            with self._lock:
                now = time.monotonic()
                if now >= next_heartbeat:
                    self._conn.mav.heartbeat_send(6, 8, 0, 0, 4)  # MAV_TYPE_GCS
                    next_heartbeat = now + 1.0
                for msg in receive_all(self._conn):
                    self._read(msg)
            time.sleep(0.01)

    def _read(self, msg) -> None:
        if msg.get_srcSystem() != 1 or msg.get_srcComponent() != 1:
            return
        if msg.get_type() == "HEARTBEAT":
            self.mode = decode_mode(self.autopilot, msg.custom_mode)
        elif msg.get_type() in ("COMMAND_ACK", "STATUSTEXT"):
            self.notes.append((time.monotonic(), str(msg)))
        elif msg.get_type() == "LOCAL_POSITION_NED":
            self.position = ned_to_enu(np.array([msg.x, msg.y, msg.z]))
            self.velocity = ned_to_enu(np.array([msg.vx, msg.vy, msg.vz]))
        self.history.append((time.monotonic(), self.mode, self.position))

    def poll(self, seconds: float = 0.0) -> None:
        """Let the link be read for ``seconds`` (it is read all the time once started)."""
        self._start()
        time.sleep(seconds)

    def read_mode_at(self, mode: str, since: float, timeout_s: float) -> float:
        """The monotonic time at which this link first read ``mode`` after ``since``, waiting up to
        ``timeout_s``. This link lags behind the bridge's own: what it read before then is older news."""
        self._start()
        end = time.monotonic() + timeout_s
        while True:
            with self._lock:
                seen = next((when for when, m, _ in self.history if when > since and m == mode), None)
            if seen is not None or time.monotonic() > end:
                break
            time.sleep(0.05)
        assert seen is not None, f"the ground station did not read {mode} within {timeout_s} s"
        return seen

    def modes_since(self, t: float) -> set[str]:
        """The modes of the heartbeats read after monotonic time ``t``."""
        with self._lock:
            return {mode for when, mode, _ in self.history if when > t}

    def _send(self, send) -> None:
        self._start()
        with self._lock:
            send(self._conn.mav)

    def request_position(self) -> None:
        self._send(lambda mav: mav.command_long_send(1, 1, 511, 0, 32, 1e6 / 10, 0, 0, 0, 0, 0))

    def set_mode(self, mode: str) -> None:
        req = mode_request(self.autopilot, mode)
        self._send(lambda mav: mav.command_long_send(1, 1, 176, 0, req.param1, req.param2, req.param3, 0, 0, 0, 0))

    def close(self) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join(timeout=3.0)
            self._conn.close()


class Commander:
    """The bridge in its own loop, fed by a stand-in planner: ``speed`` m/s east from where the vehicle is."""

    def __init__(self, url: str, autopilot: str, altitude: float, **bridge) -> None:
        cfg = BridgeConfig(autopilot=autopilot, allow_arming=True, takeoff_altitude_m=altitude, **bridge)
        self.lines: list[str] = []
        self.runtime = BridgeRuntime(BridgeNodeConfig(url, bridge=cfg), log=self.lines.append)
        self.t0 = time.monotonic()
        self.loop = BridgeLoop(self.runtime, self.clock)
        self.core = self.runtime.core
        self.core.sent_log = []
        self.loop.start()

    def clock(self) -> float:
        return time.monotonic() - self.t0

    def wait_for(self, phase: str, limit_s: float, feed_speed: float | None = None) -> float:
        end = time.monotonic() + limit_s
        while time.monotonic() < end:
            with self.loop.lock:
                if self.core.phase.value == phase:
                    return self.clock()
                if self.core.phase in (Phase.FAILED,) and phase != "failed":
                    raise AssertionError(f"bridge failed: {self.core.reason}")
            if feed_speed is not None:
                self.feed(feed_speed)
            time.sleep(0.1)
        raise AssertionError(f"no {phase} within {limit_s} s: {self.lines[-8:]}")

    def feed(self, speed: float, position=None, velocity=None) -> bool:
        """One planner setpoint (raw numbers if given, e.g. NaN); False if the bridge rejected it."""
        with self.loop.lock:
            now = self.clock()
            tel = self.core.telemetry
            if tel is None or tel.position is None or self.core.phase != Phase.COMMANDING:
                return False
            if position is None:
                v = np.array([speed, 0.0, 0.0])
                return self.core.set_setpoint(Setpoint(now, tel.position + v * 0.1, v, 0.0), now)
            return self.core.set_setpoint(None, now, position, velocity, 0.0)

    def fly(self, seconds: float, speed: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.feed(speed)
            time.sleep(0.1)

    def targets_since(self, t: float) -> np.ndarray:
        with self.loop.lock:
            rows = [r for r in self.core.sent_log if r[0] >= t]
        return np.array(rows).reshape(-1, 10)

    def close(self) -> None:
        self.loop.stop()
        self.runtime.close()


def finite(rows: np.ndarray) -> bool:
    return bool(np.all(np.isfinite(rows)))


def horizontal_drift(history: list, since: float) -> float:
    pts = np.array([p[:2] for t, _m, p in history if t >= since and p is not None])
    return float(np.max(np.linalg.norm(pts - pts[0], axis=1))) if len(pts) > 1 else math.nan


def entry_speed(history: list, since: float, window_s: float) -> float:
    """The mean horizontal speed [m/s] over the first ``window_s`` of ``history`` after ``since``."""
    pts = [(t, p[:2]) for t, _m, p in history if since <= t <= since + window_s and p is not None]
    if len(pts) < 2 or pts[-1][0] <= pts[0][0]:
        return math.nan
    return float(np.linalg.norm(pts[-1][1] - pts[0][1]) / (pts[-1][0] - pts[0][0]))
