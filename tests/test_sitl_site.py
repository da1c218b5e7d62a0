"""An imported river flown on the real autopilots of ../shared/sitl from a take-off on the bank.

The example site (examples/site: a 60 m river drawn near Wuhan, a UTM DSM of tree belts, a May morning
sun that shades its eastern third) is imported; each SITL boots at the take-off point on the west bank,
about 50 m from the river's start (ArduPilot's HOME_LOC, PX4 SIH's home). ``glintguard fly`` places the
mission by the autopilot's GPS origin, flies the transit and the survey; judged by the positions the
autopilot itself reports (GLOBAL_POSITION_INT): ≥ 95 % of the survey's fixes over the water polygon,
none inside a predicted shadow, the end reached, and the GIS outputs readable.
"""

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from shapely.geometry import shape

from glintguard_sim.flight.closed_loop import SimConfig
from glintguard_sim.live import sitl
from glintguard_sim.live.fly import FlyConfig, fly
from glintguard_sim.mission.build import ImportOptions, build_mission
from glintguard_sim.mission.sources import read_source

pytestmark = [pytest.mark.live, pytest.mark.sitl]
SITE = Path(__file__).resolve().parents[1] / "examples" / "site"
AVAILABLE = sitl.available()


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_an_imported_river_from_a_bank_take_off(tmp_path, autopilot):
    if AVAILABLE[autopilot]:
        pytest.skip(f"{autopilot} SITL not available here: {AVAILABLE[autopilot]}")
    mission = build_mission(read_source(SITE / "river.geojson"), ImportOptions(
        "2025-05-20T08:00+08:00", survey_altitude_m=40.0, dsm=SITE / "dsm_utm50n.tif"), log=lambda _line: None)
    home = tuple(float(v) for v in (SITE / "home.txt").read_text().split(","))
    start = sitl.start_ardupilot if autopilot == "ardupilot" else sitl.start_px4
    vehicle = start(tmp_path / "sitl", home=home)
    try:
        summary = fly(mission, FlyConfig(vehicle.url, autopilot, engage_timeout_s=150.0), tmp_path / "fly",
                      SimConfig(vehicle="point_mass"), log=lambda _line: None)
    finally:
        vehicle.stop()
    assert summary["reached_goal"], summary["reason"]
    assert summary["survey_started_s"] > 0.0  # a transit from the bank came first
    assert summary["survey_fixes"] > 100 and summary["survey_fixes_over_water"] >= 0.95
    assert summary["survey_fixes_in_shadow"] == 0 and not summary["collided"]
    features = json.loads((tmp_path / "fly" / "flight.geojson").read_text())["features"]
    assert {"water", "shadows", "track", "planned_path", "footprints"} <= {f["properties"]["layer"] for f in features}
    assert all(shape(f["geometry"]).is_valid for f in features)
    assert ET.parse(tmp_path / "fly" / "flight.kml").getroot().tag == "{http://www.opengis.net/kml/2.2}kml"
