"""The bridge on a live link: a pymavlink connection and the bridge core, polled by one caller.

Used by the ROS node and by ``glintguard fly``, each through ``BridgeLoop``: a thread of its own,
so that planning never delays the target stream; the core itself never touches a socket.
"""

from __future__ import annotations

import gc
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from sim_bridge.anchor import MissionAnchor
from sim_bridge.bridge import BridgeConfig, BridgeCore, BridgeStatus
from sim_bridge.link import open_link, receive_all


@dataclass(frozen=True)
class BridgeNodeConfig:
    """The bridge node's parameters (glintguard_bringup/config/sim_bridge.yaml)."""

    connection_url: str = "udpin:0.0.0.0:14540"  # pymavlink connection string
    baud: int = 57600  # serial links only
    system_id: int = 1  # ours: the vehicle's system, as a companion computer
    component_id: int = 191  # MAV_COMP_ID_ONBOARD_COMPUTER
    key_file: str = ""  # MAVLink 2 signing key (64 hex digits); "" = no signing
    allow_unsigned: bool = False
    loop_hz: float = 40.0  # how often the link is read and the core stepped: twice the telemetry and stream rates
    map_origin: tuple[float, float] = (0.0, 0.0)  # map position of the vehicle's home (map = local + origin)
    mission_file: str = ""  # a geographic mission (with a ``site``) is placed by the autopilot's GPS origin instead
    max_mission_distance_m: float = 1000.0  # ... and refused when the vehicle is farther than this from its start
    camera_tilt_rad: float = 0.0  # the camera's mount on /tf_static, pitched forward from nadir (the segmenter's)
    bridge: BridgeConfig = field(default_factory=BridgeConfig)

    def __post_init__(self) -> None:
        if not (1 <= self.system_id <= 255 and 1 <= self.component_id <= 255):
            raise ValueError("system_id and component_id must be in 1..255")
        if self.loop_hz < self.bridge.stream_hz:
            raise ValueError("loop_hz must be at least the bridge's stream_hz")
        if not 0.0 <= self.camera_tilt_rad < math.pi / 2:
            raise ValueError(f"camera_tilt_rad must lie in [0, π/2), got {self.camera_tilt_rad}")
        if len(self.map_origin) != 2 or not all(math.isfinite(v) for v in self.map_origin):
            raise ValueError(f"map_origin must be two finite numbers (x, y), got {self.map_origin}")


@dataclass(frozen=True)
class Diagnosis:
    """The bridge's health as /diagnostics reports it."""

    ok: bool  # OK, else WARN
    message: str
    values: dict[str, str]


def diagnose(s: BridgeStatus) -> Diagnosis:
    """OK while the link is up and the engagement has neither failed nor been released (a pilot or a
    failsafe took the vehicle); the message is the reason, or the phase."""
    values = {"phase": s.phase, "autopilot": s.autopilot, "mode": s.mode, "armed": s.armed, "link_ok": s.link_ok,
              "setpoint_age_s": f"{s.setpoint_age_s:.2f}", "holding": s.holding,
              "rejected_setpoints": s.rejected_setpoints, "clamped_setpoints": s.clamped_setpoints}
    return Diagnosis(s.link_ok and s.phase not in ("failed", "released"), s.reason or s.phase,
                     {k: str(v) for k, v in values.items()})


class BridgeRuntime:
    def __init__(self, cfg: BridgeNodeConfig, log=print, start: float = 0.0,
                 anchor: MissionAnchor | None = None) -> None:
        """``anchor`` (else the one of ``cfg.mission_file``'s site, if it has one) places a geographic mission."""
        if anchor is None and cfg.mission_file:
            anchor = MissionAnchor.from_mission(cfg.mission_file, cfg.max_mission_distance_m)
        self.conn = open_link(cfg.connection_url, cfg.system_id, cfg.component_id, cfg.baud,
                              Path(cfg.key_file) if cfg.key_file else None, cfg.allow_unsigned)
        self.core = BridgeCore(self.conn.mav, cfg.bridge, log=log, start=start, anchor=anchor,
                               map_origin=cfg.map_origin)

    def poll(self, now: float) -> BridgeStatus:
        """Read everything waiting, then let the core send what is due."""
        for msg in receive_all(self.conn):
            self.core.handle(msg, now)
        return self.core.step(now)

    def close(self) -> None:
        self.conn.close()


class BridgeLoop:
    """``runtime.poll`` every 1/``hz`` s on ``clock`` in a background thread, started by ``start``,
    and after each poll ``after(status)`` (the ROS node publishes the new telemetry there), both
    holding ``lock``.

    Everyone else touches ``runtime.core`` only while holding ``lock``. In one loop with the
    planner, a slow planning cycle delayed targets by up to 0.22 s in SITL flights; here the
    stream's gaps are bounded by the interpreter's thread switch interval (5 ms). While it runs,
    the objects that existed at ``start`` are left out of the garbage collector's full passes
    (``gc.freeze``): in a large process (a whole test session) one full pass held the
    interpreter, and with it the stream, for about 0.1 s.
    """

    def __init__(self, runtime: BridgeRuntime, clock: Callable[[], float], hz: float = 200.0,
                 after: Callable[[BridgeStatus], None] | None = None) -> None:
        self.runtime, self.clock, self.period, self.after = runtime, clock, 1.0 / hz, after
        self.lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="bridge-loop", daemon=True)

    def start(self) -> None:
        gc.collect()
        gc.freeze()
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        gc.unfreeze()

    def _run(self) -> None:
        """Polls on a fixed grid of 1/hz (a sleep of 1/hz after each poll would drift by the poll's
        time and beat against the core's 20 Hz stream); one that falls behind restarts the grid."""
        tick = time.monotonic()
        while not self._stop.is_set():
            with self.lock:
                status = self.runtime.poll(self.clock())
                if self.after is not None:
                    self.after(status)
            tick += self.period
            delay = tick - time.monotonic()
            if delay < 0.0:
                tick, delay = time.monotonic(), 0.0
            self._stop.wait(delay)
