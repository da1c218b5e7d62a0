"""Read a river drawn in a GIS into a :class:`GeoRiver`: GeoJSON (RFC 7946), KML (as Google Earth writes it)
or a QGroundControl plan, with the checks every format shares (coordinates, width, polygon, line).

The line's length in metres and a missing width are checked later, where the river is projected.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

from shapely.geometry import LineString, Polygon
from shapely.validation import explain_validity

from glintguard_sim.mission.geometry import GeoRiver, LonLat
from glintguard_sim.mission.kml import parse_kml
from glintguard_sim.mission.qgc_plan import parse_plan
from glintguard_sim.world.schema import MissionError

# the CRS names that mean WGS 84 lon/lat in a (pre-RFC 7946) GeoJSON "crs" member
_WGS84_CRS = {"urn:ogc:def:crs:OGC:1.3:CRS84", "urn:ogc:def:crs:OGC::CRS84", "urn:ogc:def:crs:EPSG::4326",
              "EPSG:4326"}


def read_source(path: Path, width_m: float | None = None) -> GeoRiver:
    """The river in ``path``, by its suffix: .geojson/.json (GeoJSON), .kml (KML) or .plan (QGroundControl).

    ``width_m`` (the ``--width`` argument), when given, wins over the width the file states (a GeoJSON
    line's ``width_m`` property, a KML ``width_m`` data value, a corridor's ``CorridorWidth``).
    Raises :class:`MissionError` (one line naming the file) on unreadable or invalid input.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".geojson", ".json"):
        river, order = _geojson(path, _read_json(path)), "GeoJSON is lon,lat"
    elif suffix == ".kml":
        river, order = parse_kml(path, _read_bytes(path)), "KML is lon,lat,alt"
    elif suffix == ".plan":
        river, order = parse_plan(path, _read_json(path)), "a QGroundControl plan is lat,lon"
    else:
        raise MissionError(f"{path}: unknown river file type {path.suffix!r} (expected .geojson, .json, .kml or "
                           ".plan; unzip a .kmz to its doc.kml)")
    return _checked(river if width_m is None else replace(river, width_m=width_m), order)


def _read_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as e:
        raise MissionError(f"{path}: cannot read: {e.strerror or e}") from None


def _read_json(path: Path) -> object:
    try:
        return json.loads(_read_bytes(path))
    except json.JSONDecodeError as e:
        raise MissionError(f"{path}: not valid JSON: {e.msg} at line {e.lineno} column {e.colno}") from None
    except UnicodeDecodeError as e:
        raise MissionError(f"{path}: not valid JSON: {e}") from None


def _checked(river: GeoRiver, order: str) -> GeoRiver:
    """``river`` if its coordinates, width, polygon and line are sound, else a MissionError."""
    path = river.source
    ends = [p for p in (river.start, river.goal) if p is not None]
    for lon, lat in (*river.centreline, *river.water, *(p for hole in river.holes for p in hole), *ends):
        if not (math.isfinite(lon) and math.isfinite(lat)):
            raise MissionError(f"{path}: coordinate ({lon}, {lat}) is not a finite number")
        if abs(lat) > 90.0:
            hint = (f"{order}: are they swapped?" if abs(lon) <= 90.0
                    else "projected coordinates? WGS 84 degrees expected")
            raise MissionError(f"{path}: latitude {lat} outside ±90° ({hint})")
        if abs(lon) > 180.0:
            raise MissionError(f"{path}: longitude {lon} outside ±180°")
    w = river.width_m
    if w is not None and (isinstance(w, bool) or not isinstance(w, int | float) or not math.isfinite(w) or w <= 0):
        raise MissionError(f"{path}: width {w!r} m is not a positive number")
    if not river.centreline and not river.water:
        raise MissionError(f"{path}: no centreline (a line) and no water polygon in the file")
    if river.water:
        try:
            water = Polygon(river.water, river.holes)
        except ValueError as e:  # too few coordinates for a ring
            raise MissionError(f"{path}: water polygon is not valid: {e}") from None
        if not water.is_valid:
            raise MissionError(f"{path}: water polygon is not valid: {explain_validity(water)}")
    if river.centreline:
        if len(set(river.centreline)) < 2:
            raise MissionError(f"{path}: centreline has fewer than 2 distinct points")
        if not LineString(river.centreline).is_simple:
            raise MissionError(f"{path}: centreline crosses itself")
    return river


def _geojson(path: Path, doc: object) -> GeoRiver:
    """A GeoJSON FeatureCollection, Feature or bare geometry: a LineString (or one-part MultiLineString) is the
    centreline (``width_m`` property: its width), a Polygon (or one-part MultiPolygon) the water, Points whose
    ``name`` property is start/goal the ends; other features are ignored."""
    if not isinstance(doc, dict):
        raise MissionError(f"{path}: GeoJSON must be an object, not {type(doc).__name__}")
    crs = doc.get("crs")
    crs_props = crs.get("properties") if isinstance(crs, dict) else None
    crs_name = crs_props.get("name") if isinstance(crs_props, dict) else crs
    if crs is not None and crs_name not in _WGS84_CRS:
        raise MissionError(f"{path}: crs {str(crs_name)[:60]} is not WGS 84 lon,lat (RFC 7946 GeoJSON is "
                           "EPSG:4326: export the layer in it)")
    lines: list[tuple[tuple[LonLat, ...], float | None]] = []
    polygons: list[list[tuple[LonLat, ...]]] = []
    ends: dict[str, LonLat] = {}

    def position(value: object) -> LonLat:
        if not (isinstance(value, list) and len(value) >= 2 and all(_is_number(v) for v in value)):
            raise MissionError(f"{path}: position {str(value)[:60]} is not [lon, lat]")
        return float(value[0]), float(value[1])

    def positions(value: object, kind: str) -> tuple[LonLat, ...]:
        if not (isinstance(value, list) and value):
            raise MissionError(f"{path}: {kind} coordinates {str(value)[:60]} are not a list of positions")
        return tuple(position(v) for v in value)

    def single(geom: dict, kind: str) -> object:
        """The coordinates of a geometry, or of the one part of a Multi geometry."""
        coords = geom.get("coordinates")
        if kind.startswith("Multi"):
            if not (isinstance(coords, list) and len(coords) == 1):
                parts = len(coords) if isinstance(coords, list) else "no"
                raise MissionError(f"{path}: {kind} with {parts} parts (expected one: merge them)")
            return coords[0]
        return coords

    def geometry(geom: object, props: dict) -> None:
        kind = geom.get("type") if isinstance(geom, dict) else None
        if kind in ("LineString", "MultiLineString"):
            width = props.get("width_m")
            if width is not None and not _is_number(width):
                raise MissionError(f"{path}: width_m property {str(width)[:60]!r} is not a number")
            lines.append((positions(single(geom, kind), kind), None if width is None else float(width)))
        elif kind in ("Polygon", "MultiPolygon"):
            rings = single(geom, kind)
            if not (isinstance(rings, list) and rings):
                raise MissionError(f"{path}: {kind} without rings")
            polygons.append([positions(ring, kind) for ring in rings])
        elif kind == "Point":
            name = str(props.get("name", "")).strip().lower()
            if name in ("start", "goal"):
                if name in ends:
                    raise MissionError(f"{path}: two points named {name}")
                ends[name] = position(geom.get("coordinates"))
        elif kind == "GeometryCollection":
            for g in _list(path, geom, "geometries"):
                geometry(g, props)
        elif kind != "MultiPoint":
            raise MissionError(f"{path}: unknown GeoJSON geometry type {str(kind)[:40]!r}")

    def feature(obj: object) -> None:
        if not (isinstance(obj, dict) and obj.get("type") == "Feature"):
            raise MissionError(f"{path}: FeatureCollection member {str(obj)[:60]} is not a Feature")
        props = obj.get("properties")
        if obj.get("geometry") is not None:
            geometry(obj["geometry"], props if isinstance(props, dict) else {})

    if doc.get("type") == "FeatureCollection":
        for f in _list(path, doc, "features"):
            feature(f)
    elif doc.get("type") == "Feature":
        feature(doc)
    else:
        geometry(doc, {})
    if len(lines) > 1 or len(polygons) > 1:
        raise MissionError(f"{path}: {len(lines)} lines and {len(polygons)} polygons (expected at most one of each)")
    line, width = lines[0] if lines else ((), None)
    exterior, *holes = polygons[0] if polygons else [()]
    return GeoRiver(str(path), centreline=line, water=exterior, width_m=width, start=ends.get("start"),
                    goal=ends.get("goal"), holes=tuple(holes))


def _list(path: Path, obj: dict, key: str) -> list:
    value = obj.get(key)
    if not isinstance(value, list):
        raise MissionError(f"{path}: {obj.get('type')} without a {key} list")
    return value


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)
