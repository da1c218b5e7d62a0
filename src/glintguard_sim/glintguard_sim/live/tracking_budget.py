"""The autopilots' tracking error: how far a vehicle flies from the targets it is sent, by speed and
turn rate, and the planner margins that follow from it (``glintguard tracking-budget``).

The planner keeps ``safety_margin_m`` between the path it commands and each perceived shadow; the
vehicle flies that path off by its tracking error e, so the clearance it really keeps is the margin
minus e. For a required clearance c (the shell that covers the extraction's and the tracker's
section error) the margin is c + e_q, e_q a high quantile of the measured cross-track error. The planner core
plans on from its last setpoint while the vehicle is within ``replan_distance_m`` of it; the planner
then believes the vehicle is up to that far from where it is, so that distance has to stay well
under the margin: it is taken as e_q too (the error a healthy flight reaches once in 1/(1-q)).

The error at each telemetry sample is the horizontal distance between the autopilot's reported
position and the latest target before it, moved on by its velocity to the sample's time (the
bridge streams at 20 Hz), and its cross-track part, across the target's velocity. A vehicle that
lags along its path keeps the clearance of a shadow beside the path; only the cross-track part
takes it away, so the margins follow from that part. The speed is the target's, the turn rate that
of its velocity's heading, both from the targets alone.

The budget is that of the survey at speed: from the first sample at which the vehicle flies at
``up_to_speed`` of its target's speed (before it, the vehicle accelerates out of the take-off's
hover behind targets that start at the cruise speed) to the last target that moves (after it, the
bridge holds and the vehicle brakes through the hold point).
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from glintguard_common.vehicle_model import CALIBRATED, ResponseModel, replay
from glintguard_sim.live.calibrate import load

SPEED_BINS = (0.0, 3.0, 6.0, 9.0, np.inf)  # [m/s]
TURN_BINS = (0.0, 0.1, 0.3, np.inf)  # |ω| [rad/s]
QUANTILES = (0.5, 0.95, 0.99)
COLUMNS = ("flights", "speed_bin", "turn_bin", "samples", "p50_m", "p95_m", "p99_m", "max_m", "cross_p95_m",
           "cross_p99_m", "cross_max_m")


@dataclass(frozen=True)
class Samples:
    error: np.ndarray  # (n,) horizontal tracking error [m]
    speed: np.ndarray  # (n,) the target's horizontal speed [m/s]
    turn_rate: np.ndarray  # (n,) |heading rate| of the target's velocity [rad/s]
    cross: np.ndarray  # (n,) |the error's part across the target's velocity| [m]

    @classmethod
    def concat(cls, parts: list[Samples]) -> Samples:
        return cls(*(np.concatenate([getattr(p, k) for p in parts]) if parts else np.zeros(0)
                     for k in ("error", "speed", "turn_rate", "cross")))


def _turn_rate(targets: np.ndarray, window_s: float = 0.5) -> np.ndarray:
    """|dψ/dt| of each target's velocity heading, by central differences over ``window_s`` (0 below 1 m/s)."""
    t, v = targets[:, 0], targets[:, 4:6]
    heading = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
    lo = np.searchsorted(t, t - window_s / 2)
    hi = np.clip(np.searchsorted(t, t + window_s / 2, side="right") - 1, 0, len(t) - 1)
    dt = t[hi] - t[lo]
    rate = np.divide(np.abs(heading[hi] - heading[lo]), dt, out=np.zeros(len(t)), where=dt > 0)
    return np.where(np.linalg.norm(v, axis=1) >= 1.0, rate, 0.0)


def samples(targets: np.ndarray, tel: np.ndarray, up_to_speed: float = 0.9, model: ResponseModel | None = None
            ) -> Samples:
    """The tracking error of one flight's survey at speed (calibrate's targets.csv and telemetry.csv
    tables); with ``model``, that of the model replaying the same targets (the simulation's error)."""
    moving = np.flatnonzero(np.linalg.norm(targets[:, 4:6], axis=1) > 0.0) if len(targets) else []
    if len(moving) < 2 or len(tel) < 2:
        return Samples.concat([])
    pos = tel[:, 2:4] if model is None else replay(model, targets, tel[:, 0], tel[0, 2:5], tel[0, 5:8])[:, :2]
    i = np.searchsorted(targets[:, 0], tel[:, 0], side="right") - 1
    i_ok = np.clip(i, 0, None)
    fast = (i >= 0) & (np.linalg.norm(tel[:, 5:7], axis=1) >= up_to_speed * np.linalg.norm(targets[i_ok, 4:6], axis=1))
    if not fast.any():
        return Samples.concat([])
    keep = (tel[:, 0] >= tel[np.argmax(fast), 0]) & (tel[:, 0] <= targets[moving[-1], 0]) & (i >= 0)
    i, t, pos = i[keep], tel[keep, 0], pos[keep]
    v = targets[i, 4:6]
    e = pos - (targets[i, 1:3] + v * (t - targets[i, 0])[:, None])
    speed = np.linalg.norm(v, axis=1)
    across = np.abs(e[:, 0] * v[:, 1] - e[:, 1] * v[:, 0]) / np.maximum(speed, 1e-9)
    return Samples(np.linalg.norm(e, axis=1), speed, _turn_rate(targets[:moving[-1] + 1])[i],
                   np.where(speed > 0, across, np.linalg.norm(e, axis=1)))


def _label(bins: tuple[float, ...], k: int) -> str:
    lo, hi = bins[k], bins[k + 1]
    return f"≥ {lo:g}" if np.isinf(hi) else f"{lo:g}–{hi:g}"


def table(name: str, s: Samples) -> list[dict]:
    """Rows of the budget: every (speed, turn-rate) bin with samples, then all of them ("all", "all")."""
    rows = []
    cells = [(_label(SPEED_BINS, a), _label(TURN_BINS, b),
              (s.speed >= SPEED_BINS[a]) & (s.speed < SPEED_BINS[a + 1]) &
              (s.turn_rate >= TURN_BINS[b]) & (s.turn_rate < TURN_BINS[b + 1]))
             for a in range(len(SPEED_BINS) - 1) for b in range(len(TURN_BINS) - 1)]
    for speed, turn, sel in cells + [("all", "all", np.ones(len(s.error), bool))]:
        e, c = s.error[sel], s.cross[sel]
        if len(e):
            q, qc = np.quantile(e, QUANTILES), np.quantile(c, QUANTILES[1:])
            rows.append(dict(zip(COLUMNS, (name, speed, turn, len(e), *np.round(q, 2), round(float(e.max()), 2),
                                           *np.round(qc, 2), round(float(c.max()), 2)), strict=True)))
    return rows


def margins(s: Samples, clearance_m: float, quantile: float = 0.99) -> dict:
    """The safety margin (required clearance + the cross-track error's ``quantile``) and the replan
    distance (that quantile) the measured error asks for; the whole error's quantile beside them."""
    c_q = float(np.quantile(s.cross, quantile))
    e_q = float(np.quantile(s.error, quantile))
    return {"quantile": quantile, "cross_track_m": round(c_q, 2), "error_m": round(e_q, 2),
            "safety_margin_m": round(clearance_m + c_q, 2), "replan_distance_m": round(c_q, 2)}


def write(rows: list[dict], out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    with (out / "budget.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, COLUMNS)
        w.writeheader()
        w.writerows(rows)
    lines = ["| flights | speed m/s | turn rate rad/s | samples | error p50 | p95 | p99 | max | cross-track p95 | "
             "p99 | max |", "|" + "---|" * 11]
    lines += [f"| {r['flights']} | {r['speed_bin']} | {r['turn_bin']} | {r['samples']} | {r['p50_m']:.2f} m | "
              f"{r['p95_m']:.2f} m | {r['p99_m']:.2f} m | {r['max_m']:.2f} m | {r['cross_p95_m']:.2f} m | "
              f"{r['cross_p99_m']:.2f} m | {r['cross_max_m']:.2f} m |" for r in rows]
    (out / "budget.md").write_text("\n".join(lines) + "\n")


def group(folder: Path) -> str:
    """The group of a sitl-campaign flight folder: its name without the seed (scenario_autopilot_condition)."""
    return folder.name.rsplit("_", 1)[0]


def run(flight_dirs: list[Path], out: Path, clearance_m: float, quantile: float = 0.99) -> dict:
    """The budget of sitl-campaign flight folders, by autopilot and condition over every scenario, and of
    the calibrated model the simulation uses for that autopilot on the same targets; ``margins`` per group."""
    measured: dict[str, list[Samples]] = {}
    modelled: dict[str, list[Samples]] = {}
    for folder in sorted(flight_dirs):
        if not (folder / "targets.csv").exists() or not (folder / "telemetry.csv").exists():
            continue
        _, autopilot, condition = group(folder).split("_")
        targets, tel = load(folder)
        key = f"{autopilot} {condition}"
        measured.setdefault(key, []).append(samples(targets, tel))
        modelled.setdefault(f"{autopilot} model", []).append(samples(targets, tel, model=CALIBRATED[autopilot]))
    if not measured:
        raise ValueError("no flight folder with targets.csv and telemetry.csv")
    rows, result = [], {}
    for key, parts in list(measured.items()) + list(modelled.items()):
        s = Samples.concat(parts)
        rows += table(f"{key} ({len(parts)})", s)
        result[key] = margins(s, clearance_m, quantile)
    write(rows, out)
    (out / "margins.json").write_text(json.dumps(result, indent=1) + "\n")
    return result
