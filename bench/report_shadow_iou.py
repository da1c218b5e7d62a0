"""Terrain shadows on a real DEM against the brute-force ray march: the table in docs/history/results-2026-12.md.

    .venv/bin/python bench/report_shadow_iou.py [PER_CELL]

The USGS Jacksboro DEM (shadow_predictor.dem, 428 × 403 cells of 74.5 m), three sun azimuths across its
NE–SW ridges, elevations 10–35°; the reference marches every ray at 1/PER_CELL of a cell (default 32).
"""

import sys
import time

from tqdm import tqdm

from shadow_predictor.dem import jacksboro_dem
from shadow_predictor.shadows import cast_shadows, march_shadows
from shadow_predictor.sun import SunPosition


def main(per_cell: int) -> None:
    dem = jacksboro_dem()
    print("| azimuth | elevation | shadow cells (reference) | IoU | extra / missed cells | sweep ms |")
    print("|---|---|---|---|---|---|")
    cases = [(az, el) for az in (135.0, 225.0, 300.0) for el in (10.0, 15.0, 20.0, 25.0, 30.0, 35.0)]
    for az, el in tqdm(cases, desc="suns", leave=False):
        sun = SunPosition(az, el)
        t0 = time.perf_counter()
        swept = cast_shadows(dem, sun).mask.data
        ms = (time.perf_counter() - t0) * 1e3
        ref = march_shadows(dem, sun, per_cell)
        union = (swept | ref).sum()
        iou = (swept & ref).sum() / union if union else 1.0
        print(f"| {az:.0f}° | {el:.0f}° | {ref.sum()} | {iou:.3f} | {(swept & ~ref).sum()} / {(~swept & ref).sum()} "
              f"| {ms:.0f} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 32)
