"""The figure of docs/design.md: IFDS+MPC on physical seed 25, with the escape manoeuvre and with the
heading fallback, drawn over the true shadow on the water at three moments (our simulator).

    .venv/bin/python bench/plot_escape.py [SEED] [--times 56,61,66] [--out docs/img/escape.png]
"""

import argparse
from dataclasses import replace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from glintguard_sim.flight.closed_loop import SimConfig, run_episode  # noqa: E402
from glintguard_sim.world.scenario import generate  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("seed", type=int, nargs="?", default=25)
    ap.add_argument("--times", default="56,61,66")
    ap.add_argument("--out", default="docs/img/escape.png")
    args = ap.parse_args()
    times = [float(t) for t in args.times.split(",")]
    cfg = SimConfig()
    scenario = generate("physical", args.seed, cfg.envelope.cruise_speed)
    world = scenario.world
    xs, ys = world.water.centres()
    fig, axes = plt.subplots(2, len(times), figsize=(4.2 * len(times), 8.4), squeeze=False)
    for row, escape in zip(axes, (True, False), strict=True):
        flown = run_episode(scenario, "ifds_mpc", replace(cfg, mpc=replace(cfg.mpc, escape=escape)))
        m = flown.metrics()
        verdict = "collides" if m["collided"] else "succeeds"
        for ax, t in zip(row, times, strict=True):
            i = min(int(np.searchsorted(flown.times, t)), len(flown.times) - 1)
            water = np.where(world.water.data, 1.0 + world.observed_mask(t).data, 0.0)
            ax.imshow(water, origin="lower", extent=(xs[0], xs[-1], ys[0], ys[-1]), cmap="Blues_r", vmin=0, vmax=2)
            ax.plot(flown.positions[: i + 1, 0], flown.positions[: i + 1, 1], "r-", lw=1.2)
            ax.plot(*flown.positions[i, :2], "ro", ms=5)
            ax.plot(*scenario.goal[:2], "g*", ms=12)
            centre = flown.positions[i, :2]
            ax.set_xlim(centre[0] - 70, centre[0] + 70)
            ax.set_ylim(centre[1] - 70, centre[1] + 70)
            ax.set_title(f"{'escape' if escape else 'heading fallback'} ({verdict}), t = {t:.0f} s", fontsize=9)
            ax.set_facecolor("0.6")  # outside the world raster
            ax.set_xticks([])
            ax.set_yticks([])
    fig.suptitle(f"physical seed {args.seed}: white = shadow on water, light blue = sunlit water, dark = land, "
                 "grey = outside the world")
    fig.tight_layout()
    fig.savefig(args.out, dpi=80)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
