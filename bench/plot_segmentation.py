"""The figure of docs/perception.md: one rendered frame, what the segmenter made of it, and the truth.

    .venv/bin/python bench/plot_segmentation.py [SEED [DISTANCE_M]] [--out docs/img/segmentation.png]

A physical-family world (default seed 102, an evaluation seed) seen from 100 m over the centreline at
DISTANCE_M (default 150 m) along it; the frames before it are segmented too, so the sunlit level has
its history.
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from glintguard_sim.perception.image_shadows import ImagePerception, centreline_poses  # noqa: E402
from glintguard_sim.world.scenario import generate  # noqa: E402
from shadow_predictor.segmentation import SHADOW  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("seed", type=int, nargs="?", default=102)
    ap.add_argument("distance", type=float, nargs="?", default=150.0)
    ap.add_argument("--out", default="docs/img/segmentation.png")
    args = ap.parse_args()
    scenario = generate("physical", args.seed)
    perception = ImagePerception(scenario)
    poses = [p for p in centreline_poses(scenario, 100.0, 10.0) if p[0] * 10.0 <= args.distance]
    for t, position, yaw in poses[:-1]:
        perception.frame(t, position, yaw)
    t, position, yaw = poses[-1]
    image = perception.renderer.frame(t, position, yaw).image
    seg = perception.core.step(image, perception.renderer.pinhole, position, yaw, perception.renderer.sun)
    grid = perception.camera.grid
    xs, ys = grid.centres()
    gx, gy = np.meshgrid(xs, ys)
    truth = perception.camera.truth(np.column_stack((gx.ravel(), gy.ravel())), t).reshape(grid.shape)
    known = seg.frame >= 0
    rows, cols = np.nonzero(known)
    win = np.s_[rows.min():rows.max() + 1, cols.min():cols.max() + 1]
    extent = (xs[cols.min()], xs[cols.max()], ys[rows.min()], ys[rows.max()])
    fig, ax = plt.subplots(1, 4, figsize=(17, 4.2))
    ax[0].imshow(image[..., 0], cmap="gray")
    ax[0].set_title("rendered frame, green band (DN)")
    ax[1].imshow(image[..., 3], cmap="gray")
    ax[1].set_title("near-infrared band: glint saturates")
    both = np.where(known, np.where(seg.frame == SHADOW, 2, 1), 0)[win]
    ax[2].imshow(both, origin="lower", extent=extent, cmap="viridis", vmin=0, vmax=2)
    ax[2].contour(gx[win], gy[win], seg.glint[win], levels=[0.5], colors="orange", linewidths=1)
    ax[2].set_title("segmented (yellow shadow; orange: glint cells)")
    ax[3].imshow(np.where(known, np.where(truth, 2, 1), 0)[win], origin="lower", extent=extent, cmap="viridis",
                 vmin=0, vmax=2)
    ax[3].set_title("truth on the same cells")
    for a in ax[2:]:
        a.set_xlabel("x east [m]")
    ax[2].set_ylabel("y north [m]")
    iou = np.sum((seg.frame == SHADOW) & truth & known) / max(np.sum(((seg.frame == SHADOW) | truth) & known), 1)
    fig.suptitle(f"physical seed {args.seed}, {args.distance:.0f} m along the river, 100 m up, sun "
                 f"{perception.renderer.sun.elevation_deg:.0f}° high; this frame's IoU {iou:.3f} "
                 "(our renderer, not a real camera)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}: IoU {iou:.3f}")


if __name__ == "__main__":
    main()
