"""River source readers (mission/sources.py, kml.py, qgc_plan.py): the hand-written files in data/rivers (a
~410 m reach of the Xunsi River, Wuchang, Wuhan) read back to the numbers written in them, and every bad
input is a one-line MissionError that names the file."""

import json
from pathlib import Path

import pytest

from glintguard_sim.mission.sources import read_source
from glintguard_sim.world.schema import MissionError

DATA = Path(__file__).parent / "data" / "rivers"

# (lon, lat) as written in the sample files (the .plan files write the same points lat first)
LINE = ((114.30012, 30.50008), (114.30118, 30.50031), (114.30221, 30.50042), (114.30325, 30.50027),
        (114.30431, 30.49998))
WATER = ((114.30000, 30.49992), (114.30118, 30.50015), (114.30221, 30.50026), (114.30325, 30.50011),
         (114.30445, 30.49981), (114.30445, 30.50013), (114.30325, 30.50043), (114.30221, 30.50058),
         (114.30118, 30.50047), (114.30000, 30.50024), (114.30000, 30.49992))
ISLAND = ((114.30210, 30.50048), (114.30210, 30.50053), (114.30232, 30.50053), (114.30232, 30.50048),
          (114.30210, 30.50048))
START, GOAL = (114.30030, 30.50011), (114.30420, 30.50001)


def test_geojson_line_polygon_island_and_named_ends():
    river = read_source(DATA / "xunsi_reach.geojson")
    assert river.source == str(DATA / "xunsi_reach.geojson")
    assert river.centreline == LINE and river.water == WATER and river.holes == (ISLAND,)
    assert river.width_m == 35.0 and river.altitude_m is None
    assert (river.start, river.goal) == (START, GOAL)  # the "boat ramp" point is ignored


def test_geojson_polygon_alone():
    river = read_source(DATA / "xunsi_water_only.geojson")
    assert river.water == WATER and river.holes == () and river.centreline == () and river.width_m is None


def test_kml_as_google_earth_writes_it():
    river = read_source(DATA / "xunsi_reach.kml")
    assert river.centreline == LINE and river.water == WATER and river.holes == (ISLAND,)
    assert river.width_m == 32.0 and (river.start, river.goal) == (START, GOAL)


def test_plan_waypoints_lat_lon_swapped_back_and_median_altitude():
    river = read_source(DATA / "xunsi_waypoints.plan")
    assert river.centreline == LINE  # not the take-off on the bank; speed, camera and RTL items skipped
    assert river.altitude_m == 40.0  # the median of 40, 40, 42, 40, 39.5 (their mean is 40.3)
    assert river.width_m is None and river.water == () and river.start is None


def test_plan_corridor_scan():
    river = read_source(DATA / "xunsi_corridor.plan")
    assert river.centreline == LINE  # the polyline, not the transects QGC generated from it
    assert river.width_m == 35.0 and river.altitude_m == 45.0


@pytest.mark.parametrize("name", ["xunsi_reach.geojson", "xunsi_reach.kml", "xunsi_corridor.plan",
                                  "xunsi_waypoints.plan"])
def test_width_argument_wins_over_the_file(name):
    assert read_source(DATA / name, width_m=50.0).width_m == 50.0


def _write(tmp_path: Path, name: str, content: object) -> Path:
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    return path


def _line(coords=LINE, **props) -> dict:
    return {"type": "Feature", "properties": props, "geometry": {"type": "LineString", "coordinates": coords}}


def _polygon(*rings) -> dict:
    return {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": list(rings)}}


def _point(name: str, coords) -> dict:
    return {"type": "Feature", "properties": {"name": name}, "geometry": {"type": "Point", "coordinates": coords}}


def _collection(*features) -> dict:
    return {"type": "FeatureCollection", "features": list(features)}


def _kml(placemarks: str, ns: str = ' xmlns="http://www.opengis.net/kml/2.2"') -> str:
    return f'<?xml version="1.0" encoding="UTF-8"?>\n<kml{ns}><Document>{placemarks}</Document></kml>\n'


def _coords(points) -> str:
    return "\n".join(f"{lon},{lat},0" for lon, lat in points)


def _kml_line(points=LINE, extra: str = "") -> str:
    return f"<Placemark><name>centreline</name>{extra}<LineString><coordinates>{_coords(points)}" \
           "</coordinates></LineString></Placemark>"


def _kml_polygon(points=WATER) -> str:
    return f"<Placemark><Polygon><outerBoundaryIs><LinearRing><coordinates>{_coords(points)}</coordinates>" \
           "</LinearRing></outerBoundaryIs></Polygon></Placemark>"


def _width_data(value: str) -> str:
    return f'<ExtendedData><Data name="width_m"><value>{value}</value></Data></ExtendedData>'


def _waypoint(lat, lon, alt=40.0, command=16) -> dict:
    return {"type": "SimpleItem", "command": command, "frame": 3, "autoContinue": True,
            "params": [0, 0, 0, None, lat, lon, alt]}


def _corridor(polyline, width=35) -> dict:
    return {"type": "ComplexItem", "complexItemType": "CorridorScan", "version": 2, "CorridorWidth": width,
            "EntryPoint": 0, "polyline": polyline, "TransectStyleComplexItem": {"Items": []}}


def _plan(*items) -> dict:
    return {"fileType": "Plan", "version": 1, "mission": {"version": 2, "items": list(items)}}


LAT_LON = [[lat, lon] for lon, lat in LINE]


@pytest.mark.parametrize("name, content", [
    ("bare.geojson", {"type": "LineString", "coordinates": LINE}),
    ("feature.json", _line()),
    ("multi.geojson", {"type": "MultiLineString", "coordinates": [LINE]}),
    ("collection.geojson", {"type": "GeometryCollection", "geometries": [{"type": "LineString", "coordinates": LINE}]}),
    ("plain.kml", _kml(_kml_line(), ns="")),
    ("multigeometry.kml", _kml("<Placemark><MultiGeometry><LineString><coordinates>" + _coords(LINE) +
                               "</coordinates></LineString></MultiGeometry></Placemark>")),
    ("old_items.plan", _plan(*({"type": "SimpleItem", "command": 16, "coordinate": [lat, lon, 40],
                                "params": [0, 0, 0, 0]} for lat, lon in LAT_LON))),
    ("skipped.plan", _plan(_waypoint(0, 0), *(_waypoint(lat, lon) for lat, lon in LAT_LON),
                           _waypoint(None, None, command=17), _waypoint(30.49985, 114.30005, command=21))),
])
def test_other_forms_give_the_same_centreline(tmp_path, name, content):
    assert read_source(_write(tmp_path, name, content)).centreline == LINE


def test_one_part_multipolygon_and_qgis_schema_data_width(tmp_path):
    multi = {"type": "MultiPolygon", "coordinates": [[WATER, ISLAND]]}
    river = read_source(_write(tmp_path, "multi.geojson", multi))
    assert river.water == WATER and river.holes == (ISLAND,)
    qgis = '<ExtendedData><SchemaData schemaUrl="#river"><SimpleData name="width_m">28.5</SimpleData>' \
           '</SchemaData></ExtendedData>'
    assert read_source(_write(tmp_path, "qgis.kml", _kml(_kml_line(extra=qgis)))).width_m == 28.5


BOWTIE = ((114.300, 30.500), (114.301, 30.501), (114.301, 30.500), (114.300, 30.501), (114.300, 30.500))
CROSSING = ((114.300, 30.500), (114.302, 30.502), (114.302, 30.500), (114.300, 30.502))
SWAPPED = tuple((lat, lon) for lon, lat in LINE)


@pytest.mark.parametrize("name, content, phrase", [
    # every format: unreadable or unknown
    ("absent.geojson", None, "cannot read"),
    ("river.shp", "", "unknown river file type '.shp'"),
    ("truncated.geojson", '{"type": "FeatureCollection", "features": [', "not valid JSON"),
    ("truncated.plan", '{"fileType": "Plan", ', "not valid JSON"),
    ("truncated.kml", "<kml><Document><Placemark>", "not valid XML"),
    # GeoJSON
    ("swapped.geojson", _collection(_line(SWAPPED)),
     "latitude 114.30012 outside ±90° (GeoJSON is lon,lat: are they swapped?)"),
    ("projected.geojson", _collection(_line([[500000, 3375000], [500400, 3375000]])), "projected coordinates?"),
    ("utm.geojson", dict(_collection(_line()), crs={"type": "name", "properties": {"name": "EPSG:32650"}}),
     "crs EPSG:32650 is not WGS 84"),
    ("nan.geojson", '{"type": "LineString", "coordinates": [[NaN, 30.5], [114.3, 30.5]]}', "not a finite number"),
    ("strings.geojson", _line([["114.3", "30.5"], ["114.31", "30.5"]]), "is not [lon, lat]"),
    ("points_only.geojson", _collection(_point("start", START), _point("goal", GOAL)), "no centreline"),
    ("zero_width.geojson", _line(width_m=0), "width 0.0 m is not a positive number"),
    ("word_width.geojson", _line(width_m="wide"), "width_m property 'wide' is not a number"),
    ("bowtie.geojson", _polygon(BOWTIE), "water polygon is not valid: Self-intersection"),
    ("island_outside.geojson", _polygon(WATER, [[114.31, 30.51], [114.31, 30.511], [114.311, 30.511],
                                                [114.31, 30.51]]), "water polygon is not valid: Hole lies outside"),
    ("two_points_ring.geojson", _polygon([[114.3, 30.5], [114.301, 30.5], [114.3, 30.5]]),
     "water polygon is not valid"),
    ("crossing.geojson", _line(CROSSING), "centreline crosses itself"),
    ("one_point.geojson", _line([[114.3, 30.5], [114.3, 30.5]]), "fewer than 2 distinct points"),
    ("two_lines.geojson", _collection(_line(), _line()), "2 lines and 0 polygons"),
    ("two_parts.geojson", {"type": "MultiLineString", "coordinates": [LINE, LINE]}, "MultiLineString with 2 parts"),
    ("two_starts.geojson", _collection(_line(), _point("start", START), _point("Start", GOAL)),
     "two points named start"),
    ("not_geojson.json", [1, 2], "GeoJSON must be an object"),
    # KML
    ("gpx.kml", '<gpx xmlns="http://www.topografix.com/GPX/1/1"/>', "is not a KML 2.2 <kml>"),
    ("swapped.kml", _kml(_kml_line(SWAPPED)),
     "latitude 114.30012 outside ±90° (KML is lon,lat,alt: are they swapped?)"),
    ("points_only.kml", _kml("<Placemark><name>start</name><Point><coordinates>114.3003,30.50011</coordinates>"
                             "</Point></Placemark>"), "no centreline"),
    ("word_width.kml", _kml(_kml_line(extra=_width_data("wide"))), "width_m 'wide' is not a number"),
    ("negative_width.kml", _kml(_kml_line(extra=_width_data("-5"))), "width -5.0 m is not a positive number"),
    ("semicolons.kml", _kml(_kml_line().replace(",", ";")), "is not lon,lat[,alt]"),
    ("empty_line.kml", _kml("<Placemark><LineString><coordinates> </coordinates></LineString></Placemark>"),
     "LineString without coordinates"),
    ("bowtie.kml", _kml(_kml_polygon(BOWTIE)), "water polygon is not valid: Self-intersection"),
    ("crossing.kml", _kml(_kml_line(CROSSING)), "centreline crosses itself"),
    ("two_polygons.kml", _kml(_kml_polygon() + _kml_polygon()), "0 LineStrings and 2 Polygons"),
    # QGroundControl plan
    ("mission.plan", {"fileType": "Mission", "mission": {"items": []}}, "not a QGroundControl plan"),
    ("no_items.plan", {"fileType": "Plan", "mission": {}}, "no mission.items list"),
    ("no_positions.plan", _plan(_waypoint(30.49985, 114.30005, command=22), _waypoint(0, 0, 0, command=20)),
     "no waypoint with a position"),
    ("swapped.plan", _plan(*(_waypoint(lon, lat) for lon, lat in LINE)),
     "latitude 114.30012 outside ±90° (a QGroundControl plan is lat,lon: are they swapped?)"),
    ("word_latitude.plan", _plan(_waypoint("abc", 114.3), _waypoint(30.5, 114.31)),
     "mission item 1: latitude 'abc' is not a number"),
    ("short_params.plan", _plan({"type": "SimpleItem", "command": 16, "params": [0, 0, 0, 0]}),
     "mission item 1 has neither 7 params nor a [lat, lon, alt] coordinate"),
    ("zero_corridor.plan", _plan(_corridor(LAT_LON, width=0)), "width 0.0 m is not a positive number"),
    ("string_corridor.plan", _plan(_corridor(LAT_LON, width="35")), "CorridorWidth '35' is not a number"),
    ("swapped_corridor.plan", _plan(_corridor([[lon, lat] for lon, lat in LINE])),
     "latitude 114.30012 outside ±90° (a QGroundControl plan is lat,lon: are they swapped?)"),
    ("point_corridor.plan", _plan(_corridor([[30.5, 114.3], [30.5, 114.3]])), "fewer than 2 distinct points"),
    ("two_corridors.plan", _plan(_corridor(LAT_LON), _corridor(LAT_LON)), "2 CorridorScan items"),
])
def test_bad_input_is_one_line_naming_the_file(tmp_path, name, content, phrase):
    path = tmp_path / name if content is None else _write(tmp_path, name, content)
    with pytest.raises(MissionError) as e:
        read_source(path)
    message = str(e.value)
    assert message.startswith(f"{path}: ") and phrase in message and "\n" not in message, message


@pytest.mark.parametrize("width", [0.0, -3.0, float("nan")])
def test_bad_width_argument(width):
    with pytest.raises(MissionError, match=r"xunsi_waypoints\.plan: width .* m is not a positive number"):
        read_source(DATA / "xunsi_waypoints.plan", width_m=width)
