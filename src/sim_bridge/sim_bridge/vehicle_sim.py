"""A MAVLink vehicle for tests and ROS-free demos: the subset of PX4 / ArduPilot Copter the bridge uses.

It is a test peer, not a flight controller. What it does:

* HEARTBEAT at 1 Hz with the flavour's autopilot id (PX4 12, ArduPilot 3),
  MAV_TYPE_QUADROTOR, custom_mode in the flavour's encoding, the armed flag
  in base_mode, MAV_STATE_STANDBY / ACTIVE.
* Boot: for ``position_s`` the estimator has no position (no
  LOCAL_POSITION_NED); until ``boot_s`` arming is refused with COMMAND_ACK
  FAILED and a STATUSTEXT reason ("PreArm: EKF3 still initialising" /
  "Preflight Fail: ekf2 missing data"); an ArduPilot that was switched to
  another mode during boot returns to its initial mode (STABILIZE) when the
  boot ends.
* MAV_CMD_DO_SET_MODE: PX4 refuses OFFBOARD (DENIED) unless setpoints arrived
  in the last 0.5 s for ≥ 1 s; ArduPilot refuses GUIDED while booting. Any
  known mode of the flavour is accepted from any sender (so a test can act as
  the pilot).
* MAV_CMD_COMPONENT_ARM_DISARM: refused while booting; PX4 arms in OFFBOARD
  (or hold modes), ArduPilot in GUIDED/LOITER; an ArduPilot armed on the
  ground without a takeoff within ``disarm_delay_s`` disarms itself.
* MAV_CMD_NAV_TAKEOFF (ArduPilot, GUIDED, armed): climbs to param7.
* PX4 offboard loss: in OFFBOARD with no setpoint for ``offboard_loss_s``
  (COM_OF_LOSS_T, 1 s) → AUTO.LOITER failsafe with a STATUSTEXT.
* SET_POSITION_TARGET_LOCAL_NED (frame LOCAL_NED, position + velocity + yaw, with or
  without acceleration feed-forward) flown by the flavour's calibrated response
  (``glintguard_common.vehicle_model.CALIBRATED``: the SITL's delay, loop gains and
  limits), or with ``ideal`` by a point mass: velocity = feed-forward + k·(position
  error), horizontal speed ≤ 12 m/s, vertical ≤ 5 m/s, acceleration ≤ 4 m/s²; the
  ground at z = 0; hold modes hold the position where they began.
* MAV_CMD_SET_MESSAGE_INTERVAL sets the telemetry rates (LOCAL_POSITION_NED,
  ATTITUDE, GLOBAL_POSITION_INT, GPS_RAW_INT, SYS_STATUS); PX4 streams them by default,
  ArduPilot only once asked. Every command gets a COMMAND_ACK. GLOBAL_POSITION_INT is the position
  on the home's ENU tangent plane (pyproj), altitude AMSL; MAV_CMD_REQUEST_MESSAGE answers
  GPS_GLOBAL_ORIGIN and HOME_POSITION (both the home: the local frame's origin) once positioned;
  GPS_RAW_INT reports a 3-D fix from then on.
* Parameters: PARAM_REQUEST_READ and PARAM_SET answered with PARAM_VALUE for the
  bridge's limit and safety parameters (PX4 integers byte-encoded, as PX4 does);
  ``frozen_params`` are never changed (a vehicle refusing a setting).
* Messages addressed to another system are ignored.

Not emulated: EKF, attitude dynamics, wind, RC input, parameters, missions,
geofences, battery failsafes, the yaw-rate and acceleration fields of
targets, other frames than LOCAL_NED, MAVLink routing, time synchronisation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from glintguard_common.geodesy import GeoPoint, LocalFrame
from glintguard_common.vehicle_model import CALIBRATED, ModelVehicle
from sim_bridge.anchor import GPS_GLOBAL_ORIGIN_ID, HOME_POSITION_ID, MAV_CMD_REQUEST_MESSAGE
from sim_bridge.commands import CMD_ARM, CMD_MESSAGE_INTERVAL, CMD_SET_MODE, CMD_TAKEOFF
from sim_bridge.frames import enu_to_ned, ned_to_enu
from sim_bridge.modes import (
    MAV_AUTOPILOT_ARDUPILOTMEGA,
    MAV_AUTOPILOT_PX4,
    MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    MAV_MODE_FLAG_SAFETY_ARMED,
    decode_mode,
    encode_mode,
)
from sim_bridge.params import ENGAGE_PARAMS, LIMIT_PARAMS, MAV_PARAM_TYPE_REAL32, decode_value, encode_value

MAV_TYPE_QUADROTOR, MAV_STATE_STANDBY, MAV_STATE_ACTIVE = 2, 3, 4
ACCEPTED, DENIED, UNSUPPORTED, FAILED = 0, 2, 3, 4
SEVERITY_WARNING, SEVERITY_INFO = 4, 6
MSG_IDS = {1: "SYS_STATUS", 24: "GPS_RAW_INT", 30: "ATTITUDE", 32: "LOCAL_POSITION_NED", 33: "GLOBAL_POSITION_INT"}
DEFAULT_RATES = {"px4": {"SYS_STATUS": 1.0, "ATTITUDE": 10.0, "LOCAL_POSITION_NED": 10.0, "GLOBAL_POSITION_INT": 5.0,
                         "GPS_RAW_INT": 1.0}, "ardupilot": {}}


@dataclass(frozen=True)
class VehicleConfig:
    boot_s: float = 5.0  # arming possible from here (ArduPilot SITL takes ~40 s from a cold boot)
    position_s: float = 2.0  # position estimate from here
    offboard_loss_s: float = 1.0  # PX4 COM_OF_LOSS_T
    disarm_delay_s: float = 10.0  # ArduPilot DISARM_DELAY
    max_speed: float = 12.0
    max_climb: float = 5.0
    max_accel: float = 4.0
    k_pos: float = 1.0  # position-error gain [1/s]
    home_lat: float = 30.5
    home_lon: float = 114.3
    home_alt: float = 20.0
    frozen_params: tuple[str, ...] = ()
    ideal: bool = False  # True: the point mass instead of the calibrated response

    def __post_init__(self) -> None:
        if not 0 <= self.position_s <= self.boot_s:
            raise ValueError("need 0 <= position_s <= boot_s")


class VehicleSim:
    def __init__(self, mav, flavour: str, config: VehicleConfig | None = None, start: float = 0.0) -> None:
        if flavour not in ("px4", "ardupilot"):
            raise ValueError(f"flavour must be px4 or ardupilot, got {flavour!r}")
        self.mav, self.flavour = mav, flavour
        self.config = config or VehicleConfig()
        self.frame = LocalFrame(GeoPoint(self.config.home_lat, self.config.home_lon, self.config.home_alt))
        self.start = start
        self.mode = "AUTO.LOITER" if flavour == "px4" else "STABILIZE"
        self.initial_mode = self.mode
        self.mode_changed_in_boot = False
        self.booted = False
        self.armed = False
        self.armed_at = math.nan
        self.pos, self.vel = np.zeros(3), np.zeros(3)  # NED
        self.yaw = 0.0  # NED
        self.target: tuple[np.ndarray, np.ndarray, float] | None = None
        self.target_accel, self.target_stamp = np.zeros(3), start
        self.model = None if self.config.ideal else ModelVehicle(CALIBRATED[flavour], start, np.zeros(3))
        self.hold: np.ndarray | None = None
        self.setpoint_times: list[float] = []
        self.rates = dict(DEFAULT_RATES[flavour])
        self._next: dict[str, float] = {}
        self._last_step = start
        self.takeoff_alt = math.nan
        self.received_targets = 0
        self.params = {name: 0.0 for name in LIMIT_PARAMS[flavour]}
        self.params.update({name: 0.0 for name, _ in ENGAGE_PARAMS[flavour]})  # PX4's defaults: 0
        self.params.update({"MPC_XY_VEL_MAX": 12.0, "MPC_ACC_HOR": 4.0, "WPNAV_SPEED": 1200.0, "WPNAV_ACCEL": 400.0})

    # -- commands ---------------------------------------------------------------------
    def handle(self, msg, now: float) -> None:
        kind = msg.get_type()
        if kind in ("BAD_DATA", "HEARTBEAT"):
            return
        if getattr(msg, "target_system", self.mav.srcSystem) not in (0, self.mav.srcSystem):
            return
        if kind == "COMMAND_LONG":
            result = self._command(msg, now)
            self.mav.command_ack_send(msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent())
        elif kind in ("PARAM_REQUEST_READ", "PARAM_SET"):
            self._param(msg)
        elif kind == "SET_POSITION_TARGET_LOCAL_NED" and msg.coordinate_frame == 1:
            values = (msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz, msg.yaw)
            if all(math.isfinite(v) for v in values):
                self.setpoint_times.append(now)
                self.setpoint_times = [t for t in self.setpoint_times if now - t <= 1.5]
                self.received_targets += 1
                if self.mode in ("OFFBOARD", "GUIDED") and self.armed:
                    self.target = (np.array(values[:3]), np.array(values[3:6]), values[6])
                    use_accel = not msg.type_mask & 0x1C0 and all(map(math.isfinite, (msg.afx, msg.afy, msg.afz)))
                    self.target_accel = np.array([msg.afx, msg.afy, msg.afz]) if use_accel else np.zeros(3)
                    self.target_stamp, self.hold = now, None

    def _param(self, msg) -> None:
        name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode()
        name = name.rstrip("\x00")
        if name not in self.params:
            return  # PX4 and ArduPilot stay silent about unknown names
        ptype = 6 if self.flavour == "px4" and name in dict(ENGAGE_PARAMS["px4"]) else MAV_PARAM_TYPE_REAL32
        if msg.get_type() == "PARAM_SET" and name not in self.config.frozen_params:
            self.params[name] = decode_value(self.flavour, msg.param_value, ptype)
        index = list(self.params).index(name)
        self.mav.param_value_send(name.encode(), encode_value(self.flavour, self.params[name], ptype), ptype,
                                  len(self.params), index)

    def _text(self, text: str, severity: int = SEVERITY_WARNING) -> None:
        self.mav.statustext_send(severity, text.encode()[:50])

    def _set_mode(self, mode: str, now: float) -> int:
        if self.flavour == "px4" and mode == "OFFBOARD":
            recent = [t for t in self.setpoint_times if now - t <= 1.2]
            if not recent or now - recent[-1] > 0.5 or recent[-1] - recent[0] < 1.0:
                self._text("Switching to Offboard is currently not available")
                return DENIED
        if self.flavour == "ardupilot" and mode == "GUIDED" and not self._has_position():
            self._text("Mode change failed: GUIDED requires position")
            return FAILED
        if not self.booted:
            self.mode_changed_in_boot = True
        self.mode = mode
        self.hold = self.pos.copy() if mode in ("AUTO.LOITER", "LOITER") else None
        self.target = None
        return ACCEPTED

    def _command(self, msg, now: float) -> int:
        if msg.command == CMD_MESSAGE_INTERVAL:
            name = MSG_IDS.get(int(msg.param1))
            if name is None:
                return UNSUPPORTED
            self.rates[name] = 0.0 if msg.param2 < 0 else (1e6 / msg.param2 if msg.param2 > 0 else 1.0)
            return ACCEPTED
        if msg.command == MAV_CMD_REQUEST_MESSAGE:
            return self._send_requested(int(msg.param1))
        if msg.command == CMD_SET_MODE:
            custom = int(msg.param2) << 16 | int(msg.param3) << 24 if self.flavour == "px4" else int(msg.param2)
            mode = decode_mode(self.flavour, custom)
            return UNSUPPORTED if mode.startswith("UNKNOWN") else self._set_mode(mode, now)
        if msg.command == CMD_ARM:
            if msg.param1 < 0.5:
                self.armed = False
                return ACCEPTED
            if not self.booted:
                self._text("PreArm: EKF3 still initialising" if self.flavour == "ardupilot"
                           else "Preflight Fail: ekf2 missing data")
                return FAILED
            allowed = ("OFFBOARD", "AUTO.LOITER") if self.flavour == "px4" else ("GUIDED", "LOITER")
            if self.mode not in allowed:
                self._text(f"Arming denied in {self.mode}")
                return DENIED
            self.armed, self.armed_at = True, now
            self.hold = self.pos.copy()
            return ACCEPTED
        if msg.command == CMD_TAKEOFF and self.flavour == "ardupilot":
            if not (self.armed and self.mode == "GUIDED" and -self.pos[2] < 1.0):
                return FAILED
            self.takeoff_alt = float(msg.param7)
            self.target = (np.array([self.pos[0], self.pos[1], -self.takeoff_alt]), np.zeros(3), self.yaw)
            self.hold = None
            return ACCEPTED
        return UNSUPPORTED

    def _send_requested(self, msg_id: int) -> int:
        """GPS_GLOBAL_ORIGIN and HOME_POSITION, once the position is known (the local origin is the home)."""
        c = self.config
        if msg_id not in (GPS_GLOBAL_ORIGIN_ID, HOME_POSITION_ID):
            return UNSUPPORTED
        if not self._has_position():
            return FAILED
        lat, lon, alt = int(c.home_lat * 1e7), int(c.home_lon * 1e7), int(c.home_alt * 1e3)
        if msg_id == GPS_GLOBAL_ORIGIN_ID:
            self.mav.gps_global_origin_send(lat, lon, alt)
        else:
            self.mav.home_position_send(lat, lon, alt, 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0)
        return ACCEPTED

    # -- time -------------------------------------------------------------------------
    def _has_position(self) -> bool:
        return self._last_step - self.start >= self.config.position_s

    def step(self, now: float) -> None:
        c, dt = self.config, max(now - self._last_step, 0.0)
        self._last_step = now
        if not self.booted and now - self.start >= c.boot_s:
            self.booted = True
            self._text("EKF3 IMU0 is using GPS" if self.flavour == "ardupilot" else "ekf2: position ok", SEVERITY_INFO)
            if self.flavour == "ardupilot" and self.mode_changed_in_boot:
                self.mode = self.initial_mode  # ArduPilot re-applies its initial mode at the end of boot
        self._failsafes(now)
        if self.model is None:
            self._fly(dt)
        else:
            self._fly_model(now)
        if now >= self._next.get("HEARTBEAT", -math.inf):
            self._next["HEARTBEAT"] = now + 1.0
            base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0)
            autopilot = MAV_AUTOPILOT_PX4 if self.flavour == "px4" else MAV_AUTOPILOT_ARDUPILOTMEGA
            self.mav.heartbeat_send(MAV_TYPE_QUADROTOR, autopilot, base, encode_mode(self.flavour, self.mode),
                                    MAV_STATE_ACTIVE if self.armed else MAV_STATE_STANDBY)
        for name, rate in self.rates.items():
            if rate > 0 and now >= self._next.get(name, -math.inf):
                self._next[name] = now + 1.0 / rate
                self._telemetry(name, now)

    def _failsafes(self, now: float) -> None:
        c = self.config
        if self.flavour == "px4" and self.mode == "OFFBOARD" and self.armed:
            last = self.setpoint_times[-1] if self.setpoint_times else -math.inf
            if now - last > c.offboard_loss_s:
                self._text("Failsafe: offboard signal lost, holding")
                self.mode, self.hold, self.target = "AUTO.LOITER", self.pos.copy(), None
        if (self.flavour == "ardupilot" and self.armed and -self.pos[2] < 0.5 and math.isnan(self.takeoff_alt)
                and now - self.armed_at > c.disarm_delay_s):
            self._text("Disarming motors")
            self.armed = False

    def _fly(self, dt: float) -> None:
        c = self.config
        if not self.armed or dt <= 0:
            desired = np.zeros(3)
        elif self.hold is not None:
            desired = c.k_pos * (self.hold - self.pos)
        elif self.target is not None:
            pos, vel, yaw = self.target
            desired = vel + c.k_pos * (pos - self.pos)
            self.yaw = yaw
        else:
            desired = np.zeros(3)
        h = np.hypot(desired[0], desired[1])
        if h > c.max_speed:
            desired[:2] *= c.max_speed / h
        desired[2] = min(max(desired[2], -c.max_climb), c.max_climb)
        dv = desired - self.vel
        n = np.linalg.norm(dv)
        if n > c.max_accel * dt:
            dv *= c.max_accel * dt / n
        self.vel = self.vel + dv
        self.pos = self.pos + self.vel * dt
        if self.pos[2] > 0.0:  # the ground (NED z down)
            self.pos[2], self.vel[2] = 0.0, min(self.vel[2], 0.0)
        if np.hypot(self.vel[0], self.vel[1]) > 0.5 and self.target is not None and self.hold is None:
            self.yaw = math.atan2(self.vel[1], self.vel[0])

    def _fly_model(self, now: float) -> None:
        """The calibrated response (ENU inside the model) to the target, the hold or nothing."""
        m = self.model
        if not self.armed:
            m.reset(now, ned_to_enu(self.pos))  # on the ground, at rest
        elif self.hold is not None:
            m.command(now, ned_to_enu(self.hold), np.zeros(3))
        elif self.target is not None:
            pos, vel, yaw = self.target
            m.command(self.target_stamp, ned_to_enu(pos), ned_to_enu(vel), ned_to_enu(self.target_accel))
            self.yaw = yaw
        m.advance(now)
        self.pos, self.vel = enu_to_ned(m.position), enu_to_ned(m.velocity)
        if self.pos[2] > 0.0:  # the ground (NED z down)
            self.pos[2], self.vel[2] = 0.0, min(self.vel[2], 0.0)
            m.p[2], m.v[2] = 0.0, max(m.v[2], 0.0)

    def _telemetry(self, name: str, now: float) -> None:
        ms = int((now - self.start) * 1000) & 0xFFFFFFFF
        if name == "LOCAL_POSITION_NED":
            if self._has_position():
                self.mav.local_position_ned_send(ms, *self.pos, *self.vel)
        elif name == "ATTITUDE":
            self.mav.attitude_send(ms, 0.0, 0.0, self.yaw, 0.0, 0.0, 0.0)
        elif name == "GLOBAL_POSITION_INT" and self._has_position():
            lon, lat, alt = self.frame.to_geodetic(ned_to_enu(self.pos))[0]
            self.mav.global_position_int_send(ms, int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(alt * 1e3)),
                                              int(-self.pos[2] * 1e3), *(int(v * 100) for v in self.vel),
                                              int(math.degrees(self.yaw) % 360 * 100))
        elif name == "GPS_RAW_INT":  # a 3-D fix once positioned, at the position of GLOBAL_POSITION_INT
            lon, lat, alt = self.frame.to_geodetic(ned_to_enu(self.pos))[0]
            fix = 3 if self._has_position() else 0
            self.mav.gps_raw_int_send(ms * 1000, fix, int(round(lat * 1e7)), int(round(lon * 1e7)),
                                      int(round(alt * 1e3)), 80, 120, 0, 65535, 12 if fix else 0)
        elif name == "SYS_STATUS":
            volts = 16.8 - 0.002 * (now - self.start)
            self.mav.sys_status_send(0, 0, 0, 0, int(volts * 1000), -1, int(max(0.0, 100 - 0.01 * (now - self.start))),
                                     0, 0, 0, 0, 0, 0)
