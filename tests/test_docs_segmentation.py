"""docs/perception.md's segmentation table is the committed report's (docs/data/segmentation_iou.md, written by
bench/report_segmentation_iou.py)."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_perception_md_carries_the_committed_segmentation_table():
    rows = [line for line in (REPO / "docs" / "data" / "segmentation_iou.md").read_text().splitlines()
            if line.startswith("| ") and "---" not in line]
    perception = (REPO / "docs" / "perception.md").read_text()
    assert len(rows) == 20 and all(row in perception for row in rows)
