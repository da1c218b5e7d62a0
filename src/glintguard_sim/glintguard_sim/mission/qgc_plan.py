"""A QGroundControl .plan (JSON, ``"fileType": "Plan"``) → :class:`GeoRiver`, before the shared checks of
``sources``. QGroundControl writes positions lat,lon (the reverse of GeoJSON and KML).

* A ``CorridorScan`` complex item: its ``polyline`` ([[lat, lon], ...]) is the centreline, its
  ``CorridorWidth`` the width and its camera's ``DistanceToSurface`` the altitude. The transects QGC
  generated from it (``TransectStyleComplexItem.Items``) and any simple items around it are ignored.
* Otherwise the SimpleItems with a waypoint-like NAV command, in order, are the centreline and the median
  of their altitudes the altitude. Position: ``params[4:7]`` (lat, lon, alt) as QGroundControl writes them now,
  or the older ``coordinate`` [lat, lon, alt] next to 4 params. Items at lat/lon null or 0,0 are skipped, and
  so are take-off and landing (the launch point on the bank is no part of the river).

The geofence, rally points and planned home position are not read.
"""

from __future__ import annotations

import statistics
from pathlib import Path

from glintguard_sim.mission.geometry import GeoRiver, LonLat
from glintguard_sim.world.schema import MissionError

# MAV_CMD_NAV_ WAYPOINT, LOITER_UNLIM, LOITER_TURNS, LOITER_TIME, LOITER_TO_ALT, SPLINE_WAYPOINT
WAYPOINT_COMMANDS = frozenset({16, 17, 18, 19, 31, 82})


def parse_plan(path: Path, doc: object) -> GeoRiver:
    """The river in the decoded plan ``doc`` read from ``path`` (coordinates not yet range-checked)."""
    file_type = doc.get("fileType") if isinstance(doc, dict) else None
    if file_type != "Plan":
        raise MissionError(f"{path}: not a QGroundControl plan (fileType {str(file_type)[:40]!r}, expected 'Plan')")
    mission = doc.get("mission")
    items = mission.get("items") if isinstance(mission, dict) else None
    if not isinstance(items, list):
        raise MissionError(f"{path}: no mission.items list")
    for n, item in enumerate(items, 1):
        if not isinstance(item, dict):
            raise MissionError(f"{path}: mission item {n} is not an object")
    corridors = [(n, item) for n, item in enumerate(items, 1)
                 if item.get("type") == "ComplexItem" and item.get("complexItemType") == "CorridorScan"]
    if len(corridors) > 1:
        raise MissionError(f"{path}: {len(corridors)} CorridorScan items (expected one)")
    if corridors:
        return _corridor(path, *corridors[0])
    line: list[LonLat] = []
    altitudes: list[float] = []
    for n, item in enumerate(items, 1):
        if item.get("type") != "SimpleItem" or item.get("command") not in WAYPOINT_COMMANDS:
            continue
        params, coordinate = item.get("params"), item.get("coordinate")
        if isinstance(params, list) and len(params) == 7:
            lat, lon, alt = params[4:7]
        elif isinstance(coordinate, list) and len(coordinate) == 3:
            lat, lon, alt = coordinate
        else:
            raise MissionError(f"{path}: mission item {n} has neither 7 params nor a [lat, lon, alt] coordinate")
        where = f"mission item {n}"
        lat = _number(path, where, "latitude", lat)
        lon = _number(path, where, "longitude", lon)
        alt = _number(path, where, "altitude", alt)
        if lat is None or lon is None or lat == lon == 0.0:
            continue
        line.append((lon, lat))
        if alt is not None:
            altitudes.append(alt)
    if not line:
        raise MissionError(f"{path}: no waypoint with a position and no CorridorScan item in mission.items")
    return GeoRiver(str(path), centreline=tuple(line), altitude_m=statistics.median(altitudes) if altitudes else None)


def _corridor(path: Path, n: int, item: dict) -> GeoRiver:
    where = f"mission item {n} (CorridorScan)"
    polyline = item.get("polyline")
    if not (isinstance(polyline, list) and polyline):
        raise MissionError(f"{path}: {where} has no polyline")
    line = []
    for vertex in polyline:
        if not (isinstance(vertex, list) and len(vertex) >= 2):
            raise MissionError(f"{path}: {where}: polyline vertex {str(vertex)[:60]} is not [lat, lon]")
        lat, lon = _number(path, where, "latitude", vertex[0]), _number(path, where, "longitude", vertex[1])
        if lat is None or lon is None:
            raise MissionError(f"{path}: {where}: polyline vertex {str(vertex)[:60]} is not [lat, lon]")
        line.append((lon, lat))
    width = _number(path, where, "CorridorWidth", item.get("CorridorWidth"))
    transects = item.get("TransectStyleComplexItem")
    camera = transects.get("CameraCalc") if isinstance(transects, dict) else None
    altitude = camera.get("DistanceToSurface") if isinstance(camera, dict) else None
    return GeoRiver(str(path), centreline=tuple(line), width_m=width,
                    altitude_m=_number(path, where, "DistanceToSurface", altitude))


def _number(path: Path, where: str, what: str, value: object) -> float | None:
    """``value`` as a float (None stays None: QGC writes NaN as null), or a MissionError if not a number."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MissionError(f"{path}: {where}: {what} {str(value)[:40]!r} is not a number")
    return float(value)
