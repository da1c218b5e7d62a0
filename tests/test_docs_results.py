"""docs/results.md and README's results block are what glintguard_sim.experiments.results_doc makes of the
committed runs (``make docs``), and the rows say what the tables say when read without it."""

import csv
import re
from pathlib import Path

import pytest

from glintguard_sim.experiments import results_doc as rd

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "docs" / "data"


def test_results_md_is_generated_from_the_committed_runs():
    assert (REPO / "docs" / "results.md").read_text() == rd.results_md(DATA), "stale: run make docs"


def test_readmes_results_block_is_generated_from_the_committed_runs():
    readme = (REPO / "README.md").read_text()
    assert rd.with_block(readme, rd.readme_block(DATA)) == readme, "stale: run make docs"


def _rows(folder: str) -> list[dict]:
    with (DATA / folder / "runs.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("folder", [rd.CAMPAIGN.folder, *(r.folder for r in (*rd.PERCEPTION.values(), rd.FRESH,
                                                                  *rd.UNSEEN.values()))])
def test_every_success_counted_reached_the_goal_without_entering_a_shadow(folder):
    # the metric's definition (docs/metrics.md) checked on the raw rows: success = reached ∧ ¬collided
    for r in _rows(folder):
        assert r["success"] == str(int(r["reached_goal"] == "1" and r["collided"] == "0")), r["seed"]


def test_the_readmes_dense_success_rates_are_the_rows_counted_by_hand():
    readme = (REPO / "README.md").read_text()
    for algorithm, name in rd.ALGORITHM_NAMES.items():
        rows = [r for r in _rows(rd.CAMPAIGN.folder) if r["scenario"] == "dense" and r["algorithm"] == algorithm]
        assert len(rows) == 50
        line = next(line for line in readme.splitlines() if line.startswith(f"| {name} |"))
        assert re.split(r"\s*\|\s*", line)[2] == f"{round(100 * sum(r['success'] == '1' for r in rows) / 50)} %"


def test_no_dated_section_outside_the_history():
    # the current docs carry no "(2026-12-19)"-style measurement log; docs/history/ keeps it
    for doc in [REPO / "README.md", *(REPO / "docs").glob("*.md")]:
        if doc.name == "missions.md":  # its dates are example --when inputs of the CLI, not measurements
            continue
        dated = re.findall(r"^#+ .*\b20\d\d-\d\d-\d\d\b", doc.read_text(), re.M)
        assert not dated, (doc.name, dated)
