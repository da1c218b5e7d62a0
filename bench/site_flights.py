"""The example site (examples/site) flown on the real ArduPilot and PX4 SITLs from its bank take-off:
the data of docs/missions.md's real-SITL table (``make site-flights``, about 5 minutes).

Each SITL boots at examples/site/home.txt; the mission is imported for a May morning at 40 m; each
flight's summary.json, track.csv, flight.geojson and flight.kml go to docs/data/site_flights/<autopilot>/,
its map to docs/img/site_flight_<autopilot>.png, and the table to docs/data/site_flights/table.md.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

from glintguard_sim.flight.closed_loop import SimConfig
from glintguard_sim.live import sitl
from glintguard_sim.live.fly import FlyConfig, fly
from glintguard_sim.mission.build import ImportOptions, build_mission
from glintguard_sim.mission.sources import read_source

REPO = Path(__file__).resolve().parents[1]
SITE = REPO / "examples" / "site"
OUT = REPO / "docs" / "data" / "site_flights"
ROWS = (("survey leg: autopilot fixes", "survey_fixes", "{:d}"),
        ("of them over the water polygon", "survey_fixes_over_water", "{:.1%}"),
        ("of them inside a true shadow", "survey_fixes_in_shadow", "{:d}"),
        ("end reached", "reached_goal", "{}"),
        ("closest approach to a shadow", "min_obstacle_distance_m", "{:.2f} m"),
        ("transit, from the mission clock's start", "survey_started_s", "{:.1f} s"),
        ("flight time", "flight_time_s", "{:.1f} s"),
        ("target rate", "setpoint_rate_hz", "{:.1f} Hz"),
        ("largest gap between targets", "max_setpoint_gap_s", "{:.3f} s"))


def main() -> None:
    mission = build_mission(read_source(SITE / "river.geojson"), ImportOptions(
        "2025-05-20T08:00+08:00", survey_altitude_m=40.0, dsm=SITE / "dsm_utm50n.tif"))
    home = tuple(float(v) for v in (SITE / "home.txt").read_text().split(","))
    summaries = {}
    for autopilot in ("ardupilot", "px4"):
        with tempfile.TemporaryDirectory() as tmp:
            start = sitl.start_ardupilot if autopilot == "ardupilot" else sitl.start_px4
            vehicle = start(Path(tmp) / "sitl", home=home)
            try:
                summaries[autopilot] = fly(mission, FlyConfig(vehicle.url, autopilot, engage_timeout_s=150.0),
                                           Path(tmp) / "fly", SimConfig(vehicle="point_mass"))
            finally:
                vehicle.stop()
            (OUT / autopilot).mkdir(parents=True, exist_ok=True)
            for name in ("summary.json", "track.csv", "flight.geojson", "flight.kml"):
                shutil.copy(Path(tmp) / "fly" / name, OUT / autopilot / name)
            shutil.copy(Path(tmp) / "fly" / "map.png", REPO / "docs" / "img" / f"site_flight_{autopilot}.png")
    lines = ["| real SITL | ArduPilot Copter SITL | PX4 SITL (SIH) |", "|---|---|---|"]
    for label, key, fmt in ROWS:
        lines.append(f"| {label} | " + " | ".join(fmt.format(summaries[a][key]) for a in ("ardupilot", "px4")) + " |")
    (OUT / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(json.dumps({a: s["reason"] for a, s in summaries.items()}))


if __name__ == "__main__":
    main()
