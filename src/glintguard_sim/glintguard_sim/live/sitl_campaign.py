"""``glintguard sitl-campaign``: missions (dense by default, ``--scenario dense,physical``) flown by
``glintguard fly`` against the real autopilots, each compared with the calibrated simulation of the
same seed. A physical mission is flown on the shadow predictor's obstacles from what ``--perception``
observes (the world raster by default), in the flight and in its simulation alike.

Every flight gets a fresh SITL (``glintguard_sim.live.sitl``): ArduPilot Copter in calm air and in a 5 m/s
turbulent wind (SIM_WIND_SPD 5, SIM_WIND_DIR 270, SIM_WIND_TURB 2 in an extra defaults file), PX4
SIH calm only (PX4 v1.15's SIH has no wind model: no SIH wind parameter exists). Flights run in
real time in parallel lanes: ``ardupilot_lanes`` ArduPilot instances (INSTANCE 0, 1, ...) beside the
one PX4 the machine allows (1 by default: on 2 cores, 2 ArduPilot lanes + PX4 starved the bridge
threads and the target stream had gaps up to 0.16 s). Each flight's scenario is generated for the
cruise speed the planner will fly on that autopilot, so the simulation of the seed
(``SimConfig(vehicle=autopilot)``) is the same mission.

Writes ``runs.csv`` (the campaign's columns, then autopilot, condition, the live link's numbers and
the simulated flight's), ``summary.csv`` / ``summary.md`` per (scenario, autopilot, condition), and
every flight's folder (``flights/<scenario>_<autopilot>_<condition>_<seed>/``: trajectory, targets,
telemetry, summary.json, fly.log, the SITL's log).
"""

from __future__ import annotations

import csv
import json
import queue
import shutil
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import Manager
from pathlib import Path

import numpy as np
from tqdm import tqdm

from glintguard_common.vehicle_model import CALIBRATED
from glintguard_sim.experiments.campaign import RUN_COLUMNS, write_csv
from glintguard_sim.flight.closed_loop import SimConfig, run_episode
from glintguard_sim.live import sitl
from glintguard_sim.live.calibrate import error_report, load
from glintguard_sim.live.fly import FlyConfig, fly
from glintguard_sim.world.scenario import generate

WIND = {"calm": None, "wind": (5.0, 270.0, 2.0)}  # (speed m/s, from deg, turbulence m/s)
CONDITIONS = {"ardupilot": ("calm", "wind"), "px4": ("calm",)}
EXTRA_COLUMNS = ("autopilot", "condition", "setpoint_rate_hz", "max_setpoint_gap_s", "link_round_trip_ms",
                 "sim_success", "sim_flight_time_s", "flight_time_ratio", "sim_min_obstacle_distance_m",
                 "model_rms_m", "model_max_m", "wall_s", "error")
SUMMARY_COLUMNS = ("autopilot", "condition", "runs", "success_rate_pct", "collisions", "min_obstacle_distance_m",
                   "worst_min_obstacle_distance_m", "flight_time_s", "sim_flight_time_s", "within_20pct",
                   "min_setpoint_rate_hz", "max_setpoint_gap_s", "model_rms_m", "sim_success_rate_pct", "scenario")


@dataclass(frozen=True)
class Flight:
    autopilot: str
    condition: str
    seed: int
    scenario: str = "dense"
    perception: str = "world"

    @property
    def name(self) -> str:
        return f"{self.scenario}_{self.autopilot}_{self.condition}_{self.seed}"

    def mission(self):
        """The scenario of the seed for the cruise speed the planner flies on the autopilot."""
        return generate(self.scenario, self.seed, SimConfig(vehicle=self.autopilot).envelope.cruise_speed)


def fly_one(flight: Flight, out: Path, instance: int) -> dict:
    """One SITL boot, one ``fly``, the SITL stopped; the run's row. A flight whose folder already holds
    a summary.json is not flown again (a campaign resumes where it stopped), unless the autopilot never
    flew it (``row_from_folder``'s error)."""
    folder = out / "flights" / flight.name
    if (folder / "summary.json").exists():
        row = row_from_folder(flight, folder)
        if "error" not in row:
            return row
        shutil.rmtree(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if flight.autopilot == "ardupilot":
        vehicle = sitl.start_ardupilot(folder / "sitl", instance, WIND[flight.condition])
    else:
        vehicle = sitl.start_px4(folder / "sitl")
    with (folder / "fly.log").open("w") as fh:
        try:
            fly(flight.mission(), FlyConfig(vehicle.url, flight.autopilot, linger_s=3.0), folder,
                SimConfig(vehicle="point_mass", perception=flight.perception),
                log=lambda line: print(line, file=fh, flush=True))
        finally:
            vehicle.stop()
    return row_from_folder(flight, folder)


def row_from_folder(flight: Flight, folder: Path) -> dict:
    """The run's row from a flight's folder: fly's summary.json and the model's error on its stream."""
    summary = json.loads((folder / "summary.json").read_text())
    row = {k: summary.get(k) for k in RUN_COLUMNS + EXTRA_COLUMNS if k in summary}
    row.update(_row(flight), wall_s=summary.get("wall_time_s"))  # which flight it was: the campaign's, not fly's
    if summary.get("bridge_phase") == "failed" and summary.get("path_length_m") is None:
        row["error"] = summary.get("reason", "the bridge failed")  # never flown (e.g. no heartbeat): not a result
    if (folder / "targets.csv").stat().st_size > 100:
        err = error_report(CALIBRATED[flight.autopilot], *load(folder))
        row.update(model_rms_m=err["rms_m"], model_max_m=err["max_m"])
    return row


def _row(flight: Flight) -> dict:
    return {"scenario": flight.scenario, "seed": flight.seed, "algorithm": "ifds_mpc", "autopilot": flight.autopilot,
            "condition": flight.condition, "flight": flight}


def _lane(flights: list[Flight], out: Path, instance: int, done) -> None:
    """One lane's flights in turn, each row put on ``done`` as it lands (a failed flight: its error)."""
    for f in flights:
        try:
            done.put(fly_one(f, out, instance))
        except (RuntimeError, OSError, ValueError) as err:
            done.put(_row(f) | {"success": False, "error": str(err)})


def simulate(row: dict) -> dict:
    """The calibrated simulation of the row's flight, beside the live numbers."""
    f = row["flight"]
    m = run_episode(f.mission(), "ifds_mpc", SimConfig(vehicle=f.autopilot, perception=f.perception)).metrics()
    ratio = row["flight_time_s"] / m["flight_time_s"] if row.get("flight_time_s") else float("nan")
    return {"sim_success": m["success"], "sim_flight_time_s": m["flight_time_s"], "flight_time_ratio": ratio,
            "sim_min_obstacle_distance_m": m["min_obstacle_distance_m"]}


def _column(group: list[dict], key: str) -> np.ndarray:
    return np.array([float(r[key]) if r.get(key) is not None else np.nan for r in group])


def summarise(rows: list[dict]) -> list[dict]:
    out = []
    for scenario, ap, cond in sorted({(r["scenario"], r["autopilot"], r["condition"]) for r in rows}):
        group = [r for r in rows if (r["scenario"], r["autopilot"], r["condition"]) == (scenario, ap, cond)]
        ratio = _column(group, "flight_time_ratio")
        out.append({"scenario": scenario, "autopilot": ap, "condition": cond, "runs": len(group),
                    "success_rate_pct": 100 * np.mean(_column(group, "success")),
                    "collisions": int(np.sum(_column(group, "collided"))),
                    "min_obstacle_distance_m": np.nanmean(_column(group, "min_obstacle_distance_m")),
                    "worst_min_obstacle_distance_m": np.nanmin(_column(group, "min_obstacle_distance_m")),
                    "flight_time_s": np.nanmean(_column(group, "flight_time_s")),
                    "sim_flight_time_s": np.nanmean(_column(group, "sim_flight_time_s")),
                    "within_20pct": int(np.sum(np.abs(ratio - 1.0) <= 0.2)),
                    "min_setpoint_rate_hz": np.nanmin(_column(group, "setpoint_rate_hz")),
                    "max_setpoint_gap_s": np.nanmax(_column(group, "max_setpoint_gap_s")),
                    "model_rms_m": np.nanmean(_column(group, "model_rms_m")),
                    "sim_success_rate_pct": 100 * np.mean(_column(group, "sim_success"))})
    return out


def markdown(summary: list[dict]) -> str:
    head = ("| scenario | autopilot | condition | runs | success | collisions | mean min dist | worst min dist | "
            "flight time (SITL / sim) | within 20 % | setpoint rate ≥ | max gap | model RMS |")
    lines = [head, "|" + "---|" * 13]
    for s in summary:
        lines.append(f"| {s['scenario']} | {s['autopilot']} | {s['condition']} | {s['runs']} | "
                     f"{s['success_rate_pct']:.0f} % | "
                     f"{s['collisions']} | {s['min_obstacle_distance_m']:.1f} m | "
                     f"{s['worst_min_obstacle_distance_m']:.1f} m | {s['flight_time_s']:.1f} / "
                     f"{s['sim_flight_time_s']:.1f} s | {s['within_20pct']}/{s['runs']} | "
                     f"{s['min_setpoint_rate_hz']:.1f} Hz | {1e3 * s['max_setpoint_gap_s']:.0f} ms | "
                     f"{s['model_rms_m']:.2f} m |")
    return "\n".join(lines) + "\n"


def run(seeds: list[int], out: Path, autopilots: tuple[str, ...] = ("ardupilot", "px4"), ardupilot_lanes: int = 1,
        progress: bool = True, scenarios: tuple[str, ...] = ("dense",), perception: str = "world") -> list[dict]:
    missing = {ap: why for ap, why in sitl.available().items() if why and ap in autopilots}
    if missing:
        raise ValueError(f"SITL not available: {missing}")
    flights = [Flight(ap, c, s, family, perception) for family in scenarios for ap in autopilots
               for c in CONDITIONS[ap] for s in seeds]
    ardupilot = [f for f in flights if f.autopilot == "ardupilot"]
    lanes = [(ardupilot[i::ardupilot_lanes], i) for i in range(ardupilot_lanes)]
    lanes.append(([f for f in flights if f.autopilot == "px4"], 0))
    lanes = [(lane, instance) for lane, instance in lanes if lane]
    rows: list[dict] = []
    with Manager() as manager, ProcessPoolExecutor(max_workers=len(lanes)) as pool, \
            tqdm(total=len(flights), desc="SITL flights", unit="flight", disable=not progress) as bar:
        done = manager.Queue()
        futures = [pool.submit(_lane, lane, out, instance, done) for lane, instance in lanes]
        while len(rows) < len(flights):
            try:
                rows.append(done.get(timeout=5.0))
                bar.update()
            except queue.Empty:
                for fut in futures:
                    if fut.done() and fut.exception():
                        raise fut.exception() from None
    for row in rows:
        if "error" not in row:
            row.update(simulate(row))
    rows.sort(key=lambda r: (r["scenario"], r["autopilot"], r["condition"], r["seed"]))
    columns = RUN_COLUMNS + EXTRA_COLUMNS
    write_csv(out / "runs.csv", [{k: row.get(k, "") for k in columns} for row in rows], columns)
    summary = summarise(rows)
    with (out / "summary.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, SUMMARY_COLUMNS)
        w.writeheader()
        w.writerows(summary)
    (out / "summary.md").write_text(markdown(summary))
    return summary
