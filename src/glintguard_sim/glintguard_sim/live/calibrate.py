"""Measure what an autopilot does with our targets, and fit the response model to it.

``record``: engage a live vehicle through the bridge (the same code as ``glintguard fly``), then
fly a fixed schedule of target manoeuvres around the take-off point, heading east:

  hold (3 s) → a speed ramp at 2 m/s² to V (10 m/s) and 4 s at V → a half turn at ω (0.5 rad/s,
  the paper's ω_max) and 4 s straight → stop: a fixed position target (8 s) → a 10 m lateral
  position step (8 s) → a velocity step to V (8 s) → a target 8 m behind the vehicle with the
  velocity feed-forward still forward (5 s) → hold (5 s)

and write every target sent (``targets.csv``: t, p, v, a, ENU) and every position received
(``telemetry.csv``: t, the autopilot's own time, p, v). ``fit``: least-squares fit of
``glintguard_common.vehicle_model.ResponseModel`` to such recordings (the targets replayed
through the model against the measured positions).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from glintguard_common.state import Setpoint
from glintguard_common.vehicle_model import ResponseModel, replay
from sim_bridge.bridge import BridgeConfig, Phase
from sim_bridge.runtime import BridgeNodeConfig, BridgeRuntime

SCHEDULE = ("hold", 3.0), ("ramp", 4.0), ("turn", 4.0), ("stop", 8.0), ("lateral_step", 8.0), \
    ("velocity_step", 8.0), ("behind", 5.0), ("hold_end", 5.0)  # (name, seconds beyond its manoeuvre)
TARGET_HEADER = "t,x,y,z,vx,vy,vz,ax,ay,az"
TELEMETRY_HEADER = "t,boot_s,x,y,z,vx,vy,vz"
FITTED = ("delay_s", "k_pos", "k_vel", "max_speed_xy", "max_accel_xy", "max_jerk")
RAMP_ACCEL = 2.0  # [m/s²]


def manoeuvre(tau: float, speed: float = 10.0, turn_rate: float = 0.5) -> tuple[str, np.ndarray, np.ndarray]:
    """(name, position offset from the start, velocity) of the schedule at ``tau`` s: the ramp
    lasts speed/RAMP_ACCEL s more and the half turn π/turn_rate s more than SCHEDULE says."""
    ex, ey = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    ramp_s, turn_s = speed / RAMP_ACCEL, math.pi / turn_rate
    start = 0.0
    p, v = np.zeros(3), np.zeros(3)
    for name, extra in SCHEDULE:
        length = extra + {"ramp": ramp_s, "turn": turn_s}.get(name, 0.0)
        s = min(max(tau - start, 0.0), length)
        if name == "ramp":
            run = min(s, ramp_s)
            p, v = p + (0.5 * RAMP_ACCEL * run * run + speed * max(s - ramp_s, 0.0)) * ex, RAMP_ACCEL * run * ex
        elif name == "turn":  # left half circle of radius V/ω, then straight on (west)
            r, ang = speed / turn_rate, turn_rate * min(s, turn_s)
            v = speed * np.array([math.cos(ang), math.sin(ang), 0.0])
            p = p + r * np.array([math.sin(ang), 1.0 - math.cos(ang), 0.0]) + v * max(s - turn_s, 0.0)
        elif name == "lateral_step":
            p, v = p + 10.0 * ey, np.zeros(3)
        elif name in ("velocity_step", "behind"):
            p, v = p + speed * s * ex, speed * ex
        elif name in ("stop", "hold_end"):
            v = np.zeros(3)
        if tau < start + length:
            return name, (p - 8.0 * ex if name == "behind" else p), v
        start += length
    return "done", p, np.zeros(3)


def record(connect: str, autopilot: str, out: Path, altitude: float = 40.0, extra_params: str = "",
           acceleration: bool = True, speed: float = 10.0, turn_rate: float = 0.5, log=print) -> dict:
    """Fly the schedule against a live vehicle (setpoints at 20 Hz, with acceleration feed-forward
    if ``acceleration``); write targets.csv and telemetry.csv to ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    cfg = BridgeConfig(autopilot=autopilot, allow_arming=True, takeoff_altitude_m=altitude,
                       send_acceleration=acceleration, extra_params=extra_params)
    runtime = BridgeRuntime(BridgeNodeConfig(connect, bridge=cfg), log=log)
    bridge = runtime.core
    bridge.sent_log = []
    tel_rows: list = []
    t0, start, origin, last_pos, next_sp = time.monotonic(), math.nan, None, -math.inf, 0.0
    try:
        while True:
            now = time.monotonic() - t0
            status = runtime.poll(now)
            tel = bridge.telemetry
            if tel is not None and tel.position is not None and tel.position_time != last_pos:
                last_pos = tel.position_time
                tel_rows.append((tel.position_time, tel.boot_s, *tel.position, *tel.velocity))
            if status.phase in (Phase.FAILED, Phase.RELEASED) or now > cfg.ready_timeout_s + 120:
                raise RuntimeError(f"calibration flight ended early: {status.phase} ({status.reason})")
            if status.phase == Phase.COMMANDING:
                if origin is None:
                    start, origin = now, tel.position.copy()
                    bridge.sent_log.clear()
                    log("calibrate: manoeuvres start")
                name, offset, vel = manoeuvre(now - start + cfg.setpoint_lead_s, speed, turn_rate)
                if name == "done":
                    break
                if now >= next_sp:
                    next_sp = now + 0.05
                    bridge.set_setpoint(Setpoint(now, origin + offset, vel, 0.0), now)
            time.sleep(0.002)
    finally:
        runtime.close()
    targets, tel = save(out, bridge.sent_log, [r for r in tel_rows if r[0] >= start])
    return {"autopilot": bridge.autopilot, "parameters": dict(bridge.params.values) if bridge.params else {},
            "telemetry_rate_hz": float((len(tel) - 1) / (tel[-1, 0] - tel[0, 0])),
            "target_rate_hz": float((len(targets) - 1) / (targets[-1, 0] - targets[0, 0]))}


def save(out: Path, targets: list, telemetry: list, offset=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Write targets.csv and telemetry.csv (positions plus ``offset``, e.g. local ENU → map); the tables."""
    tg = np.array(targets, dtype=float).reshape(-1, len(TARGET_HEADER.split(",")))
    tl = np.array(telemetry, dtype=float).reshape(-1, len(TELEMETRY_HEADER.split(",")))
    tg[:, 1:4] += offset
    tl[:, 2:5] += offset
    np.savetxt(out / "targets.csv", tg, delimiter=",", header=TARGET_HEADER, comments="", fmt="%.6f")
    np.savetxt(out / "telemetry.csv", tl, delimiter=",", header=TELEMETRY_HEADER, comments="", fmt="%.6f")
    return tg, tl


def load(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    targets = np.loadtxt(folder / "targets.csv", delimiter=",", skiprows=1, ndmin=2)
    tel = np.loadtxt(folder / "telemetry.csv", delimiter=",", skiprows=1, ndmin=2)
    return targets, tel


def position_errors(model: ResponseModel, targets: np.ndarray, tel: np.ndarray) -> np.ndarray:
    """Model minus measured position (len(tel), 3), the model started from the first sample."""
    pred = replay(model, targets, tel[:, 0], tel[0, 2:5], tel[0, 5:8])
    return pred - tel[:, 2:5]


BOUNDS = {"delay_s": (0.0, 1.0), "k_pos": (0.05, 10.0), "k_vel": (0.1, 20.0), "max_speed_xy": (2.0, 20.0),
          "max_accel_xy": (0.5, 15.0), "max_jerk": (0.5, 100.0)}


def fit(recordings: list[tuple[np.ndarray, np.ndarray]], start: ResponseModel | None = None,
        names: tuple[str, ...] = FITTED) -> ResponseModel:
    """The ``names`` parameters (the rest as in ``start``) minimising the horizontal position error
    over all recordings (``scipy.optimize.least_squares``, bounded)."""
    base = start or ResponseModel()
    lo, hi = (np.array([BOUNDS[k][i] for k in names]) for i in (0, 1))
    x0 = np.clip([getattr(base, k) for k in names], lo, hi)

    def residual(x: np.ndarray) -> np.ndarray:
        model = replace(base, **dict(zip(names, x, strict=True)))
        return np.concatenate([position_errors(model, tg, tl)[:, :2].ravel() for tg, tl in recordings])

    res = least_squares(residual, x0, bounds=(lo, hi), x_scale=hi - lo, diff_step=1e-3)
    return replace(base, **dict(zip(names, res.x, strict=True)))


def error_report(model: ResponseModel, targets: np.ndarray, tel: np.ndarray) -> dict:
    err = np.linalg.norm(position_errors(model, targets, tel), axis=1)
    return {"rms_m": float(np.sqrt(np.mean(err ** 2))), "max_m": float(err.max()), "samples": int(len(err))}


def model_dict(model: ResponseModel) -> dict:
    return {k: round(float(v), 4) for k, v in asdict(model).items()}


def main(args) -> dict:
    """``glintguard calibrate``: record (``--connect``) or fit (``--fit``); the result as a dict."""
    if args.fit:
        model = fit([load(d) for d in args.fit])
        report = {"model": model_dict(model),
                  "fit": {str(d): error_report(model, *load(d)) for d in args.fit},
                  "validation": {str(d): error_report(model, *load(d)) for d in args.validate}}
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(report, indent=1))
        return report
    if not args.connect:
        raise ValueError("calibrate needs --connect URL (record) or --fit DIR... (fit)")
    info = record(args.connect, args.autopilot, args.out, args.altitude, args.set_param, speed=args.speed,
                  turn_rate=args.turn_rate)
    (args.out / "info.json").write_text(json.dumps(info, indent=1))
    return info
