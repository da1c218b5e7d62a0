"""Autopilot parameters over MAVLink's parameter protocol: read the vehicle's limits, set and verify
the settings the bridge relies on, before it engages.

* PARAM_REQUEST_READ by name → PARAM_VALUE; PARAM_SET → the autopilot answers with PARAM_VALUE
  holding the value it now has (the only proof that a set took effect).
* PX4 sends integer parameters byte-encoded in PARAM_VALUE's float field
  (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE); ArduPilot sends every value as a float number.
  A parameter is set with the type the vehicle reported, so a PX4 integer is always read first.
* Requests are repeated every ``retry_s`` until answered.

``ENGAGE_PARAMS`` are set at every engagement (docs/bridge.md, "What the autopilots do with our
targets", has the measurements behind them):
* PX4 COM_OBL_RC_ACT = 5 (Hold): its default 0 (Position) without an RC descends with no
  horizontal hold until it lands when the offboard stream stops;
* ArduPilot WPNAV_SPEED = 1200, WPNAV_ACCEL = 500 and PSC_JERK_XY = 20: GUIDED reshapes
  position-velocity targets with these limits (defaults 10 m/s, 2.5 m/s² and 5 m/s³), which left
  the copter 24 m behind a 10 m/s target, unable to catch up at all when the cruise speed equals
  the limit, and slow into every turn (a user's ``extra_params`` override these);
* ArduPilot GUID_TIMEOUT = 1: with its default 3 s a copter whose companion died flew on blind at
  7.8 m/s for 3 s, then braked, overshot and came back 8 m: 27 m into whatever lay ahead.
``LIMIT_PARAMS`` are read: the speed, acceleration and jerk limits the autopilot applies to our
targets; ``speed_limits`` turns them into caps on the planner's envelope.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field

MAV_PARAM_TYPE_REAL32 = 9
INTEGER_TYPES = {1: "B", 2: "b", 3: "H", 4: "h", 5: "I", 6: "i"}  # MAV_PARAM_TYPE → struct code

ENGAGE_PARAMS: dict[str, tuple[tuple[str, float], ...]] = {
    "px4": (("COM_OBL_RC_ACT", 5.0),),  # offboard lost → Hold
    "ardupilot": (("WPNAV_SPEED", 1200.0), ("WPNAV_ACCEL", 500.0), ("PSC_JERK_XY", 20.0),  # cm/s, cm/s², m/s³
                  ("GUID_TIMEOUT", 1.0)),  # [s] stop 1 s after the targets stop, as PX4's COM_OF_LOSS_T
}
LIMIT_PARAMS: dict[str, tuple[str, ...]] = {
    "px4": ("MPC_XY_VEL_MAX", "MPC_XY_CRUISE", "MPC_ACC_HOR", "MPC_ACC_HOR_MAX", "MPC_JERK_AUTO",
            "MPC_JERK_MAX", "MPC_TILTMAX_AIR", "MPC_Z_VEL_MAX_UP", "MPC_Z_VEL_MAX_DN", "COM_OF_LOSS_T"),
    "ardupilot": ("WPNAV_SPEED", "WPNAV_ACCEL", "WPNAV_JERK", "WPNAV_SPEED_UP", "WPNAV_SPEED_DN",
                  "PSC_JERK_XY", "ANGLE_MAX", "GUID_TIMEOUT"),
}


def decode_value(autopilot: str, value: float, param_type: int) -> float:
    """The number a PARAM_VALUE carries (PX4 integers are the float field's bytes)."""
    code = INTEGER_TYPES.get(int(param_type))
    if autopilot == "px4" and code is not None:
        raw = struct.pack("<f", value)
        return float(struct.unpack("<" + code, raw[: struct.calcsize(code)])[0])
    return float(value)


def encode_value(autopilot: str, value: float, param_type: int) -> float:
    """The float field of a PARAM_SET for ``value`` of ``param_type``."""
    code = INTEGER_TYPES.get(int(param_type))
    if autopilot == "px4" and code is not None:
        raw = struct.pack("<" + code, int(round(value))).ljust(4, b"\x00")
        return float(struct.unpack("<f", raw)[0])
    return float(value)


def _name(param_id) -> str:
    text = param_id if isinstance(param_id, str) else param_id.decode(errors="replace")
    return text.rstrip("\x00")


@dataclass
class ParamSync:
    """Read ``read`` and set-and-verify ``wanted`` on one vehicle; ``values`` holds what it reported."""

    autopilot: str
    wanted: dict[str, float]
    read: tuple[str, ...]
    retry_s: float = 1.0
    values: dict[str, float] = field(default_factory=dict)
    types: dict[str, int] = field(default_factory=dict)
    _next: dict[str, float] = field(default_factory=dict)

    @property
    def pending(self) -> list[str]:
        """Names still unread, or read with a value other than the wanted one."""
        names = list(dict.fromkeys((*self.wanted, *self.read)))
        return [n for n in names if n not in self.values or (n in self.wanted and not self.verified(n))]

    def verified(self, name: str) -> bool:
        return name in self.values and math.isclose(self.values[name], self.wanted[name], abs_tol=1e-6)

    @property
    def done(self) -> bool:
        return not self.pending

    def handle(self, msg) -> str | None:
        """Absorb a PARAM_VALUE; the name if it was one of ours."""
        name = _name(msg.param_id)
        if name not in self.wanted and name not in self.read:
            return None
        self.types[name] = int(msg.param_type)
        self.values[name] = decode_value(self.autopilot, msg.param_value, msg.param_type)
        self._next.pop(name, None)  # an answer: the next request (a set, if needed) may go at once
        return name

    def send_due(self, mav, target: tuple[int, int], now: float) -> None:
        for name in self.pending:
            if now < self._next.get(name, -math.inf):
                continue
            self._next[name] = now + self.retry_s
            pid = name.encode()[:16]
            if name in self.values and name in self.wanted:  # read and different: set it, with its type
                ptype = self.types.get(name, MAV_PARAM_TYPE_REAL32)
                mav.param_set_send(*target, pid, encode_value(self.autopilot, self.wanted[name], ptype), ptype)
            else:
                mav.param_request_read_send(*target, pid, -1)


def speed_limits(autopilot: str, values: dict[str, float]) -> dict[str, float]:
    """The autopilot's own limits on our targets, in SI and ``ResponseModel`` field names (only
    those it reported)."""
    names = {"px4": {"max_speed_xy": ("MPC_XY_VEL_MAX", 1.0), "max_accel_xy": ("MPC_ACC_HOR_MAX", 1.0),
                     "max_climb": ("MPC_Z_VEL_MAX_UP", 1.0), "max_descent": ("MPC_Z_VEL_MAX_DN", 1.0)},
             "ardupilot": {"max_speed_xy": ("WPNAV_SPEED", 0.01), "max_accel_xy": ("WPNAV_ACCEL", 0.01),
                           "max_climb": ("WPNAV_SPEED_UP", 0.01), "max_descent": ("WPNAV_SPEED_DN", 0.01)}}
    return {field_: values[name] * scale for field_, (name, scale) in names[autopilot].items()
            if values.get(name, 0.0) > 0}
