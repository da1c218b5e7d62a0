"""docs/results.md and README's results block, generated from the committed runs (docs/data).

Each result is one folder of per-seed rows (``runs.csv``, as ``glintguard campaign``, ``dfaa-ablation``
and ``sitl-campaign`` write it) made by the command its ``Result`` names; the tables are computed here
from those rows, never typed. ``make docs`` rewrites both files (``python -m glintguard_sim.experiments.results_doc
README.md docs/results.md``), a test fails when either is stale, and refreshing a result is re-running
its command into its folder. What was measured before, with its dates, is in docs/history/.
"""

from __future__ import annotations

import csv
import json
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

DATA = Path("docs/data")
BEGIN, END = "<!-- results:begin (make docs) -->", "<!-- results:end -->"
ALGORITHM_NAMES = {"pid": "PID baseline (tuned)", "ifds": "IFDS only (tuned)", "ifds_mpc": "IFDS + MPC + DFAA"}


@dataclass(frozen=True)
class Result:
    """One committed result: its folder under docs/data, the command that made it, where it was flown."""

    folder: str
    command: str
    where: str

    def rerun(self, root: Path) -> None:
        """Fly it again into its folder, keeping the rows and the configuration (not the trajectories), by
        the command itself (the CLI stands above the experiments: it is run, not imported)."""
        out = root / self.folder
        args = shlex.split(self.command)[1:] + ["--out", str(out), "--quiet"]
        if subprocess.run([sys.executable, "-m", "glintguard_sim.cli", *args]).returncode != 0:
            raise SystemExit(f"results_doc: {self.command} failed")
        for bulky in ("trajectories", "scenarios", "traces", "plots", "flights"):
            shutil.rmtree(out / bulky, ignore_errors=True)

    def runs(self, root: Path) -> list[dict[str, str]]:
        with (root / self.folder / "runs.csv").open(newline="") as fh:
            return list(csv.DictReader(fh))


SIM = "our simulator (the vehicle calibrated against the ArduPilot SITL)"
CAMPAIGN = Result("results/campaign", "glintguard campaign --scenario dense,sparse --runs 50 --seed 0", SIM)
PERCEPTION = {p: Result(f"results/physical-{p}", f"glintguard campaign --scenario physical --algorithms ifds_mpc "
                        f"--perception {p} --runs 50 --seed 500", SIM) for p in ("world", "camera", "image")}
# the camera's footprint again on seeds no change was traced or tuned on (two 500–549 failures were traced)
FRESH = Result("results/physical-camera-fresh", "glintguard campaign --scenario physical --algorithms ifds_mpc "
               "--perception camera --runs 50 --seed 600", SIM)
# seeds no change was traced or tuned on (600–649 were, for the clouds' drift)
UNSEEN = {p: Result(f"results/physical-{p}-unseen", f"glintguard campaign --scenario physical --algorithms ifds_mpc "
                    f"--perception {p} --runs 50 --seed 650", SIM) for p in ("camera", "image")}
ABLATION = Result("results/dfaa-ablation", "glintguard dfaa-ablation --runs 50 --seed 0", SIM)
REAL = "the real ArduPilot Copter SITL and PX4 SITL (SIH) of ../shared/sitl"
SITL = Result("sitl-campaign", "glintguard sitl-campaign --scenario dense,physical --runs 5 --seed 200", REAL)
# both families again with the exit rule (the planner before the survival map), 10 unseen seeds per condition
SITL_CURRENT = {f: Result(f"sitl-validation/{f}-exit-rule", f"glintguard sitl-campaign --scenario {f} --runs 10 "
                          f"--seed {seed}", REAL) for f, seed in (("dense", 560), ("physical", 550))}
# the physical seeds of SITL_CURRENT that failed (552, 555) and their neighbours, with the survival map
SITL_MAP = Result("sitl-validation/physical-survival-map", "glintguard sitl-campaign --scenario physical --runs 4 "
                  "--seed 552", REAL)
# the current planner on camera masks (the clouds' drift), physical seeds SITL_CURRENT flew on the world raster
SITL_CAMERA = Result("sitl-validation/physical-camera", "glintguard sitl-campaign --scenario physical --perception "
                     "camera --runs 4 --seed 550", REAL)
PERCEPTION_NAMES = {"world": "the whole river's raster", "camera": "the camera's footprint (a perfect detector)",
                    "image": "shadows segmented from rendered camera frames"}


def _group(rows: list[dict], *keys: str) -> dict[tuple, list[dict]]:
    """The rows by their values of ``keys``, in the order first seen (algorithms as ALGORITHM_NAMES lists)."""
    out: dict[tuple, list[dict]] = {}
    order = list(ALGORITHM_NAMES)
    for r in sorted(rows, key=lambda r: order.index(r["algorithm"]) if r.get("algorithm") in order else 0):
        out.setdefault(tuple(r[k] for k in keys), []).append(r)
    return out


def _col(rows: list[dict], name: str) -> np.ndarray:
    return np.array([float(r[name]) for r in rows])


def _seeds(rows: list[dict]) -> int:
    return len({r["seed"] for r in rows})


def _sitl_summary(family: str, rows: list[dict]) -> str:
    """One real-SITL campaign in a phrase: successes, seeds, the worst clearance."""
    return (f"{family} {int(_col(rows, 'success').sum())} of {len(rows)} ({_seeds(rows)} seeds), worst clearance "
            f"{_col(rows, 'min_obstacle_distance_m').min():.1f} m")


def _pct(rows: list[dict], name: str) -> str:
    return f"{100.0 * _col(rows, name).mean():.0f} %"


def _table(header: list[str], lines: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(line) + " |" for line in lines), ""]


def _flight_cells(rows: list[dict]) -> list[str]:
    d = _col(rows, "min_obstacle_distance_m")
    smooth = _col(rows, "smoothness")
    return [_pct(rows, "success"), _pct(rows, "collided"), f"{_col(rows, 'path_length_m').mean():.0f} m",
            f"{smooth.mean():.2f}", f"{np.median(smooth):.2f}", f"{d.mean():.1f} m", f"{d.min():.1f} m"]


FLIGHT_HEADER = ["success", "entered a shadow", "path length", "smoothness S", "(median)",
                 "min distance to shadow (mean)", "(worst)"]


def campaign_tables(root: Path) -> list[str]:
    lines = []
    for (family,), rows in _group(CAMPAIGN.runs(root), "scenario").items():
        by_algorithm = _group(rows, "algorithm")
        lines += [f"**{family}**, {len(next(iter(by_algorithm.values())))} seeds:", ""]
        lines += _table(["", *FLIGHT_HEADER, "coverage ratio", "effective data", "cycle (mean)"],
                        [[ALGORITHM_NAMES.get(a, a), *_flight_cells(rs),
                          f"{_col(rs, 'mean_coverage_ratio').mean():.3f}",
                          f"{_col(rs, 'effective_data_mpx_s').mean():.3f} Mpx/s",
                          f"{_col(rs, 'mean_step_ms').mean():.2f} ms"] for (a,), rs in by_algorithm.items()])
    return lines + ["*The cycle is the planner's mean computation time per 10 Hz step, on this 2-core machine with "
                    "two flights at once.*", ""]


def perception_table(root: Path) -> list[str]:
    rows = [[f"{PERCEPTION_NAMES[p]}, seeds 500–549", *_flight_cells(r.runs(root))] for p, r in PERCEPTION.items()]
    rows.append([f"{PERCEPTION_NAMES['camera']}, fresh seeds 600–649", *_flight_cells(FRESH.runs(root))])
    rows += [[f"{PERCEPTION_NAMES[p]}, unseen seeds 650–699", *_flight_cells(r.runs(root))] for p, r in UNSEEN.items()]
    return _table(["IFDS + MPC + DFAA perceives", *FLIGHT_HEADER], rows)


def ablation_table(root: Path) -> list[str]:
    by_mode = _group(ABLATION.runs(root), "dfaa")
    rows = []
    for (mode,), rs in sorted(by_mode.items(), reverse=True):
        rows.append(["DFAA" if mode in ("1", "True") else "fixed altitude", _pct(rs, "success"),
                     f"{_col(rs, 'min_altitude_m').mean():.1f} m", f"{_col(rs, 'min_gsd_cm').mean():.1f} cm/px",
                     f"{_col(rs, 'effective_data_mpx_s').mean():.3f} Mpx/s"])
    return _table(["narrow family", "success", "lowest altitude", "finest GSD", "effective data"], rows)


def ablation_gain_pct(root: Path) -> float:
    by_mode = {mode: _col(rs, "effective_data_mpx_s").mean() for (mode,), rs in _group(ABLATION.runs(root),
                                                                                          "dfaa").items()}
    on = next(v for k, v in by_mode.items() if k in ("1", "True"))
    off = next(v for k, v in by_mode.items() if k not in ("1", "True"))
    return 100.0 * (on / off - 1.0)


def sitl_table(root: Path, result: Result = SITL) -> list[str]:
    rows = []
    for (scenario, autopilot, condition), rs in _group(result.runs(root), "scenario", "autopilot",
                                                       "condition").items():
        rows.append([scenario, f"{autopilot} {condition}", f"{int(_col(rs, 'success').sum())} of {len(rs)}",
                     f"{_col(rs, 'min_obstacle_distance_m').min():.1f} m",
                     f"{int(_col(rs, 'sim_success').sum())} of {len(rs)}"])
    return _table(["family", "autopilot", "reached the goal, no shadow entered", "worst clearance",
                   "the calibrated simulation of the same seeds"], rows)


def sitl_budget(root: Path) -> str:
    """The real SITLs' flight times against the calibrated simulation and the margins their measured tracking
    error asks for (``sitl-campaign``'s summary.csv, ``tracking-budget``'s margins.json)."""
    with open(root / SITL.folder / "summary.csv", newline="") as f:
        groups = list(csv.DictReader(f))
    within, runs = (sum(int(g[k]) for g in groups) for k in ("within_20pct", "runs"))
    m = json.loads((root / SITL.folder / "margins.json").read_text())
    ap, px = m["ardupilot calm"], m["px4 calm"]
    low, high = sorted((ap["safety_margin_m"], px["safety_margin_m"]))
    rlow, rhigh = sorted((ap["replan_distance_m"], px["replan_distance_m"]))
    return (f"The flight time was within 20 % of the calibrated simulation in {within} of {runs}. The autopilots' "
            f"measured cross-track tracking error (99th percentile {ap['cross_track_m']:.1f} m ArduPilot calm, "
            f"{px['cross_track_m']:.1f} m PX4) asks for a {low:.1f}–{high:.1f} m safety margin and a "
            f"{rlow:.1f}–{rhigh:.1f} m re-anchor distance ([docs/bridge.md](docs/bridge.md)).")


def _source(result: Result) -> str:
    return f"*{result.where}: `{result.command} --out docs/data/{result.folder}`.*"


def results_md(root: Path = DATA) -> str:
    parts = ["# Measured results", "",
             "<!-- generated by `make docs` (glintguard_sim.experiments.results_doc) from docs/data: do not edit -->",
             "",
             "The current tables, computed from the per-seed rows committed in docs/data, each made by the "
             "command under it. **Real SITL** is the ArduPilot Copter SITL or the PX4 SITL (SIH) of "
             "`../shared/sitl`; everything else is our simulator. Metrics: [metrics.md](metrics.md); the "
             "baselines' tuning: [baselines.md](baselines.md). The dated measurements that led here, with the "
             "failures and what was tried, are in [history/](history/).", "",
             "## The campaign: dense and sparse families, three algorithms", "", _source(CAMPAIGN), "",
             *campaign_tables(root),
             "## What the planner perceives: the physical family (tree and cloud shadows under a real sun)", "",
             *(f"{_source(r)}  " for r in (*PERCEPTION.values(), FRESH, *UNSEEN.values())), "",
             "Seeds 502 and 539 of 500–549 were traced to build the survival map, and the camera's failures 516, "
             "527 and 536 of 500–549 and 637 of 600–649 to build the clouds' drift (docs/design.md); no change "
             "was traced or tuned on 650–699. A flight that stops to turn back costs S about 100 (a velocity through "
             "zero), hence the median beside the mean.", "", *perception_table(root),
             "## DFAA: lowering the altitude in a narrow channel", "", _source(ABLATION), "",
             *ablation_table(root), f"DFAA gains **{ablation_gain_pct(root):+.0f} %** effective data (valid water "
             "pixels per second) over the fixed-altitude flight.", "",
             "## Against the real autopilots", "", _source(SITL), "", *sitl_table(root),
             "Both families again with the exit rule (the planner before the survival map), on further unseen "
             "seeds:", "",
             *(line for r in SITL_CURRENT.values() for line in (_source(r), "", *sitl_table(root, r))),
             "The current planner (the survival map) on the physical seeds that failed above and their "
             "neighbours:", "", _source(SITL_MAP), "", *sitl_table(root, SITL_MAP),
             "The current planner in the camera's footprint (the clouds' drift), as a real flight perceives:", "",
             _source(SITL_CAMERA), "", *sitl_table(root, SITL_CAMERA)]
    return "\n".join(parts)


def readme_block(root: Path = DATA) -> str:
    camp = _group(CAMPAIGN.runs(root), "scenario", "algorithm")
    dense = {a: rs for (f, a), rs in camp.items() if f == "dense"}
    perception = {p: r.runs(root) for p, r in PERCEPTION.items()}
    sitl = SITL.runs(root)
    current = "; ".join(_sitl_summary(family, r.runs(root)) for family, r in SITL_CURRENT.items())
    lines = [BEGIN, f"**In {SIM}** (`make campaign`), the dense family, {len(dense['ifds_mpc'])} seeds:", "",
             *_table(["", *FLIGHT_HEADER],
                     [[ALGORITHM_NAMES.get(a, a), *_flight_cells(rs)] for a, rs in dense.items()]),
             f"On the `physical` family (seeds 500–549, shadows seen only through the shadow predictor) IFDS + "
             f"MPC + DFAA reaches the goal without entering a shadow in {_pct(perception['world'], 'success')} of "
             f"flights on the whole river's raster, {_pct(perception['camera'], 'success')} in the camera's "
             f"footprint and {_pct(perception['image'], 'success')} on shadows segmented from camera frames; in the "
             f"camera's footprint on 50 fresh seeds, {_pct(FRESH.runs(root), 'success')}; on 50 seeds no change "
             f"was traced or tuned on, {_pct(UNSEEN['camera'].runs(root), 'success')} in the camera's footprint and "
             f"{_pct(UNSEEN['image'].runs(root), 'success')} on segmented frames. DFAA "
             f"gains {ablation_gain_pct(root):+.0f} % effective data in the narrow family. **On the real "
             f"SITLs** (ArduPilot calm and in wind, PX4 calm): {int(_col(sitl, 'success').sum())} of {len(sitl)} "
             f"dense and physical missions. {sitl_budget(root)} With the exit rule, on further unseen seeds: "
             f"{current}; with the survival map, the current planner, on the physical seeds that failed there "
             f"and their neighbours: {_sitl_summary('physical', SITL_MAP.runs(root))}; in the camera's footprint: "
             f"{_sitl_summary('physical', SITL_CAMERA.runs(root))}. Every table: "
             f"[docs/results.md](docs/results.md).",
             END]
    return "\n".join(lines)


def with_block(readme: str, block: str) -> str:
    """``readme`` with its generated block replaced by ``block``."""
    if BEGIN not in readme or END not in readme:
        raise ValueError(f"README has no {BEGIN} … {END} block")
    head, rest = readme.split(BEGIN, 1)
    return head + block + rest.split(END, 1)[1]


def main(argv: list[str] | None = None) -> None:
    """``README.md docs/results.md``: rewrite both from docs/data; ``--rerun [FOLDER ...]``: fly the simulated
    results again first (all, or those named; the real-SITL campaign is ``make sitl-campaign``'s)."""
    args = sys.argv[1:] if argv is None else argv
    if args and args[0] == "--rerun":
        for result in (CAMPAIGN, *PERCEPTION.values(), FRESH, *UNSEEN.values(), ABLATION):
            if len(args) == 1 or result.folder in args[1:]:
                result.rerun(DATA)
        return
    if len(args) != 2:
        raise SystemExit("usage: python -m glintguard_sim.experiments.results_doc README.md docs/results.md | "
                         "--rerun [FOLDER ...]")
    readme, results = map(Path, args)
    readme.write_text(with_block(readme.read_text(), readme_block()))
    results.write_text(results_md())

if __name__ == "__main__":
    main()
