"""``glintguard mission import`` end to end: the three formats into schema-valid missions whose geometry
matches the drawn one by independent geodesy (pyproj's Geod), the DSM in any CRS, and every bad input
refused in one line with no mission written."""

import json
import warnings
from datetime import datetime
from pathlib import Path

import numpy as np
import pytest
import rasterio
from rasterio.warp import Resampling, calculate_default_transform, reproject
from shapely.geometry import Polygon

from glintguard_common.geodesy import WGS84
from glintguard_sim.cli import main
from glintguard_sim.flight.closed_loop import SimConfig
from glintguard_sim.live.fly import FlyConfig, at_time, fly
from glintguard_sim.mission.build import GOAL_CLEARANCE_M, START_CLEARANCE_M
from glintguard_sim.world.scenario import Scenario, generate
from shadow_predictor.segmenter import SegmenterNodeConfig, SegmenterNodeCore
from shadow_predictor.site import SunPlace

RIVERS = Path(__file__).parent / "data" / "rivers"
SITE = Path(__file__).resolve().parents[3] / "examples" / "site"
MORNING = "2025-05-20T08:00+08:00"


def _import(tmp_path, source, *flags) -> tuple[int, Scenario | None]:
    out = tmp_path / "mission.json"
    code = main(["mission", "import", str(source), "--out", str(out), *flags])
    return code, Scenario.load(out) if out.exists() else None


@pytest.mark.parametrize("name", ["xunsi_reach.geojson", "xunsi_reach.kml", "xunsi_corridor.plan"])
def test_each_format_gives_a_mission_true_to_the_drawn_river(tmp_path, name):
    code, mission = _import(tmp_path, RIVERS / name, "--when", MORNING)
    assert code == 0
    drawn = json.loads((RIVERS / "xunsi_reach.geojson").read_text())["features"][0]["geometry"]["coordinates"]
    lon, lat = np.array(drawn).T
    site = mission.site
    assert (site.origin.lon, site.origin.lat) == pytest.approx((lon[0], lat[0]), abs=1e-9)
    # the centreline is as long as the drawn line's geodesic length (resampled every 2 m: within 0.5 %)
    assert mission.river.length == pytest.approx(WGS84.line_length(lon, lat), rel=5e-3)
    ends = site.frame.to_geodetic(mission.river.centerline[[0, -1]])
    assert WGS84.inv(ends[-1, 0], ends[-1, 1], lon[-1], lat[-1])[2] < 0.05
    assert site.when == MORNING and mission.family == "site"


def test_the_water_polygon_keeps_its_geodesic_area(tmp_path):
    _, mission = _import(tmp_path, RIVERS / "xunsi_reach.geojson", "--when", MORNING)
    ring = json.loads((RIVERS / "xunsi_reach.geojson").read_text())["features"][1]["geometry"]["coordinates"]
    outer, hole = (np.array(r) for r in ring)
    published = abs(WGS84.polygon_area_perimeter(*outer.T)[0]) - abs(WGS84.polygon_area_perimeter(*hole.T)[0])
    assert Polygon(mission.site.water, mission.site.holes).area == pytest.approx(published, rel=1e-3)


def test_a_polygon_alone_gets_a_centreline_inside_it(tmp_path):
    code, mission = _import(tmp_path, RIVERS / "xunsi_water_only.geojson", "--when", MORNING)
    assert code == 0
    water = Polygon(mission.site.water)
    inside = [water.buffer(1.0).contains(Polygon.from_bounds(*p, *p + 0.01)) for p in mission.river.centerline]
    assert all(inside) and mission.river.length > 300.0


def _warped(src_path: Path, dst_path: Path, crs: str) -> None:
    """The same DSM in another CRS (rasterio's warp, bilinear), as a GIS would export it."""
    with rasterio.open(src_path) as src:
        transform, width, height = calculate_default_transform(src.crs, crs, src.width, src.height, *src.bounds)
        profile = src.profile | {"crs": crs, "transform": transform, "width": width, "height": height}
        with rasterio.open(dst_path, "w", **profile) as dst:
            reproject(rasterio.band(src, 1), rasterio.band(dst, 1), resampling=Resampling.bilinear)


def test_a_dsm_in_wgs84_and_in_utm_give_the_same_shadows(tmp_path):
    _warped(SITE / "dsm_utm50n.tif", tmp_path / "dsm_4326.tif", "EPSG:4326")
    masks = []
    for dsm in (SITE / "dsm_utm50n.tif", tmp_path / "dsm_4326.tif"):
        code, mission = _import(tmp_path, SITE / "river.geojson", "--dsm", str(dsm), "--when", MORNING)
        assert code == 0
        masks.append(mission.world.terrain)
        water = mission.world.water.data
    iou = np.sum(masks[0] & masks[1]) / np.sum(masks[0] | masks[1])
    assert iou >= 0.95 and masks[0].sum() > 0.2 * water.sum()  # the morning shades a fifth of the river or more


def test_the_site_gets_its_sun_and_water_altitude_and_clear_ends(tmp_path):
    _, mission = _import(tmp_path, SITE / "river.geojson", "--dsm", str(SITE / "dsm_utm50n.tif"), "--when", MORNING)
    assert mission.site.origin.alt_amsl == pytest.approx(22.0, abs=0.05)  # make_site.py's water surface
    sun = mission.world.sun
    assert 60.0 < sun.azimuth_deg < 100.0 and 20.0 < sun.elevation_deg < 40.0  # a May morning, facing east
    for end, clearance in ((mission.start, START_CLEARANCE_M), (mission.goal, GOAL_CLEARANCE_M)):
        assert mission.world.distance_to_shadow(end[:2], 0.0) >= clearance


def test_ends_clear_of_any_shadow_stay_where_they_were_drawn(tmp_path, capsys):
    """Without a DSM nothing is shaded: the start and goal stay on the centreline, and no move is reported."""
    _, mission = _import(tmp_path, SITE / "river.geojson", "--when", MORNING)
    for end in (mission.start, mission.goal):
        assert mission.river.project(end[None, :2]).lateral[0] == pytest.approx(0.0, abs=1e-9)
    said = capsys.readouterr()
    assert "moved" not in said.err + said.out


def _no_crs(tmp_path: Path) -> Path:
    path = tmp_path / "no_crs.tif"
    with warnings.catch_warnings():  # rasterio warns of the missing georeference, as it should
        warnings.simplefilter("ignore", rasterio.errors.NotGeoreferencedWarning)
        with rasterio.open(path, "w", driver="GTiff", width=4, height=4, count=1, dtype="float32") as dst:
            dst.write(np.zeros((1, 4, 4), "float32"))
    return path


def _elsewhere(tmp_path: Path) -> Path:
    path = tmp_path / "elsewhere.tif"
    with rasterio.open(path, "w", driver="GTiff", width=10, height=10, count=1, dtype="float32", crs="EPSG:4326",
                       transform=rasterio.transform.from_origin(10.0, 50.0, 0.001, 0.001)) as dst:
        dst.write(np.zeros((1, 10, 10), "float32"))
    return path


def _short(tmp_path: Path) -> Path:
    path = tmp_path / "short.geojson"
    path.write_text(json.dumps({"type": "LineString", "coordinates": [[114.3, 30.5], [114.3005, 30.5]]}))
    return path


@pytest.mark.parametrize("source, flags, phrase", [
    (RIVERS / "xunsi_reach.geojson", ["--when", "2025-05-20T08:00"], "no zone"),
    (RIVERS / "xunsi_waypoints.plan", ["--when", MORNING], "needs a width"),
    (RIVERS / "xunsi_reach.geojson", ["--when", MORNING, "--width", "-5"], "width"),
    (SITE / "river.geojson", ["--when", MORNING, "--dsm", "NO_CRS"], "no CRS"),
    (SITE / "river.geojson", ["--when", MORNING, "--dsm", "ELSEWHERE"], "does not cover the river"),
    ("SHORT", ["--width", "40", "--when", MORNING], "shorter than"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, source, flags, phrase):
    makers = {"NO_CRS": _no_crs, "ELSEWHERE": _elsewhere, "SHORT": _short}
    flags = [str(makers[f](tmp_path)) if f in makers else f for f in flags]
    source = makers[source](tmp_path) if source in makers else source
    code, mission = _import(tmp_path, source, *flags)
    err = capsys.readouterr().err.strip()
    assert code == 2 and mission is None
    assert phrase in err and "\n" not in err and (Path(str(source)).name in err or ".tif:" in err)


def test_a_time_for_a_generated_mission_is_refused_not_ignored(tmp_path, capsys):
    code = main(["fly", "--scenario", "dense", "--when", "now", "--connect", "udpout:127.0.0.1:9",
                 "--out", str(tmp_path / "fly")])
    assert code == 2 and "geographic mission" in capsys.readouterr().err


def test_at_night_the_survey_is_refused_before_any_link(tmp_path):
    _, mission = _import(tmp_path, RIVERS / "xunsi_reach.geojson", "--when", "2025-05-20T20:48+08:00")
    assert "night" in mission.site.refusal()
    summary = fly(mission, FlyConfig("udpout:127.0.0.1:9"), tmp_path / "fly", SimConfig(vehicle="point_mass"),
                  log=lambda _line: None)
    assert not summary["success"] and "night" in summary["refused"]


def test_flown_at_another_time_the_sun_and_the_refusal_follow(tmp_path):
    _, mission = _import(tmp_path, SITE / "river.geojson", "--dsm", str(SITE / "dsm_utm50n.tif"), "--when", MORNING)
    summary = fly(mission, FlyConfig("udpout:127.0.0.1:9", when="2025-05-20T21:00+08:00"), tmp_path / "fly",
                  SimConfig(vehicle="point_mass"), log=lambda _line: None)
    assert "night" in summary["refused"]
    noon = at_time(mission, datetime.fromisoformat("2025-05-20T12:30+08:00"))
    assert noon.world.sun.elevation_deg > 75.0 and noon.world.terrain.sum() < 0.2 * mission.world.terrain.sum()


def test_mission_files_are_checked_against_the_schema(tmp_path, capsys):
    path = tmp_path / "dense.json"
    generate("dense", 1).save(path)
    assert len(Scenario.load(path).obstacles) == 12
    doc = json.loads(path.read_text())
    doc["site"] = {"origin": {"lat": 114.3, "lon": 30.5, "alt_m": 0.0}, "when": MORNING, "water": [[0, 0]] * 4}
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"dense.json: site/origin/lat: 114.3 is greater than the maximum of 90"):
        Scenario.load(path)


def test_mission_windows_on_the_site_marks_a_morning_inside_the_band(tmp_path, capsys):
    _import(tmp_path, SITE / "river.geojson", "--dsm", str(SITE / "dsm_utm50n.tif"), "--when", MORNING)
    assert main(["mission", "windows", str(tmp_path / "mission.json"), "--out", str(tmp_path / "w")]) == 0
    rows = np.genfromtxt(tmp_path / "w" / "windows.csv", delimiter=",", names=True, dtype=None, encoding=None)
    assert len(rows) == 96  # a row every 15 minutes of the local day
    usable = rows[rows["usable"].astype(bool)]
    assert len(usable) and np.all((usable["sun_elevation_deg"] >= 25.0) & (usable["sun_elevation_deg"] <= 47.0))
    noon = rows[np.argmax(rows["sun_elevation_deg"])]
    assert noon["sun_elevation_deg"] > 47.0 and not noon["usable"]  # May at 30.5° N: the sun is too high at noon
    assert (tmp_path / "w" / "windows.png").stat().st_size > 0 and "best" in capsys.readouterr().out.lower()


NIGHT, NOON = datetime.fromisoformat("2025-05-20T13:00+00:00"), datetime.fromisoformat("2025-05-20T04:00+00:00")


def test_a_generated_mission_is_refused_at_night_at_the_parameters_place(tmp_path):
    """No site: the sun is the nodes' latitude/longitude (the paper's site, 114.3° E: 21:00 local at 13:00 UTC)."""
    path = tmp_path / "dense.json"
    generate("dense", 0).save(path)
    place = SunPlace.of_mission(str(path), 30.5, 114.3, 20.0)
    assert "night" in place.refusal(NIGHT) and place.refusal(NOON) == ""
    assert place.refusal(NIGHT) == SunPlace.of_mission("", 30.5, 114.3, 20.0).refusal(NIGHT)
    # at 0° E the same instants are 13:00 and 04:00 local: the refusal follows the place
    assert SunPlace.of_mission(str(path), 30.5, 0.0, 20.0).refusal(NIGHT) == ""


def test_the_segmenter_takes_a_geographic_missions_sun_not_its_parameters(tmp_path):
    _, mission = _import(tmp_path, SITE / "river.geojson", "--when", MORNING)
    core = SegmenterNodeCore(SegmenterNodeConfig(mission_file=str(tmp_path / "mission.json"), latitude=-45.0,
                                                 longitude=-170.0))
    t = mission.site.time.timestamp()
    assert core.sun(t).elevation_deg == pytest.approx(mission.site.sun().elevation_deg, abs=1e-6)
    assert core.sun(t).azimuth_deg == pytest.approx(mission.site.sun().azimuth_deg, abs=1e-6)
