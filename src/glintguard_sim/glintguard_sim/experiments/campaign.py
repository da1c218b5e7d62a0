"""Monte Carlo campaigns: (family, seed) × algorithm flights in worker processes, and their tables.

Results depend only on (family, seed, algorithm, configuration): each job
builds its scenario from its seed, the noise generator is seeded from the
scenario, and rows are sorted before they are written, so ``--workers`` never
changes a number (except the measured step times).
"""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from glintguard_sim.flight.closed_loop import ALGORITHMS, SimConfig, run_episode
from glintguard_sim.world.coverage import WaterRaster
from glintguard_sim.world.scenario import Scenario, generate

RUN_COLUMNS = ("scenario", "seed", "algorithm", "success", "collided", "reached_goal", "path_length_m",
               "smoothness", "min_obstacle_distance_m", "mean_coverage_ratio", "peak_effective_coverage_m2",
               "mean_effective_coverage_m2", "flight_time_s", "path_cost", "fallback_steps", "mean_step_ms",
               "p95_step_ms", "min_altitude_m", "min_gsd_cm", "mean_gsd_cm", "effective_data_mpx_s",
               "dfaa_active_s")
SUMMARY_COLUMNS = ("scenario", "algorithm", "runs", "success_rate_pct", "collision_rate_pct", "path_length_m",
                   "smoothness", "min_obstacle_distance_m", "mean_coverage_ratio", "peak_effective_coverage_m2",
                   "mean_effective_coverage_m2", "path_cost", "mean_step_ms", "p95_step_ms", "min_altitude_m",
                   "mean_gsd_cm", "effective_data_mpx_s")
TRAJECTORY_HEADER = "t,x,y,z,vx,vy,vz,yaw,pitch"


@dataclass(frozen=True)
class Job:
    family: str
    seed: int
    algorithms: tuple[str, ...]
    config: SimConfig


@dataclass
class SeedResult:
    scenario: Scenario
    rows: list[dict]
    trajectories: dict[str, np.ndarray]
    altitude_traces: dict[str, np.ndarray]  # Episode.altitude_trace per algorithm


def run_seed(job: Job) -> SeedResult:
    """Every algorithm on one scenario (the water raster is built once and shared)."""
    scenario = generate(job.family, job.seed, job.config.envelope.cruise_speed)
    water = WaterRaster.from_river(scenario.river)
    rows, trajectories, traces = [], {}, {}
    for algorithm in job.algorithms:
        episode = run_episode(scenario, algorithm, job.config)
        covered = episode.coverage(water)
        row = {"scenario": job.family, "seed": job.seed, "algorithm": algorithm}
        row.update(episode.metrics(water, covered))
        rows.append(row)
        trajectories[algorithm] = episode.trajectory_rows()
        traces[algorithm] = episode.altitude_trace(covered[1])
    return SeedResult(scenario, rows, trajectories, traces)


def run_jobs(jobs: list[Job], workers: int = 1, progress: bool = True, on_result=None,
             scheduler: str | None = None) -> list[SeedResult]:
    """Run jobs in this process (``workers`` ≤ 1), in ``workers`` local processes, or, with a
    ``scheduler`` address (tcp://HOST:8786), as tasks on that dask.distributed cluster; results in job
    order. ``on_result`` sees each result as it arrives (job order, except on a cluster: as finished), so
    what finished is saved even if the run is cut short. On a cluster a task whose worker is lost is
    rerun on another (the scheduler's ``allowed-failures``)."""
    bar = tqdm(total=len(jobs), desc="flights", unit="seed", disable=not progress, leave=False)
    results: list[SeedResult | None] = [None] * len(jobs)

    def arrived(i: int, result: SeedResult) -> None:
        results[i] = result
        on_result and on_result(result)
        bar.update()

    if scheduler is not None:
        from distributed import Client, as_completed  # only where a cluster is used

        with Client(scheduler) as client:
            futures = client.map(run_seed, jobs, pure=False)
            index = {f.key: i for i, f in enumerate(futures)}
            for future in as_completed(futures):
                arrived(index[future.key], future.result())
    elif workers <= 1:
        for i, job in enumerate(jobs):
            arrived(i, run_seed(job))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for i, result in enumerate(pool.map(run_seed, jobs, chunksize=1)):
                arrived(i, result)
    bar.close()
    return [r for r in results if r is not None]


def default_workers() -> int:
    return max(1, min(2, os.cpu_count() or 1))


def summarise(rows: Iterable[dict]) -> list[dict]:
    """Means per (scenario, algorithm): the paper's Table 2 layout."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["scenario"], row["algorithm"]), []).append(row)
    order = {a: i for i, a in enumerate(ALGORITHMS)}
    out = []
    for (scenario, algorithm), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], order.get(kv[0][1], 99))):
        means = {k: float(np.mean([r[k] for r in rs])) for k in ("success", "collided") + SUMMARY_COLUMNS[5:]}
        out.append({
            "scenario": scenario, "algorithm": algorithm, "runs": len(rs),
            "success_rate_pct": 100.0 * means.pop("success"), "collision_rate_pct": 100.0 * means.pop("collided"),
            **means,
        })
    return out


def write_csv(path: Path, rows: list[dict], columns: tuple[str, ...]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _fmt(row[k]) for k in columns})


def _fmt(value):
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, float):
        return f"{value:.6g}"
    return value


def summary_markdown(summary: list[dict]) -> str:
    """Table 2 of the paper, one block per scenario family."""
    lines = []
    for scenario in dict.fromkeys(r["scenario"] for r in summary):
        lines += [f"### {scenario} ({next(r['runs'] for r in summary if r['scenario'] == scenario)} seeds)", "",
                  "| Algorithm | Success Rate (%) | Avg Path Length (m) | Smoothness (S) | Min Obs Dist (m) "
                  "| Mean coverage ratio | Peak eff. coverage (m²) | Mean step (ms) |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in (r for r in summary if r["scenario"] == scenario):
            lines.append(f"| {r['algorithm']} | {r['success_rate_pct']:.1f} | {r['path_length_m']:.1f} "
                         f"| {r['smoothness']:.2f} | {r['min_obstacle_distance_m']:.2f} "
                         f"| {r['mean_coverage_ratio']:.3f} | {r['peak_effective_coverage_m2']:.0f} "
                         f"| {r['mean_step_ms']:.2f} |")
        lines.append("")
    return "\n".join(lines)


def save_seed(out: Path, result: SeedResult, mixed_families: bool = False) -> None:
    """scenarios/<seed>.json and trajectories/<algorithm>_<seed>.csv; when one campaign
    mixes families, <seed> is written <family>_<seed>."""
    sc = result.scenario
    name = f"{sc.family}_{sc.seed}" if mixed_families else str(sc.seed)
    (out / "scenarios").mkdir(parents=True, exist_ok=True)
    (out / "trajectories").mkdir(parents=True, exist_ok=True)
    sc.save(out / "scenarios" / f"{name}.json")
    for algorithm, traj in result.trajectories.items():
        np.savetxt(out / "trajectories" / f"{algorithm}_{name}.csv", traj, delimiter=",",
                   header=TRAJECTORY_HEADER, comments="", fmt="%.6g")
