"""The bridge core: planner setpoints → SET_POSITION_TARGET_LOCAL_NED, vehicle telemetry → state.

No sockets and no ROS here: ``handle(msg, now)`` takes each received pymavlink
message, ``step(now)`` sends what is due through a pymavlink ``MAVLink``
encoder (heartbeat, commands, targets) and advances the state machine,
``set_setpoint`` takes the planner's output. The same core runs in the ROS
node, in ``glintguard fly`` and in the tests (against real MAVLink bytes).

Phases (``Phase``), each transition logged with its reason:

* wait_vehicle → the first HEARTBEAT of an autopilot we command (PX4 or
  ArduPilot; ``autopilot`` "auto" or the one expected) picks the vehicle's
  (sysid, compid); every other system is ignored. Telemetry rates are asked for
  with MAV_CMD_SET_MESSAGE_INTERVAL (ArduPilot sends only what is asked).
* wait_position → a LOCAL_POSITION_NED (the estimator has a position). With a geographic mission
  (``anchor``, a ``sim_bridge.anchor.MissionAnchor``) also the autopilot's GPS_GLOBAL_ORIGIN or
  HOME_POSITION (asked for with MAV_CMD_REQUEST_MESSAGE), which places its local frame in the map frame
  (``sim_bridge.anchor``): from then on ``takeoff_altitude_m`` and the geofence, given in the map
  frame, are moved into the local frame, and ``map_offset`` converts (map = local + map_offset;
  without an anchor it is the given ``map_origin``).
  No origin before ``ready_timeout_s`` (no GPS fix), or a vehicle farther than the anchor's
  ``max_distance_m`` from the mission: failed, with the reason, before anything is armed.
* params (``sim_bridge.params``): the vehicle's speed/acceleration/jerk limits are read and the
  engagement settings (``params.ENGAGE_PARAMS``, e.g. PX4 COM_OBL_RC_ACT = 5, plus ``extra_params``) set and
  verified by the vehicle's echo; a setting that cannot be verified in ``params_timeout_s`` fails
  the engagement (never fly with an unsafe failsafe), an unread limit is logged and left out.
* PX4: prestream (hold setpoints > 1 s, PX4 refuses OFFBOARD without them) →
  set_mode OFFBOARD (MAV_CMD_DO_SET_MODE, custom main mode 6) → arm → takeoff
  (a setpoint above the vehicle at the survey altitude) → commanding.
* ArduPilot Copter: set_mode GUIDED (4) → arm → takeoff (MAV_CMD_NAV_TAKEOFF,
  wait for the altitude) → commanding.
* Commands are retried with exponential backoff until acknowledged and seen
  in the HEARTBEAT; STATUSTEXT reasons (e.g. "PreArm: ...") are relayed to the
  log and the status. Before arming the mode is checked again (ArduPilot
  returns to its initial mode when it finishes booting) and re-asserted. After
  ``ready_timeout_s`` without success: failed, with the last reason.
* Arming is sent only when ``allow_arming``; otherwise the bridge waits for the
  pilot to arm.
* commanding: the newest setpoint is streamed at ``stream_hz`` while it is
  younger than ``setpoint_timeout_s``, its position moved along its velocity to the
  send time + ``target_lead_s`` (a planner setpoint's position is where the vehicle should be
  ``setpoint_lead_s`` after it arrived; ``target_lead_s`` makes up for the autopilot's response
  delay), with position, velocity and acceleration feed-forward (``send_acceleration``); then a
  hold at the position where the vehicle was when the setpoints stopped; after ``hold_mode_timeout_s`` the
  autopilot's own hold (PX4 AUTO.LOITER, ArduPilot LOITER) is requested and
  streaming stops (hold_mode). Resuming needs a new engagement (restart).
* released: the vehicle left OFFBOARD/GUIDED or was disarmed after takeoff
  began (pilot or failsafe): the bridge stops commanding. It never fights.
* Link: no HEARTBEAT for ``link_timeout_s`` → link_ok false (reported, the
  phase is kept and the link reopened by the caller) and, while commanding, a
  hold at the last known position instead of the planner's targets (nothing
  blind); restored on the next heartbeat, the planner's targets resume. PX4
  leaves its offboard-loss Hold by itself when the stream returns (its
  failsafe clears with its condition); the bridge never asks for a mode then,
  and for ``restore_grace_s`` after the link is back an armed vehicle still in
  its hold is its failsafe, not a pilot (any other mode releases at once).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from glintguard_common.state import Setpoint
from sim_bridge.anchor import ORIGIN_MOVED_M, Anchoring, MissionAnchor, moved, place, placed_config, request_origin
from sim_bridge.bridge_config import ENGAGED, BridgeConfig, BridgeStatus, Phase
from sim_bridge.commands import CMD_ARM, CMD_MESSAGE_INTERVAL, CMD_SET_MODE, CMD_TAKEOFF, CommandRetry
from sim_bridge.frames import enu_to_ned, yaw_enu_to_ned
from sim_bridge.modes import COMMAND_MODE, HOLD_MODE, autopilot_name, mode_request
from sim_bridge.params import LIMIT_PARAMS, ParamSync
from sim_bridge.safety import check_setpoint
from sim_bridge.telemetry import TELEMETRY_RATES, Telemetry

__all__ = ["ENGAGED", "BridgeConfig", "BridgeCore", "BridgeStatus", "Phase"]

MAV_FRAME_LOCAL_NED = 1
MAX_ACCEL_FF = 5.0  # [m/s²] bound on the acceleration feed-forward (irregular setpoint arrivals)
POSITION_VELOCITY_YAW = 0x09C0  # type_mask 2496: ignore acceleration (bits 6–8) and yaw rate (bit 11)
POSITION_VELOCITY_ACCEL_YAW = 0x0800  # type_mask 2048: ignore only the yaw rate
MAV_TYPE_GCS, MAV_TYPE_ONBOARD_CONTROLLER = 6, 18
MAV_AUTOPILOT_INVALID = 8
MAV_STATE_ACTIVE = 4

class BridgeCore:
    def __init__(self, mav, config: BridgeConfig | None = None, log=print, start: float = 0.0,
                 anchor: MissionAnchor | None = None, map_origin=(0.0, 0.0)) -> None:
        self.mav = mav  # a pymavlink MAVLink encoder: every *_send goes out through its file
        self.config = config or BridgeConfig()
        self.log = log
        self.start = start
        self.phase, self.phase_since = Phase.WAIT_VEHICLE, start
        self.target: tuple[int, int] | None = None
        self.autopilot: str | None = None
        self.telemetry: Telemetry | None = None
        self.setpoint: Setpoint | None = None
        self.setpoint_rx = -math.inf
        self.accel_ff = np.zeros(3)  # from the last two setpoints' velocities
        self.params: ParamSync | None = None
        self.hold_position: np.ndarray | None = None
        self.last_heartbeat = self.link_restored_at = -math.inf
        self.link_ok = False
        self.engaged_at = math.nan
        self.anchor = anchor
        self.map_offset = np.array([*map_origin, 0.0], float)  # map = local + map_offset (anchoring sets it)
        self.anchored = anchor is None
        self.placed: Anchoring | None = None
        self._next_origin_request = -math.inf
        self.reason = ""
        self.statustexts: deque[str] = deque(maxlen=20)
        self.round_trips: deque[float] = deque(maxlen=30)  # TIMESYNC round trips [s]
        self.mode_sequence: list[str] = []
        self.rejected = self.clamped = self.sent = 0
        self.sent_log: list | None = None  # a list: every target sent, (t, p ENU, v ENU, a ENU), is appended
        self.commands = CommandRetry(self.config.ack_timeout_s, self.config.max_backoff_s)
        self._next_heartbeat = self._next_stream = start
        self._next_interval_request = math.inf
        self._armed_seen = False

    # -- inputs -----------------------------------------------------------------------
    def set_setpoint(self, setpoint: Setpoint | None, now: float, position=None, velocity=None,
                     yaw: float = 0.0) -> bool:
        """The planner's newest setpoint (or raw numbers, checked here); False if rejected."""
        if setpoint is not None:
            position, velocity, yaw = setpoint.position, setpoint.velocity, setpoint.yaw
        checked = check_setpoint(position, velocity, yaw, 0.0, now, self.config.geofence)
        if checked.setpoint is None:
            self.rejected += 1
            self._note(f"setpoint rejected: {checked.reason}")
            return False
        if checked.reason:
            self.clamped += 1
            self._note(checked.reason)
        sp = checked.setpoint
        if self.setpoint is not None and 0.0 < now - self.setpoint_rx <= self.config.setpoint_timeout_s:
            accel = (sp.velocity - self.setpoint.velocity) / (now - self.setpoint_rx)
            self.accel_ff = accel * min(1.0, MAX_ACCEL_FF / max(float(np.linalg.norm(accel)), 1e-9))
        else:
            self.accel_ff = np.zeros(3)
        self.setpoint, self.setpoint_rx = sp, now
        return True

    def handle(self, msg, now: float) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            return
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if self.target is None:
            if kind == "HEARTBEAT":
                self._discover(msg, src, now)
            return
        if src != self.target:
            return  # another system or component: not ours to read
        if kind == "HEARTBEAT":
            if not self.link_ok:
                self.log(f"link to {self.autopilot} {src} up")
                self.link_restored_at = now
            self.last_heartbeat, self.link_ok = now, True
        elif kind == "COMMAND_ACK":
            self._on_ack(msg, now)
        elif kind == "TIMESYNC" and msg.tc1 != 0 and 0 < now - (msg.ts1 - 1) * 1e-9 < 5.0:
            self.round_trips.append(now - (msg.ts1 - 1) * 1e-9)  # our own request answered
        elif kind == "PARAM_VALUE" and self.params is not None:
            name = self.params.handle(msg)
            if name is not None:
                self.log(f"vehicle parameter {name} = {self.params.values[name]:g}")
        elif kind == "STATUSTEXT":
            text = msg.text if isinstance(msg.text, str) else msg.text.decode(errors="replace")
            text = text.rstrip("\x00")
            self.statustexts.append(text)
            self.reason = text
            self.log(f"vehicle says: {text}")
        self.telemetry.update(msg, now)
        if kind == "HEARTBEAT" and (not self.mode_sequence or self.mode_sequence[-1] != self.telemetry.mode):
            self.mode_sequence.append(self.telemetry.mode)

    def _discover(self, msg, src: tuple[int, int], now: float) -> None:
        if msg.autopilot == MAV_AUTOPILOT_INVALID or msg.type in (MAV_TYPE_GCS, MAV_TYPE_ONBOARD_CONTROLLER):
            return
        name = autopilot_name(msg.autopilot)
        if name is None:
            self._note(f"ignoring system {src}: autopilot {msg.autopilot} is neither PX4 nor ArduPilot")
            return
        if self.config.autopilot not in ("auto", name):
            self._to(Phase.FAILED, now, f"expected {self.config.autopilot}, but system {src} is {name}")
            return
        self.target, self.autopilot, self.telemetry = src, name, Telemetry(name)
        self.last_heartbeat, self.link_ok = now, True
        self._request_telemetry(now)
        self._to(Phase.WAIT_POSITION, now, f"vehicle {src} is {name}")
        self.handle(msg, now)

    def _on_ack(self, msg, now: float) -> None:
        why = self.commands.on_ack(msg.command, msg.result, now)
        if why is not None:
            self.reason = f"{why}: {self.statustexts[-1]}" if self.statustexts else why
            self.log(self.reason)

    # -- the loop ---------------------------------------------------------------------
    def step(self, now: float) -> BridgeStatus:
        c = self.config
        if now >= self._next_heartbeat:
            self.mav.heartbeat_send(MAV_TYPE_ONBOARD_CONTROLLER, MAV_AUTOPILOT_INVALID, 0, 0, MAV_STATE_ACTIVE)
            self._next_heartbeat = now + 1.0 / c.heartbeat_hz
            if self.target is not None:  # TIMESYNC: the link's round trip, for the status
                self.mav.timesync_send(0, int(now * 1e9) + 1)
        if self.target is not None and self.link_ok and now - self.last_heartbeat > c.link_timeout_s:
            self.link_ok = False
            self._note(f"link lost: no heartbeat for {now - self.last_heartbeat:.1f} s")
        if now >= self._next_interval_request:
            self._request_telemetry(now)
        self._advance(now)
        if now >= self._next_stream:
            self._next_stream = max(self._next_stream + 1.0 / c.stream_hz, now - 0.5 / c.stream_hz)
            self._stream(now)
        return self.status(now)

    def _advance(self, now: float) -> None:
        c, t, ph = self.config, self.telemetry, self.phase
        if ph in (Phase.RELEASED, Phase.FAILED):
            return
        if ph == Phase.HOLD_MODE:  # ask (a few times) until the hold shows; then it is the pilot's vehicle
            hold = HOLD_MODE[self.autopilot]
            if t.mode != hold and self.commands.attempts() < 3:
                req = mode_request(self.autopilot, hold)
                self._command(CMD_SET_MODE, (req.param1, req.param2, req.param3), now)
            return
        if ph == Phase.WAIT_VEHICLE:
            if now - self.start > c.ready_timeout_s:
                self._to(Phase.FAILED, now, "no PX4 or ArduPilot heartbeat")
            return
        if self.placed is not None and (jump := moved(self.placed, t.ekf_origin, t.home)) > ORIGIN_MOVED_M:
            self.placed = None  # said once
            self._to(Phase.HOLD_MODE if ph in ENGAGED else Phase.FAILED, now, f"the autopilot's GPS origin moved by "
                                                                              f"{jump:.1f} m: stopped commanding")
            return
        if ph not in ENGAGED and now - self.engaged_at > c.ready_timeout_s:
            self._to(Phase.FAILED, now, f"gave up engaging after {c.ready_timeout_s:.0f} s ({self.reason})")
            return
        command_mode = COMMAND_MODE[self.autopilot]
        failsafe_hold = t.armed and t.mode == HOLD_MODE[self.autopilot] and \
            (not self.link_ok or now - self.link_restored_at <= c.restore_grace_s)
        if ph in ENGAGED and (t.mode != command_mode or not t.armed) and not failsafe_hold:
            why = f"mode {t.mode}" if t.mode != command_mode else "disarmed"
            self._to(Phase.RELEASED, now, f"vehicle left {command_mode} ({why}): pilot or failsafe, stopped "
                                          "commanding")
        elif ph == Phase.WAIT_POSITION:
            if t.position is not None and not self.anchored:
                self._anchor(now)
            elif t.position is not None:
                self.hold_position = t.position.copy()
                self.params = ParamSync(self.autopilot, c.wanted_params(self.autopilot), LIMIT_PARAMS[self.autopilot])
                self._to(Phase.PARAMS, now, "position estimate received")
        elif ph == Phase.PARAMS:
            self._advance_params(now)
        elif ph == Phase.PRESTREAM:
            if now - self.phase_since >= c.prestream_s:
                self._to(Phase.SET_MODE, now, f"streamed setpoints for {c.prestream_s:.1f} s")
        elif ph == Phase.SET_MODE:
            if t.mode == command_mode:
                self._to(Phase.ARM, now, f"vehicle in {command_mode}")
            else:
                req = mode_request(self.autopilot, command_mode)
                self._command(CMD_SET_MODE, (req.param1, req.param2, req.param3), now)
        elif ph == Phase.ARM:
            if t.mode != command_mode:
                self._to(Phase.SET_MODE, now, f"vehicle went back to {t.mode} before arming: re-asserting")
            elif t.armed:
                self._to(Phase.TAKEOFF, now, "armed")
            elif c.allow_arming:
                self._command(CMD_ARM, (1.0,), now)
            elif now - self.phase_since < 1e-9:
                self.log("arming is not allowed (allow_arming false): waiting for the pilot to arm")
        elif ph == Phase.TAKEOFF:
            if t.position[2] >= c.takeoff_altitude_m - c.takeoff_tolerance_m:
                self._to(Phase.COMMANDING, now, f"at {t.position[2]:.1f} m")
            elif self.autopilot == "ardupilot":
                self._command(CMD_TAKEOFF, (0.0,) * 6 + (c.takeoff_altitude_m,), now, repeat_after_accept=False)
        elif ph == Phase.COMMANDING:
            stale = now - max(self.setpoint_rx, self.phase_since)  # no setpoint yet counts from engagement
            if (stale > c.setpoint_timeout_s or not self.link_ok) and self.hold_position is None:
                self.hold_position = t.position.copy()
                why = f"setpoint {stale:.2f} s old" if self.link_ok else "link lost"
                self._note(f"{why}: holding at {np.round(self.hold_position, 1).tolist()}")
            elif stale <= c.setpoint_timeout_s and self.link_ok:
                self.hold_position = None
            if stale > c.hold_mode_timeout_s:
                self._to(Phase.HOLD_MODE, now, f"no setpoint for {stale:.1f} s: asking for {HOLD_MODE[self.autopilot]}")

    def _anchor(self, now: float) -> None:
        """Place the local frame in the mission's map frame, or say why not (``sim_bridge.anchor``)."""
        t = self.telemetry
        placed = place(self.anchor, t.ekf_origin, t.home, t.home_local, t.position, t.gps_fix_type)
        if placed.offset is None:
            if placed.vehicle is not None:
                self._to(Phase.FAILED, now, placed.refusal)
                return
            self._note(placed.refusal)
            if now >= self._next_origin_request:
                self._next_origin_request = now + 2.0
                request_origin(self.mav, self.target)
            return
        try:
            self.config = placed_config(self.config, self.anchor, placed, t.position)
        except ValueError as err:
            self._to(Phase.FAILED, now, str(err))
            return
        self.map_offset, self.anchored, self.placed = placed.offset, True, placed
        self.log(f"bridge: the local frame's origin is at map {np.round(placed.offset, 1).tolist()} (vehicle at "
                 f"{placed.vehicle.lat:.6f}, {placed.vehicle.lon:.6f}); take-off to "
                 f"{self.config.takeoff_altitude_m:.1f} m above the EKF origin")

    def _advance_params(self, now: float) -> None:
        p, c = self.params, self.config
        unset = [n for n in p.wanted if not p.verified(n)]
        if not unset and (p.done or now - self.phase_since > c.params_timeout_s):
            if not p.done:
                self.log(f"vehicle did not report {p.pending}: planning with the configured envelope")
            settings = ", ".join(f"{n}={v:g}" for n, v in p.wanted.items()) or "none needed"
            nxt = Phase.PRESTREAM if self.autopilot == "px4" else Phase.SET_MODE
            self._to(nxt, now, f"limits read; settings verified ({settings})")
        elif now - self.phase_since > c.params_timeout_s:
            have = {n: p.values.get(n) for n in unset}
            self._to(Phase.FAILED, now, f"could not set and verify {unset} (vehicle reports {have}): not engaging")
        else:
            p.send_due(self.mav, self.target, now)

    def _stream(self, now: float) -> None:
        """Targets go out only while engaging (PX4) or commanding, at ``stream_hz``."""
        c, ph = self.config, self.phase
        px4_engaging = self.autopilot == "px4" and ph in (Phase.PRESTREAM, Phase.SET_MODE, Phase.ARM)
        if not (px4_engaging or ph in ENGAGED) or self.telemetry is None or self.telemetry.position is None:
            return
        if ph == Phase.COMMANDING and self.hold_position is None and self.setpoint is not None:
            sp = self.setpoint
            ahead = now + c.target_lead_s - self.setpoint_rx - c.setpoint_lead_s
            accel = self.accel_ff if c.send_acceleration else None
            moved = check_setpoint(sp.position + sp.velocity * ahead, sp.velocity, sp.yaw, 0.0, now, c.geofence)
            self._send_target(now, moved.setpoint.position, sp.velocity, sp.yaw, accel)  # still in the fence
            return
        if self.hold_position is None:
            self.hold_position = self.telemetry.position.copy()
        hold = self.hold_position.copy()
        if ph == Phase.TAKEOFF:
            hold[2] = c.takeoff_altitude_m
            if self.autopilot == "ardupilot":
                return  # ArduPilot climbs on NAV_TAKEOFF; a target now would cancel it
        self._send_target(now, hold, np.zeros(3), self.telemetry.yaw)

    def _send_target(self, now: float, position: np.ndarray, velocity: np.ndarray, yaw: float,
                     accel: np.ndarray | None = None) -> None:
        """One target; ``accel`` None: position and velocity only (a hold, a takeoff)."""
        p, v = enu_to_ned(position), enu_to_ned(velocity)
        a = np.zeros(3) if accel is None else enu_to_ned(accel)
        if self.sent_log is not None:
            self.sent_log.append((now, *position, *velocity, *(np.zeros(3) if accel is None else accel)))
        mask = POSITION_VELOCITY_YAW if accel is None else POSITION_VELOCITY_ACCEL_YAW
        ms = int((now - self.start) * 1000) & 0xFFFFFFFF
        self.mav.set_position_target_local_ned_send(ms, *self.target, MAV_FRAME_LOCAL_NED, mask,
                                                    *p, *v, *a, float(yaw_enu_to_ned(yaw)), 0.0)
        self.sent += 1

    # -- helpers ----------------------------------------------------------------------
    def _command(self, command: int, params: tuple[float, ...], now: float, repeat_after_accept: bool = True) -> None:
        self.commands.send(self.mav, self.target, command, params, now, repeat_after_accept)

    def _request_telemetry(self, now: float) -> None:
        for msg_id, rate in TELEMETRY_RATES.values():
            self.mav.command_long_send(*self.target, CMD_MESSAGE_INTERVAL, 0, msg_id, 1e6 / rate, 0, 0, 0, 0, 0)
        # ArduPilot may drop requests while booting: repeat until the position flows
        self._next_interval_request = now + 5.0 if self.phase in (Phase.WAIT_VEHICLE, Phase.WAIT_POSITION) \
            else math.inf

    def _to(self, phase: Phase, now: float, why: str) -> None:
        self.log(f"bridge: {self.phase.value} -> {phase.value}: {why}")
        if phase == Phase.WAIT_POSITION:
            self.engaged_at = now
        if phase == Phase.FAILED:
            self.reason = why
        self.phase, self.phase_since = phase, now
        self.commands.clear()

    def _note(self, text: str) -> None:
        if text != self.reason:
            self.log(text)
        self.reason = text

    def status(self, now: float) -> BridgeStatus:
        t = self.telemetry
        return BridgeStatus(self.phase.value, self.autopilot, t.mode if t else "UNKNOWN", bool(t and t.armed),
                            self.link_ok, now - self.setpoint_rx, self.hold_position is not None
                            and self.phase == Phase.COMMANDING, self.reason, self.rejected, self.clamped,
                            self.sent)
