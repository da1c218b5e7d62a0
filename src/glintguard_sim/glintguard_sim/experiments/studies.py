"""The experiments behind the CLI: campaign, horizon sweep, noise sweep (paper §4.2), DFAA ablation (§4.3)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from glintguard_sim.experiments import plots
from glintguard_sim.experiments.campaign import (
    RUN_COLUMNS,
    SUMMARY_COLUMNS,
    Job,
    run_jobs,
    save_seed,
    summarise,
    summary_markdown,
    write_csv,
)
from glintguard_sim.flight.closed_loop import SimConfig
from glintguard_sim.world.narrow import narrow_section


def campaign(families: list[str], seeds: list[int], algorithms: tuple[str, ...], cfg: SimConfig,
             workers: int, out: Path, progress: bool = True, scheduler: str | None = None) -> list[dict]:
    """runs.csv, summary.csv, summary.md, scenarios/, trajectories/ and plots/ in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    plot_dir = out / "plots"
    plot_dir.mkdir(exist_ok=True)
    mixed = len(families) > 1
    jobs = [Job(f, s, algorithms, cfg) for f in families for s in seeds]
    shown = {(f, seeds[0]) for f in families} if seeds else set()  # plots of each family's first seed

    def arrived(result) -> None:  # saved at once; plotted while the other seeds fly
        save_seed(out, result, mixed)
        sc = result.scenario
        if (sc.family, sc.seed) in shown:
            tag = f"{sc.family}_seed{sc.seed}"
            plots.top_view(sc, result.trajectories, plot_dir / f"top_view_{tag}.png")
            plots.view_3d(sc, result.trajectories, plot_dir / f"trajectories_3d_{tag}.png")
            plots.coverage_plot(sc, result.trajectories, cfg.camera, plot_dir / f"coverage_{tag}.png")

    results = run_jobs(jobs, workers, progress, on_result=arrived, scheduler=scheduler)
    rows = sorted((r for res in results for r in res.rows), key=lambda r: (r["scenario"], r["seed"], r["algorithm"]))
    summary = summarise(rows)
    write_csv(out / "runs.csv", rows, RUN_COLUMNS)
    write_csv(out / "summary.csv", summary, SUMMARY_COLUMNS)
    (out / "summary.md").write_text(summary_markdown(summary))
    (out / "config.json").write_text(json.dumps({"families": families, "seeds": seeds, "algorithms": algorithms,
                                                 "workers": workers, "scheduler": scheduler, "config": repr(cfg)},
                                                indent=1))
    plots.summary_bars(summary, plot_dir / "summary.png")
    return summary


def horizon_sweep(horizons: list[int], family: str, seeds: list[int], cfg: SimConfig, workers: int,
                  out: Path, progress: bool = True, scheduler: str | None = None) -> list[dict]:
    """IFDS+MPC at each N: total path cost and step time (paper Fig. 12)."""
    rows, table = [], []
    for n in horizons:
        cfg_n = replace(cfg, mpc=replace(cfg.mpc, horizon=n))
        res = run_jobs([Job(family, s, ("ifds_mpc",), cfg_n) for s in seeds], workers, progress,
                       scheduler=scheduler)
        runs = [dict(r, horizon=n) for x in res for r in x.rows]
        rows += runs
        (s,) = summarise(runs)
        table.append(dict(s, horizon=n, path_cost=sum(r["path_cost"] for r in runs) / len(runs)))
    cols = ("horizon",) + SUMMARY_COLUMNS
    write_csv(out / "summary.csv", table, cols)
    write_csv(out / "runs.csv", rows, ("horizon",) + RUN_COLUMNS)
    (out / "plots").mkdir(parents=True, exist_ok=True)
    plots.horizon_plot(table, out / "plots" / "horizon_sweep.png")
    return table


def noise_sweep(sigmas: list[float], family: str, seeds: list[int], algorithms: tuple[str, ...],
                cfg: SimConfig, workers: int, out: Path, progress: bool = True,
                scheduler: str | None = None) -> list[dict]:
    """Every algorithm at each perception-noise σ on the obstacle centres (paper §4.4)."""
    rows, table = [], []
    for sigma in sigmas:
        res = run_jobs([Job(family, s, algorithms, replace(cfg, noise_sigma_m=sigma)) for s in seeds],
                       workers, progress, scheduler=scheduler)
        runs = [dict(r, noise_sigma_m=sigma) for x in res for r in x.rows]
        rows += runs
        table += [dict(s, noise_sigma_m=sigma) for s in summarise(runs)]
    write_csv(out / "summary.csv", table, ("noise_sigma_m",) + SUMMARY_COLUMNS)
    write_csv(out / "runs.csv", rows, ("noise_sigma_m",) + RUN_COLUMNS)
    (out / "plots").mkdir(parents=True, exist_ok=True)
    plots.sweep_plot(table, "noise_sigma_m", "perception noise σ on obstacle centres [m]",
                     out / "plots" / "noise_sweep.png")
    return table


ABLATION_COLUMNS = ("dfaa", "runs", "success_rate", "min_altitude_m", "min_gsd_cm", "mean_gsd_cm",
                    "effective_data_gain_pct", "effective_data_mpx_s", "mean_coverage_ratio",
                    "mean_effective_coverage_m2", "narrow_min_altitude_m", "after_max_altitude_m",
                    "seeds_with_gain_below_0", "median_seed_gain_pct", "min_seed_gain_pct")
TRACE_HEADER = "t,z,target_altitude_m,dfaa_active,w_eff_m,swath_m,gsd_cm,valid_ratio"


def _narrow_passage(trajectory: np.ndarray, scenario) -> dict:
    """Lowest altitude inside the narrow channel, highest after it (once 40 m past its end),
    and the time span spent inside."""
    s = scenario.river.project(trajectory[:, 1:4]).s
    lo, hi = narrow_section(scenario.river)
    inside, after = (s >= lo) & (s <= hi), s > hi + 40.0
    t = trajectory[inside, 0]
    return {"narrow_min_altitude_m": float(trajectory[inside, 3].min()) if inside.any() else float("nan"),
            "after_max_altitude_m": float(trajectory[after, 3].max()) if after.any() else float("nan"),
            "span": (float(t.min()), float(t.max())) if t.size else (float("nan"),) * 2}


def dfaa_ablation(family: str, seeds: list[int], cfg: SimConfig, workers: int, out: Path,
                  progress: bool = True, scheduler: str | None = None) -> list[dict]:
    """IFDS+MPC with and without DFAA on the same seeds (paper §4.3, Fig. 13): summary.csv,
    runs.csv, traces/<dfaa|fixed>_<seed>.csv and plots/dfaa_seed<first>.png."""
    modes = {True: replace(cfg, dfaa=True), False: replace(cfg, dfaa=False)}
    runs: dict[bool, list[dict]] = {}
    first: dict[bool, object] = {}
    (out / "traces").mkdir(parents=True, exist_ok=True)
    for mode, cfg_m in modes.items():
        results = run_jobs([Job(family, s, ("ifds_mpc",), cfg_m) for s in seeds], workers, progress,
                           scheduler=scheduler)
        runs[mode] = []
        for res in results:
            (row,) = res.rows
            trace = res.altitude_traces["ifds_mpc"]
            passage = _narrow_passage(res.trajectories["ifds_mpc"], res.scenario)
            runs[mode].append(dict(row, dfaa=mode, **passage))
            np.savetxt(out / "traces" / f"{'dfaa' if mode else 'fixed'}_{res.scenario.seed}.csv", trace,
                       delimiter=",", header=TRACE_HEADER, comments="", fmt="%.6g")
            first.setdefault(mode, (res.scenario.seed, trace, passage["span"]))
    fixed = np.array([r["effective_data_mpx_s"] for r in runs[False]])
    table = []
    for mode in (True, False):
        rs = runs[mode]
        data = np.array([r["effective_data_mpx_s"] for r in rs])
        seed_gain = 100.0 * (data / fixed - 1.0)
        table.append({
            "dfaa": mode, "runs": len(rs), "success_rate": float(np.mean([r["success"] for r in rs])),
            **{k: float(np.nanmean([r[k] for r in rs])) for k in
               ("min_altitude_m", "min_gsd_cm", "mean_gsd_cm", "effective_data_mpx_s", "mean_coverage_ratio",
                "mean_effective_coverage_m2", "narrow_min_altitude_m", "after_max_altitude_m")},
            "effective_data_gain_pct": 100.0 * (data.sum() / fixed.sum() - 1.0),
            "seeds_with_gain_below_0": int(np.sum(seed_gain < 0)),
            "median_seed_gain_pct": float(np.median(seed_gain)), "min_seed_gain_pct": float(seed_gain.min()),
        })
    write_csv(out / "summary.csv", table, ABLATION_COLUMNS)
    write_csv(out / "runs.csv", runs[True] + runs[False],
              ("dfaa",) + RUN_COLUMNS + ("narrow_min_altitude_m", "after_max_altitude_m"))
    (out / "plots").mkdir(parents=True, exist_ok=True)
    seed, trace, span = first[True]
    plots.dfaa_traces(trace, first[False][1], cfg.dfaa_config.guidance.threshold_m, span,
                      out / "plots" / f"dfaa_seed{seed}.png")
    return table
