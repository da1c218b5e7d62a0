"""docs/perception.md's segmentation table is the committed report's (docs/data/segmentation_iou.md, written by
bench/report_segmentation_iou.py)."""

import importlib.util
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _conditions() -> dict:
    spec = importlib.util.spec_from_file_location("report", REPO / "bench" / "report_segmentation_iou.py")
    report = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(report)
    return report.CONDITIONS


def test_perception_md_carries_the_committed_segmentation_table():
    rows = [line for line in (REPO / "docs" / "data" / "segmentation_iou.md").read_text().splitlines()
            if line.startswith("| ") and "---" not in line]
    perception = (REPO / "docs" / "perception.md").read_text()
    assert len(rows) == len(_conditions()) + 1  # the header and one row per condition the report measures
    assert all(row in perception for row in rows)
