"""Figures of a campaign: trajectories over the river, coverage over time, sweeps (paper Fig. 9–12)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from glintguard_common.camera import CAMERAS  # noqa: E402
from glintguard_common.superellipsoid import section_outline  # noqa: E402
from glintguard_sim.world.coverage import WaterRaster, coverage  # noqa: E402
from glintguard_sim.world.scenario import Scenario  # noqa: E402

COLORS = {"pid": "tab:red", "ifds": "tab:orange", "ifds_mpc": "tab:blue"}
LABELS = {"pid": "PID baseline", "ifds": "IFDS only", "ifds_mpc": "IFDS + MPC"}


def _outline(scenario: Scenario, k: int, t: float, n: int = 120) -> np.ndarray:
    """The true shadow outline (horizontal section, λ = 1) of obstacle k at time t."""
    obs = scenario.obstacles[k].at(t)
    return section_outline(obs.center, obs.semi_axes, obs.exponents, obs.yaw, n)


def _river(ax, scenario: Scenario) -> None:
    left, right = scenario.river.banks()
    ax.fill(np.concatenate((left[:, 0], right[::-1, 0])), np.concatenate((left[:, 1], right[::-1, 1])),
            color="lightskyblue", alpha=0.35, lw=0)
    ax.plot(*scenario.river.centerline.T, ls=":", color="steelblue", lw=0.8, label="centerline")


def top_view(scenario: Scenario, trajectories: dict[str, np.ndarray], path: Path) -> None:
    """Trajectories seen from above with the shadows at three times of the flight."""
    fig, ax = plt.subplots(figsize=(12, 5.5))
    _river(ax, scenario)
    t_end = max(float(tr[-1, 0]) for tr in trajectories.values())
    for t, ls, alpha in ((0.0, ":", 0.5), (t_end / 2, "--", 0.7), (t_end, "-", 0.9)):
        for k in range(len(scenario.obstacles)):
            ax.plot(*_outline(scenario, k, t).T, color="0.25", ls=ls, lw=0.8, alpha=alpha,
                    label=f"shadows at t = {t:.0f} s" if k == 0 else None)
    if scenario.world is not None:  # the raster truth at mid-flight
        w = scenario.world
        ny, nx = w.water.shape
        extent = (w.water.origin[0], w.water.origin[0] + nx * w.water.cell,
                  w.water.origin[1], w.water.origin[1] + ny * w.water.cell)
        ax.imshow(np.ma.masked_where(~w.observed_mask(t_end / 2).data, w.water.data), origin="lower",
                  extent=extent, cmap="Greys", vmin=0, vmax=1.5, alpha=0.8)
        ax.plot([], [], "s", color="0.5", label=f"shadow on water at t = {t_end / 2:.0f} s")
    for alg, tr in trajectories.items():
        ax.plot(tr[:, 1], tr[:, 2], color=COLORS.get(alg), lw=1.6, label=LABELS.get(alg, alg))
    ax.plot(*scenario.start[:2], "go", label="start")
    ax.plot(*scenario.goal[:2], "k*", ms=10, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.set_title(f"{scenario.family} scenario, seed {scenario.seed}: top view")
    ax.legend(loc="upper left", fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def view_3d(scenario: Scenario, trajectories: dict[str, np.ndarray], path: Path) -> None:
    """Trajectories in 3-D with the shadow columns (mid-flight) drawn through the 40–120 m band."""
    fig = plt.figure(figsize=(12, 6))
    ax = fig.add_subplot(projection="3d")
    t_mid = max(float(tr[-1, 0]) for tr in trajectories.values()) / 2
    band = (40.0, 120.0)
    for k in range(len(scenario.obstacles)):
        ring = _outline(scenario, k, t_mid, 60)
        for z in band:
            ax.plot(ring[:, 0], ring[:, 1], z, color="0.45", lw=0.6)
        for i in range(0, 60, 10):
            ax.plot([ring[i, 0]] * 2, [ring[i, 1]] * 2, band, color="0.6", lw=0.5)
    for alg, tr in trajectories.items():
        ax.plot(tr[:, 1], tr[:, 2], tr[:, 3], color=COLORS.get(alg), lw=1.8, label=LABELS.get(alg, alg))
    pts = np.concatenate([tr[:, 1:4] for tr in trajectories.values()])
    span = np.ptp(pts[:, :2], axis=0)
    ax.set_box_aspect((span[0], span[1], (band[1] - band[0]) * 1.5))
    ax.set_zlim(*band)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"3-D trajectories, shadow columns at t = {t_mid:.0f} s")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def coverage_plot(scenario: Scenario, trajectories: dict[str, np.ndarray], camera: str, path: Path) -> None:
    """Effective coverage area and ratio over time (paper Fig. 10)."""
    water = WaterRaster.from_river(scenario.river)
    obs = scenario.obstacle_arrays()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for alg, tr in trajectories.items():
        area, ratio = coverage(tr[:, 1:4], tr[:, 7], tr[:, 0], CAMERAS[camera], water, obs, scenario.world)
        a1.plot(tr[:, 0], area, color=COLORS.get(alg), label=f"{LABELS.get(alg, alg)} (peak {area.max():.0f} m²)")
        a2.plot(tr[:, 0], ratio, color=COLORS.get(alg), label=f"{LABELS.get(alg, alg)} (mean {ratio.mean():.3f})")
    a1.set_ylabel("effective coverage [m²]")
    a2.set_ylabel("coverage ratio")
    a2.set_xlabel("t [s]")
    a1.legend(fontsize=8)
    a2.legend(fontsize=8)
    a1.set_title("footprint ∩ water ∩ not-shadow")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def summary_bars(summary: list[dict], path: Path) -> None:
    keys = [("success_rate_pct", "success rate [%]"), ("smoothness", "smoothness S"),
            ("path_length_m", "path length [m]"), ("min_obstacle_distance_m", "min obstacle distance [m]")]
    families = list(dict.fromkeys(r["scenario"] for r in summary))
    fig, axes = plt.subplots(1, len(keys), figsize=(14, 3.6))
    for ax, (key, label) in zip(axes, keys, strict=True):
        for i, fam in enumerate(families):
            rows = [r for r in summary if r["scenario"] == fam]
            for j, r in enumerate(rows):
                ax.bar(i + (j - (len(rows) - 1) / 2) * 0.25, r[key], 0.25, color=COLORS.get(r["algorithm"]),
                       label=LABELS.get(r["algorithm"]) if i == 0 else None)
        ax.set_xticks(range(len(families)), families)
        ax.set_title(label, fontsize=10)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def horizon_plot(rows: list[dict], path: Path) -> None:
    """Paper Fig. 12: total path cost (line) and per-step computation time (bars) against N."""
    n = [r["horizon"] for r in rows]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    mean = np.array([r["mean_step_ms"] for r in rows])
    p95 = np.array([r["p95_step_ms"] for r in rows])
    ax.bar(n, mean, width=3.0, color="lightsteelblue", label="step time (bar: mean, whisker: p95)")
    # a few slow cycles (the escape's) can lift the mean above the p95: then no whisker
    ax.errorbar(n, mean, yerr=[np.zeros_like(mean), np.maximum(p95 - mean, 0.0)], fmt="none", ecolor="0.4",
                capsize=3)
    ax.set_xlabel("prediction horizon N")
    ax.set_ylabel("computation time per step [ms]")
    ax2 = ax.twinx()
    ax2.plot(n, [r["path_cost"] for r in rows], "o-", color="tab:red", label="total path cost")
    ax2.set_ylabel("total path cost")
    handles = ax.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
    ax.legend(handles, [h.get_label() for h in handles], loc="upper left", fontsize=8)
    ax.set_title("Horizon sweep (IFDS + MPC)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def sweep_plot(rows: list[dict], x_key: str, x_label: str, path: Path) -> None:
    """Success rate against a swept value, one line per algorithm."""
    fig, ax = plt.subplots(figsize=(7, 4))
    for alg in dict.fromkeys(r["algorithm"] for r in rows):
        rs = [r for r in rows if r["algorithm"] == alg]
        ax.plot([r[x_key] for r in rs], [r["success_rate_pct"] for r in rs], "o-", color=COLORS.get(alg),
                label=LABELS.get(alg, alg))
    ax.set_xlabel(x_label)
    ax.set_ylabel("success rate [%]")
    ax.set_ylim(0, 105)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def dfaa_traces(dfaa: np.ndarray, fixed: np.ndarray, threshold_m: float, narrow_span: tuple[float, float],
                path: Path) -> None:
    """Altitude, swath width against W_eff, and GSD over time, with and without DFAA (Fig. 13).

    Traces are ``Episode.altitude_trace`` arrays: t, z, H, active, W_eff, swath, GSD, ratio."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    for ax in axes:
        ax.axvspan(*narrow_span, color="0.9", label="in the narrow channel")
        ax.grid(alpha=0.3)
    a, b, c = axes
    a.plot(fixed[:, 0], fixed[:, 1], color="tab:gray", label="fixed altitude")
    a.plot(dfaa[:, 0], dfaa[:, 1], color="tab:blue", label="DFAA")
    a.plot(dfaa[:, 0], dfaa[:, 2], color="tab:blue", ls="--", lw=0.8, label="DFAA target H")
    a.set_ylabel("altitude [m]")
    b.plot(fixed[:, 0], fixed[:, 5], color="tab:gray", label="swath, fixed")
    b.plot(dfaa[:, 0], dfaa[:, 5], color="tab:blue", label="swath, DFAA")
    b.plot(dfaa[:, 0], dfaa[:, 4], color="tab:green", label="W_eff ahead")
    b.axhline(threshold_m, color="tab:red", ls=":", label=f"τ = {threshold_m:.0f} m")
    b.set_ylabel("width [m]")
    c.plot(fixed[:, 0], fixed[:, 6], color="tab:gray", label="fixed altitude")
    c.plot(dfaa[:, 0], dfaa[:, 6], color="tab:blue", label="DFAA")
    c.set_ylabel("GSD [cm/px]")
    c.set_xlabel("t [s]")
    for ax in axes:
        ax.legend(fontsize=8, loc="upper right")
    fig.suptitle("DFAA through a narrow shadow-free channel")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
