"""The real-SITL campaign and tracking-budget numbers docs/bridge.md quotes are the committed data's own
(docs/data/sitl-campaign, written by ``glintguard sitl-campaign`` and ``tracking-budget``)."""

import json
from dataclasses import replace
from pathlib import Path

from glintguard_common.vehicle_model import TRACKING_P99_M, planner_margins
from glintguard_sim.flight.closed_loop import SimConfig

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "docs" / "data" / "sitl-campaign"
BRIDGE = (REPO / "docs" / "bridge.md").read_text()


def test_bridge_md_carries_the_summary_and_the_budget_rows_as_written():
    assert (DATA / "summary.md").read_text().strip() in BRIDGE
    rows = [line for line in (DATA / "budget.md").read_text().splitlines() if "| all | all |" in line]
    assert len(rows) == 5 and all(row in BRIDGE for row in rows)


def test_bridge_md_carries_the_flights_with_the_margins_as_written():
    for summary in ("sitl-validation/summary.md", "sitl-validation/px4-alone/summary.md",
                    "sitl-validation/physical-no-floor/summary.md", "sitl-validation/physical-exit-rule/summary.md",
                    "sitl-validation/dense-exit-rule/summary.md"):
        assert (DATA.parent / summary).read_text().strip() in BRIDGE


def test_the_margins_quoted_are_the_budget_s():
    m = json.loads((DATA / "margins.json").read_text())
    text = " ".join(BRIDGE.split())
    assert f"{m['ardupilot calm']['safety_margin_m']:.1f} m for ArduPilot, {m['px4 calm']['safety_margin_m']:.1f} m " \
           "for PX4" in text
    model, calm, wind = (m[k]["cross_track_m"] for k in ("ardupilot model", "ardupilot calm", "ardupilot wind"))
    assert f"it gives {model:.2f} m for ArduPilot, against {calm:.2f} m measured calm and {wind:.2f} m" in text


def test_readme_quotes_the_committed_campaign():
    m = json.loads((DATA / "margins.json").read_text())
    readme = " ".join((REPO / "README.md").read_text().split())
    low, high = sorted((m["ardupilot calm"]["safety_margin_m"], m["px4 calm"]["safety_margin_m"]))
    assert f"{low:.1f}–{high:.1f} m safety margin" in readme
    assert f"99th percentile {m['ardupilot calm']['cross_track_m']:.1f} m ArduPilot calm, " \
           f"{m['px4 calm']['cross_track_m']:.1f} m PX4" in readme
    summary = (DATA / "summary.md").read_text()
    assert summary.count("| 5/5 |") == 6 and "within 20 % of the calibrated simulation in 30 of 30" in readme


def test_the_planner_flies_with_the_committed_budget_s_margins():
    m = json.loads((DATA / "margins.json").read_text())
    for autopilot in TRACKING_P99_M:
        measured = max(m[k]["cross_track_m"] for k in m if k.startswith(autopilot) and not k.endswith("model"))
        assert TRACKING_P99_M[autopilot] == measured
        margin, replan = planner_margins(autopilot)
        sim = SimConfig(vehicle=autopilot)
        assert sim.margins == (margin, replan) == \
            (m[f"{autopilot} calm"]["safety_margin_m"], m[f"{autopilot} calm"]["replan_distance_m"])
        assert replace(SimConfig(vehicle="point_mass"), vehicle=autopilot).margins == (margin, replan)
        assert replan < 0.5 * margin  # the re-anchor distance well under the margin
