"""``glintguard mission import`` and ``glintguard mission windows`` (docs/missions.md)."""

from __future__ import annotations

import argparse
from datetime import UTC, date, datetime
from pathlib import Path

from glintguard_common.camera import CAMERAS
from glintguard_sim.mission.build import ImportOptions, build_mission
from glintguard_sim.mission.sources import read_source
from glintguard_sim.mission.windows import best_windows, flight_windows, write_windows
from glintguard_sim.world.scenario import Scenario
from shadow_predictor.site import MIN_SUN_ELEVATION_DEG


def add_parser(sub) -> None:
    p = sub.add_parser("mission", help="geographic missions: import a river drawn in a GIS, find when to fly it")
    verbs = p.add_subparsers(dest="verb", required=True)
    i = verbs.add_parser("import", help="GeoJSON / KML / QGroundControl .plan (+ DSM GeoTIFF, time) → mission file")
    i.add_argument("source", type=Path, help="RIVER.geojson, RIVER.kml or RIVER.plan (WGS 84)")
    i.add_argument("--out", type=Path, required=True, help="the mission file to write (JSON)")
    i.add_argument("--width", type=float, default=None, help="river width [m] for a line without a polygon "
                                                              "(overrides the file's width_m)")
    i.add_argument("--survey-altitude", type=float, default=None,
                   help="survey altitude above the water [m] (default: the .plan's items, else 100)")
    i.add_argument("--dsm", type=Path, default=None, help="DSM GeoTIFF of the site, any CRS (heights AMSL)")
    i.add_argument("--water-altitude", type=float, default=None,
                   help="the water surface's altitude AMSL [m] (default: the DSM's median over the water; without "
                        "a DSM, heights are above the take-off point)")
    i.add_argument("--when", default=None, help="the survey's start, ISO 8601 with its zone, e.g. "
                                                "2025-05-20T08:30+08:00 (default: now, UTC)")
    i.add_argument("--min-sun-elevation", type=float, default=MIN_SUN_ELEVATION_DEG,
                   help="refuse to fly with the sun lower than this [deg] (default %(default)s)")
    w = verbs.add_parser("windows", help="over a day: terrain shadow and sun glint on the river, best windows")
    w.add_argument("mission", type=Path)
    w.add_argument("--date", type=date.fromisoformat, default=None, help="YYYY-MM-DD (default: the mission's)")
    w.add_argument("--step-min", type=_minutes, default=15, help="minutes between rows (default %(default)s)")
    w.add_argument("--camera", choices=sorted(CAMERAS), default="paper")
    w.add_argument("--out", type=Path, default=None, help="folder for windows.csv/.md/.png (default: beside "
                                                          "the mission, MISSION_windows/)")


def _minutes(text: str) -> int:
    value = int(text)
    if not 1 <= value <= 180:
        raise argparse.ArgumentTypeError("must be 1 to 180 minutes")
    return value


def run(args: argparse.Namespace) -> int:
    if args.verb == "import":
        when = args.when or datetime.now(UTC).replace(microsecond=0).isoformat()
        river = read_source(args.source, args.width)
        opts = ImportOptions(when, args.width, args.survey_altitude, args.dsm, args.water_altitude,
                             min_sun_elevation_deg=args.min_sun_elevation)
        scenario = build_mission(river, opts)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        scenario.save(args.out)
        site, world = scenario.site, scenario.world
        shaded = world.terrain.sum() / max(int(world.water.data.sum()), 1)
        altitude = f"{site.origin.alt_amsl:.1f} m AMSL" if site.altitude_known else "the take-off point's altitude"
        print(f"wrote {args.out}: {scenario.river.length:.0f} m of river, origin {site.origin.lat:.6f}, "
              f"{site.origin.lon:.6f} at {altitude}; at {when} the sun is "
              f"{world.sun.elevation_deg:.1f}° high at {world.sun.azimuth_deg:.0f}°, {100 * shaded:.1f} % of the "
              "water in terrain shadow")
        if site.refusal():
            print(f"warning: {site.refusal()}")
        return 0
    scenario = Scenario.load(args.mission)
    if scenario.site is None:
        raise ValueError(f"{args.mission}: not a geographic mission (import one with glintguard mission import)")
    site, world = scenario.site, scenario.world
    when = site.time
    try:
        rows = flight_windows(world.water.like(world.water.data.astype(bool)), world.dsm, scenario.river.centerline,
                              site.origin.lat, site.origin.lon, args.date or when.date(), when.tzinfo,
                              scenario.survey_altitude, CAMERAS[args.camera], world.wind_speed,
                              world.wind_toward_deg, args.step_min)
    except ValueError as err:
        raise ValueError(f"{args.mission}: {err}") from err
    windows = best_windows(rows)
    out = args.out or args.mission.with_name(args.mission.stem + "_windows")
    write_windows(out, rows, windows)
    print((out / "windows.md").read_text())
    print(f"wrote {out}/windows.csv, windows.md, windows.png")
    return 0
