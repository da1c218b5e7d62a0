"""Shadows segmented from rendered camera images against the truth: the table in docs/results.md.

    .venv/bin/python bench/report_segmentation_iou.py [FIRST_SEED [SEEDS]]

Physical-family worlds (default seeds 100–119: the segmentation was tuned on seeds 0–9), flown
along the centreline at 10 m/s with a frame every 10 m; each condition changes the renderer
(glintguard_sim.render.RenderConfig) or the altitude. IoU over the water cells each frame knows.
"""

import sys
from dataclasses import replace

from tqdm import tqdm

from glintguard_sim.image_shadows import Score, survey_iou
from glintguard_sim.render import RenderConfig
from glintguard_sim.scenario import generate

BASE = RenderConfig()
CONDITIONS = {
    "default (100 m)": (BASE, 100.0),
    "60 m": (BASE, 60.0),
    "40 m (DFAA's floor)": (BASE, 40.0),
    "no illumination change": (replace(BASE, illumination_drop=0.0, illumination_gradient=0.0), 100.0),
    "thin cloud takes 60 %, gradient ±30 %": (replace(BASE, illumination_drop=0.6, illumination_gradient=0.3), 100.0),
    "3x noise and texture": (replace(BASE, read_noise_dn=12.0, texture=0.12), 100.0),
    "turbidity ±40 %": (replace(BASE, turbidity=0.4), 100.0),
}


def main(first: int, n: int) -> None:
    print("| condition | frames' water cells | true shadow among them | IoU | worst seed's IoU |")
    print("|---|---|---|---|---|")
    for name, (render, altitude) in tqdm(CONDITIONS.items(), desc="conditions", leave=False):
        total, worst = Score(), 1.0
        for seed in tqdm(range(first, first + n), desc=name, leave=False):
            score = survey_iou(generate("physical", seed), replace(render, seed=seed), altitude)
            for k in ("intersection", "union", "known", "true_known"):
                setattr(total, k, getattr(total, k) + getattr(score, k))
            worst = min(worst, score.iou)
        print(f"| {name} | {total.known} | {total.true_known / max(total.known, 1):.1%} | {total.iou:.3f} "
              f"| {worst:.3f} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100, int(sys.argv[2]) if len(sys.argv) > 2 else 20)
