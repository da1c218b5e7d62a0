"""Shadows segmented from rendered camera images against the truth: docs/data/segmentation_iou.md,
quoted in docs/perception.md.

    .venv/bin/python bench/report_segmentation_iou.py [FIRST_SEED [SEEDS [WORKERS]]]

Physical-family worlds (default seeds 100–119: the segmentation was tuned on seeds 0–9), flown
along the centreline at 10 m/s with a frame every 10 m; each condition changes the renderer
(glintguard_sim.perception.render.RenderConfig), the altitude or what the segmenter is told. IoU over the water
cells each frame knows. The real-camera effects' strengths are argued in docs/perception.md.
"""

import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

from tqdm import tqdm

from glintguard_sim.perception.image_shadows import Score, survey_iou
from glintguard_sim.perception.render import RenderConfig
from glintguard_sim.world.scenario import generate
from shadow_predictor.segmentation import SegmentationConfig

OUT = Path(__file__).resolve().parents[1] / "docs" / "data" / "segmentation_iou.md"
BASE = RenderConfig()
LENS = dict(vignetting_polynomial=(0.0, 9.4e-5, 0.0, 2.5e-9), vignetting_centre_px=(8.0, -5.0))
REAL = replace(BASE, misregistration_px=3.0, blur_px=0.35, sparkle=0.02, auto_exposure=True, **LENS)
CONDITIONS = {  # name: (renderer, altitude, ImagePerception options)
    "default (100 m)": (BASE, 100.0, {}),
    "default, no exposure metadata (measured)": (BASE, 100.0, {"exposure_known": False}),
    "60 m": (BASE, 60.0, {}),
    "40 m (DFAA's floor)": (BASE, 40.0, {}),
    "no illumination change": (replace(BASE, illumination_drop=0.0, illumination_gradient=0.0), 100.0, {}),
    "thin cloud takes 60 %, gradient ±30 %": (replace(BASE, illumination_drop=0.6, illumination_gradient=0.3),
                                              100.0, {}),
    "3x noise and texture": (replace(BASE, read_noise_dn=12.0, texture=0.12), 100.0, {}),
    "turbidity ±40 %": (replace(BASE, turbidity=0.4), 100.0, {}),
    "bands misregistered by up to 3 px": (replace(BASE, misregistration_px=3.0), 100.0, {}),
    "the same, not co-registered": (replace(BASE, misregistration_px=3.0), 100.0,
                                    {"segmentation": SegmentationConfig(coregister=False)}),
    "blur σ 0.35 px (binning and lens)": (replace(BASE, blur_px=0.35), 100.0, {}),
    "blur σ 1 px (beyond a real lens)": (replace(BASE, blur_px=1.0), 100.0, {}),
    "sparkle on 2 % of sunlit water": (replace(BASE, sparkle=0.02), 100.0, {}),
    "sparkle on 10 %, not rejected": (replace(BASE, sparkle=0.10), 100.0,
                                      {"segmentation": SegmentationConfig(sparkle_log=99.0)}),
    "sparkle on 10 %": (replace(BASE, sparkle=0.10), 100.0, {}),
    "lens vignetting, calibrated flat field": (replace(BASE, **LENS), 100.0, {}),
    "lens vignetting, cos⁴ assumed": (replace(BASE, **LENS), 100.0, {"calibrate": False}),
    "auto-exposure, from the metadata": (replace(BASE, auto_exposure=True), 100.0, {}),
    "auto-exposure, no metadata": (replace(BASE, auto_exposure=True), 100.0, {"exposure_known": False}),
    "every effect above at its realistic strength": (REAL, 100.0, {}),
    "the same, no exposure metadata (as through ROS)": (REAL, 100.0, {"exposure_known": False}),
}


def _score(job: tuple[str, int]) -> tuple[str, Score]:
    name, seed = job
    render, altitude, options = CONDITIONS[name]
    return name, survey_iou(generate("physical", seed), replace(render, seed=seed), altitude, **options)


def main(first: int = 100, n: int = 20, workers: int = 2) -> None:
    jobs = [(name, seed) for name in CONDITIONS for seed in range(first, first + n)]
    totals, worst = {name: Score() for name in CONDITIONS}, dict.fromkeys(CONDITIONS, 1.0)
    with ProcessPoolExecutor(workers) as pool:
        for name, score in tqdm(pool.map(_score, jobs), total=len(jobs), desc="condition × seed"):
            for k in ("intersection", "union", "known", "true_known"):
                setattr(totals[name], k, getattr(totals[name], k) + getattr(score, k))
            worst[name] = min(worst[name], score.iou)
    lines = [f"Physical seeds {first}–{first + n - 1}, our renderer; `bench/report_segmentation_iou.py {first} {n}`.",
             "", "| condition | frames' water cells | true shadow among them | IoU | worst seed's IoU |",
             "|---|---|---|---|---|"]
    for name, total in totals.items():
        lines.append(f"| {name} | {total.known} | {total.true_known / max(total.known, 1):.1%} | {total.iou:.3f} "
                     f"| {worst[name]:.3f} |")
    OUT.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:4]))
