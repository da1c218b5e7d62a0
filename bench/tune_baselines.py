"""Grid search for the baselines' best honest tuning (docs/baselines.md).

Tuning seeds 1000–1019 of the dense and sparse families, disjoint from the
evaluation seeds (0–49). Objective: highest success rate over both families,
ties broken by the lower mean smoothness S; a PID must track the centerline
(lateral time constant ≤ 20 s); the field stage keeps only settings within 2 % of the best coverage
ratio. Prints one line per setting and the winner. Stages: `pid` (coarse grid), `pid-fine` (around
the coarse winner), `ifds`, `mpc` (the planner's grid), `field` (the reference flow's gains, shared by
IFDS+MPC and IFDS-only). `make tune` runs them all (about 40 minutes on 2 cores);
`python bench/tune_baselines.py pid-fine` one.
`--scheduler tcp://HOST:8786` (`make tune SCHEDULER=...`) runs the flights on a dask.distributed
cluster (docs/campaigns.md).
"""

from __future__ import annotations

import argparse
import itertools
from dataclasses import replace

import numpy as np

from glintguard_sim.experiments.campaign import Job, default_workers, run_jobs
from glintguard_sim.flight.closed_loop import SimConfig
from ifds_planner.baselines import IFDSConfig, PIDConfig
from ifds_planner.mpc import MPCConfig

SEEDS = range(1000, 1020)
FAMILIES = ("dense", "sparse")
MAX_LATERAL_TAU_S = 20.0
COVERAGE_FLOOR = 0.98  # the field stage: within 2 % of the best setting's coverage ratio
SCHEDULER: list[str | None] = [None]  # set from --scheduler in main()


def evaluate(algorithm: str, cfg: SimConfig) -> tuple[float, float, float]:
    """Success rate, mean S and mean coverage ratio over the tuning flights."""
    jobs = [Job(f, s, (algorithm,), cfg) for f in FAMILIES for s in SEEDS]
    rows = [r for res in run_jobs(jobs, default_workers(), progress=False, scheduler=SCHEDULER[0]) for r in res.rows]
    return tuple(float(np.mean([r[k] for r in rows])) for k in ("success", "smoothness", "mean_coverage_ratio"))


def tracks_the_centerline(cfg: SimConfig) -> bool:
    """The PID must be a centerline tracker: its lateral loop's time constant 1/(V0·Kp) at
    most ``MAX_LATERAL_TAU_S`` (success and S alone reward Kp → 0, drifting with the flow)."""
    return cfg.pid.kp * cfg.envelope.cruise_speed * MAX_LATERAL_TAU_S >= 1.0 - 1e-9


def search(algorithm: str, settings: list[SimConfig], describe, eligible=lambda cfg: True,
           coverage_floor: float = 0.0) -> SimConfig:
    """The eligible setting with the highest success, then the lowest S; with ``coverage_floor``, only
    settings whose coverage ratio is at least that fraction of the best setting's are eligible (a
    smoother flight that leaves the water is not a better survey)."""
    results = []
    for cfg in settings:
        success, smooth, coverage = evaluate(algorithm, cfg)
        results.append((cfg, success, smooth, coverage))
        note = "" if eligible(cfg) else " (not eligible: does not track the centerline)"
        print(f"{algorithm} {describe(cfg)} success={100 * success:.1f}% S={smooth:.2f} coverage={coverage:.3f}{note}",
              flush=True)
    floor = coverage_floor * max(r[3] for r in results)
    scored = [(-success, smooth, describe(cfg), cfg) for cfg, success, smooth, coverage in results
              if eligible(cfg) and coverage >= floor]
    best = min(scored, key=lambda s: s[:2])
    print(f"BEST {algorithm}: {best[2]} success={-100 * best[0]:.1f}% S={best[1]:.2f}"
          + (f" (coverage ≥ {floor:.3f})" if coverage_floor else ""), flush=True)
    return best[3]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("stages", nargs="*", default=["pid", "pid-fine", "ifds", "mpc", "field"],
                        choices=["pid", "pid-fine", "ifds", "mpc", "field"])
    parser.add_argument("--scheduler", default=None, help="dask.distributed scheduler address (tcp://HOST:8786)")
    args = parser.parse_args()
    SCHEDULER[0] = args.scheduler
    base = SimConfig()
    which = args.stages
    if "pid-fine" in which:  # around the coarse winner on the calibrated vehicle (kp 0.01, warning 30, gain 0.6)
        grid = itertools.product((0.0075, 0.01, 0.015), (25.0, 30.0, 35.0), (0.4, 0.6, 0.8))
        settings = [replace(base, pid=PIDConfig(kp=kp, ki=0.0, kd=0.0, warning_range_m=wr, avoid_gain=ag))
                    for kp, wr, ag in grid]
        search("pid", settings, lambda c: f"kp={c.pid.kp} ki={c.pid.ki} kd={c.pid.kd} "
                                          f"warning={c.pid.warning_range_m} avoid_gain={c.pid.avoid_gain}",
               tracks_the_centerline)
    if "pid" in which:
        grid = itertools.product((0.01, 0.02, 0.04), (0.0, 0.05), (30.0, 45.0, 60.0), (0.6, 1.2))
        settings = [replace(base, pid=PIDConfig(kp=kp, kd=kd, warning_range_m=wr, avoid_gain=ag))
                    for kp, kd, wr, ag in grid]
        search("pid", settings, lambda c: f"kp={c.pid.kp} kd={c.pid.kd} warning={c.pid.warning_range_m} "
                                          f"avoid_gain={c.pid.avoid_gain}")
    if "mpc" in which:  # the planner's own candidate grid, by the same protocol
        grids = [((0.5, 1.0, 2.0), (0.5, 1.5)), ((0.5, 1.0, 2.0), (1.0, 2.0)), ((0.67, 1.0, 2.0, 4.0), (1.0, 2.0))]
        settings = [replace(base, mpc=MPCConfig(rho_scales=r, sigma_values=s)) for r, s in grids]
        search("ifds_mpc", settings, lambda c: f"rho_scales={c.mpc.rho_scales} sigma_values={c.mpc.sigma_values}")
    if "ifds" in which:
        settings = [replace(base, ifds=IFDSConfig(rho=r, sigma=s)) for r in (1.0, 1.5, 3.0, 6.0)
                    for s in (0.5, 1.0, 2.0)]
        search("ifds", settings, lambda c: f"rho={c.ifds.rho} sigma={c.ifds.sigma}")
    if "field" in which:  # the reference flow's χ_∞ and L, which IFDS-only and IFDS+MPC share
        gains = [(60.0, 25.0), (45.0, 25.0), (30.0, 25.0), (45.0, 50.0), (30.0, 50.0), (20.0, 50.0)]
        for algorithm in ("ifds_mpc", "ifds"):
            search(algorithm, [replace(base, field_gains=g) for g in gains],
                   lambda c: f"approach={c.field_gains[0]} deg lateral_scale={c.field_gains[1]} m",
                   coverage_floor=COVERAGE_FLOOR)


if __name__ == "__main__":
    main()
