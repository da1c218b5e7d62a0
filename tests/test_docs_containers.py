"""The footprint docs/containers.md quotes is the committed measurement's (docs/data/footprint, written by
``make bench``'s bench/ros_footprint.py writes them to out/footprint), not a retyped one."""

import json
from pathlib import Path

from glintguard_bringup.footprint import table_row

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "docs" / "data" / "footprint"
ROWS = {"host_process_per_node": "here, a process per node", "host_one_process": "here, one process",
        "image_one_process": "in the image, one process"}


def test_containers_md_carries_the_committed_footprints():
    doc = (REPO / "docs" / "containers.md").read_text()
    for name, label in ROWS.items():
        assert table_row(label, json.loads((DATA / f"{name}.json").read_text())) in doc, name
