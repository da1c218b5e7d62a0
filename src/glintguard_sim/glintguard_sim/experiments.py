"""The experiments behind the CLI: campaign, horizon sweep, noise sweep (paper §4.2)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from glintguard_sim import plots
from glintguard_sim.campaign import (
    RUN_COLUMNS,
    SUMMARY_COLUMNS,
    Job,
    run_jobs,
    save_seed,
    summarise,
    summary_markdown,
    write_csv,
)
from glintguard_sim.closed_loop import SimConfig


def campaign(families: list[str], seeds: list[int], algorithms: tuple[str, ...], cfg: SimConfig,
             workers: int, out: Path, progress: bool = True) -> list[dict]:
    """runs.csv, summary.csv, summary.md, scenarios/, trajectories/ and plots/ in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    mixed = len(families) > 1
    jobs = [Job(f, s, algorithms, cfg) for f in families for s in seeds]
    first: dict[str, object] = {}

    def keep(result) -> None:
        save_seed(out, result, mixed)
        first.setdefault(result.scenario.family, result)

    results = run_jobs(jobs, workers, progress, on_result=keep)
    rows = sorted((r for res in results for r in res.rows), key=lambda r: (r["scenario"], r["seed"], r["algorithm"]))
    summary = summarise(rows)
    write_csv(out / "runs.csv", rows, RUN_COLUMNS)
    write_csv(out / "summary.csv", summary, SUMMARY_COLUMNS)
    (out / "summary.md").write_text(summary_markdown(summary))
    (out / "config.json").write_text(json.dumps({"families": families, "seeds": seeds, "algorithms": algorithms,
                                                 "workers": workers, "config": repr(cfg)}, indent=1))
    plot_dir = out / "plots"
    plot_dir.mkdir(exist_ok=True)
    for fam, res in first.items():
        tag = f"{fam}_seed{res.scenario.seed}"
        plots.top_view(res.scenario, res.trajectories, plot_dir / f"top_view_{tag}.png")
        plots.view_3d(res.scenario, res.trajectories, plot_dir / f"trajectories_3d_{tag}.png")
        plots.coverage_plot(res.scenario, res.trajectories, cfg.camera, plot_dir / f"coverage_{tag}.png")
    plots.summary_bars(summary, plot_dir / "summary.png")
    return summary


def horizon_sweep(horizons: list[int], family: str, seeds: list[int], cfg: SimConfig, workers: int,
                  out: Path, progress: bool = True) -> list[dict]:
    """IFDS+MPC at each N: total path cost and step time (paper Fig. 12)."""
    rows, table = [], []
    for n in horizons:
        cfg_n = replace(cfg, mpc=replace(cfg.mpc, horizon=n))
        res = run_jobs([Job(family, s, ("ifds_mpc",), cfg_n) for s in seeds], workers, progress)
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
                cfg: SimConfig, workers: int, out: Path, progress: bool = True) -> list[dict]:
    """Every algorithm at each perception-noise σ on the obstacle centres (paper §4.4)."""
    rows, table = [], []
    for sigma in sigmas:
        res = run_jobs([Job(family, s, algorithms, replace(cfg, noise_sigma_m=sigma)) for s in seeds],
                       workers, progress)
        runs = [dict(r, noise_sigma_m=sigma) for x in res for r in x.rows]
        rows += runs
        table += [dict(s, noise_sigma_m=sigma) for s in summarise(runs)]
    write_csv(out / "summary.csv", table, ("noise_sigma_m",) + SUMMARY_COLUMNS)
    write_csv(out / "runs.csv", rows, ("noise_sigma_m",) + RUN_COLUMNS)
    (out / "plots").mkdir(parents=True, exist_ok=True)
    plots.sweep_plot(table, "noise_sigma_m", "perception noise σ on obstacle centres [m]",
                     out / "plots" / "noise_sweep.png")
    return table
