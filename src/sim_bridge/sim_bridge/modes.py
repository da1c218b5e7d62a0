"""Autopilot identity and flight modes from HEARTBEAT, for PX4 and ArduPilot Copter.

* PX4 packs its mode in ``custom_mode`` as bytes: main mode in bits 16–23, sub
  mode in bits 24–31 (px4_custom_mode.h); OFFBOARD is main mode 6, AUTO.LOITER
  is main 4 / sub 3.
* ArduPilot Copter's ``custom_mode`` is the mode number itself (GUIDED = 4,
  LOITER = 5; ArduCopter/mode.h).
* Armed: MAV_MODE_FLAG_SAFETY_ARMED (128) in ``base_mode``, for both.
"""

from __future__ import annotations

from dataclasses import dataclass

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_SAFETY_ARMED = 128

PX4_MAIN_MODES = {1: "MANUAL", 2: "ALTCTL", 3: "POSCTL", 4: "AUTO", 5: "ACRO", 6: "OFFBOARD", 7: "STABILIZED",
                  8: "RATTITUDE"}
PX4_AUTO_SUB_MODES = {1: "READY", 2: "TAKEOFF", 3: "LOITER", 4: "MISSION", 5: "RTL", 6: "LAND", 8: "FOLLOW_TARGET",
                      9: "PRECLAND"}
COPTER_MODES = {0: "STABILIZE", 1: "ACRO", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED", 5: "LOITER", 6: "RTL",
                7: "CIRCLE", 9: "LAND", 11: "DRIFT", 13: "SPORT", 14: "FLIP", 15: "AUTOTUNE", 16: "POSHOLD",
                17: "BRAKE", 18: "THROW", 19: "AVOID_ADSB", 20: "GUIDED_NOGPS", 21: "SMART_RTL", 22: "FLOWHOLD",
                23: "FOLLOW", 24: "ZIGZAG", 25: "SYSTEMID", 26: "AUTOROTATE", 27: "AUTO_RTL"}
AUTOPILOTS = {MAV_AUTOPILOT_PX4: "px4", MAV_AUTOPILOT_ARDUPILOTMEGA: "ardupilot"}


def autopilot_name(autopilot: int) -> str | None:
    """"px4", "ardupilot", or None for an autopilot we do not command."""
    return AUTOPILOTS.get(int(autopilot))


def px4_custom_mode(main: int, sub: int = 0) -> int:
    return (int(main) & 0xFF) << 16 | (int(sub) & 0xFF) << 24


def decode_mode(autopilot: str, custom_mode: int) -> str:
    """Mode name, e.g. "OFFBOARD", "AUTO.LOITER", "GUIDED"; "UNKNOWN(n)" otherwise."""
    if autopilot == "px4":
        main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
        name = PX4_MAIN_MODES.get(main)
        if name is None:
            return f"UNKNOWN({custom_mode})"
        return f"AUTO.{PX4_AUTO_SUB_MODES.get(sub, sub)}" if name == "AUTO" else name
    if autopilot == "ardupilot":
        return COPTER_MODES.get(int(custom_mode), f"UNKNOWN({custom_mode})")
    raise ValueError(f"unknown autopilot {autopilot!r}")


@dataclass(frozen=True)
class ModeRequest:
    """MAV_CMD_DO_SET_MODE parameters: base mode flag, custom main mode, custom sub mode."""

    param1: float
    param2: float
    param3: float = 0.0


# the modes the bridge asks for: commanding, and the autopilot's own hold
COMMAND_MODE = {"px4": "OFFBOARD", "ardupilot": "GUIDED"}
HOLD_MODE = {"px4": "AUTO.LOITER", "ardupilot": "LOITER"}


def mode_request(autopilot: str, mode: str) -> ModeRequest:
    flag = float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
    if autopilot == "px4":
        main_name, _, sub_name = mode.partition(".")
        main = next((k for k, v in PX4_MAIN_MODES.items() if v == main_name), None)
        sub = next((k for k, v in PX4_AUTO_SUB_MODES.items() if v == sub_name), 0) if sub_name else 0
        if main is None or (sub_name and sub == 0):
            raise ValueError(f"unknown PX4 mode {mode!r}")
        return ModeRequest(flag, float(main), float(sub))
    if autopilot == "ardupilot":
        number = next((k for k, v in COPTER_MODES.items() if v == mode), None)
        if number is None:
            raise ValueError(f"unknown ArduPilot Copter mode {mode!r}")
        return ModeRequest(flag, float(number))
    raise ValueError(f"unknown autopilot {autopilot!r}")


def encode_mode(autopilot: str, mode: str) -> int:
    """custom_mode of a HEARTBEAT in ``mode`` (what a vehicle sends)."""
    req = mode_request(autopilot, mode)
    return px4_custom_mode(int(req.param2), int(req.param3)) if autopilot == "px4" else int(req.param2)


def is_armed(base_mode: int) -> bool:
    return bool(int(base_mode) & MAV_MODE_FLAG_SAFETY_ARMED)
