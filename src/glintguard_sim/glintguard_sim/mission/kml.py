"""KML 2.2 (as Google Earth or QGIS write it) → :class:`GeoRiver`, before the shared checks of ``sources``.

A Placemark's LineString is the centreline (its ExtendedData ``width_m``: the width), a Polygon
(outerBoundaryIs, innerBoundaryIs rings) the water, Points in Placemarks named start/goal the ends; a
MultiGeometry may hold any of them. Elements in the KML 2.2 namespace or in none are read.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from pathlib import Path

from glintguard_sim.mission.geometry import GeoRiver, LonLat
from glintguard_sim.world.schema import MissionError

KML_NS = "http://www.opengis.net/kml/2.2"
_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


def parse_kml(path: Path, data: bytes) -> GeoRiver:
    """The river in the KML document ``data`` read from ``path`` (coordinates not yet range-checked)."""
    try:
        root = ET.fromstring(data)
    except ET.ParseError as e:
        raise MissionError(f"{path}: not valid XML: {e}") from None
    ns, _, local = root.tag[1:].rpartition("}") if root.tag.startswith("{") else ("", "", root.tag)
    if local != "kml" or ns not in (KML_NS, ""):
        raise MissionError(f"{path}: root element {root.tag} is not a KML 2.2 <kml>")

    def q(*names: str) -> str:
        """An ElementTree path of the given KML element names."""
        return "/".join(f"{{{ns}}}{n}" if ns else n for n in names)

    lines: list[tuple[tuple[LonLat, ...], float | None]] = []
    polygons: list[tuple[tuple[LonLat, ...], tuple[tuple[LonLat, ...], ...]]] = []
    ends: dict[str, LonLat] = {}
    for placemark in root.iter(q("Placemark")):
        name = (placemark.findtext(q("name")) or "").strip().lower()
        for geom in _geometries(placemark, q):
            if geom.tag == q("LineString"):
                lines.append((_coordinates(path, geom, q), _width(path, placemark, q)))
            elif geom.tag == q("Polygon"):
                outer = geom.find(q("outerBoundaryIs", "LinearRing"))
                if outer is None:
                    raise MissionError(f"{path}: Polygon without outerBoundaryIs/LinearRing")
                holes = tuple(_coordinates(path, ring, q) for ring in geom.iterfind(q("innerBoundaryIs", "LinearRing")))
                polygons.append((_coordinates(path, outer, q), holes))
            elif name in ("start", "goal"):  # a Point
                if name in ends:
                    raise MissionError(f"{path}: two Placemarks named {name}")
                ends[name] = _coordinates(path, geom, q)[0]
    if len(lines) > 1 or len(polygons) > 1:
        raise MissionError(f"{path}: {len(lines)} LineStrings and {len(polygons)} Polygons (expected at most one "
                           "of each)")
    line, width = lines[0] if lines else ((), None)
    water, holes = polygons[0] if polygons else ((), ())
    return GeoRiver(str(path), centreline=line, water=water, width_m=width, start=ends.get("start"),
                    goal=ends.get("goal"), holes=holes)


def _geometries(element: ET.Element, q: Callable[..., str]) -> Iterator[ET.Element]:
    """The LineString, Polygon and Point children of ``element``, through nested MultiGeometry."""
    for child in element:
        if child.tag == q("MultiGeometry"):
            yield from _geometries(child, q)
        elif child.tag in (q("LineString"), q("Polygon"), q("Point")):
            yield child


def _coordinates(path: Path, element: ET.Element, q: Callable[..., str]) -> tuple[LonLat, ...]:
    """The lon,lat[,alt] tuples of ``element``'s <coordinates> (whitespace between tuples, none inside)."""
    text = (element.findtext(q("coordinates")) or "").strip()
    if not text:
        raise MissionError(f"{path}: {element.tag.rpartition('}')[2]} without coordinates")
    points = []
    for token in re.sub(r"\s*,\s*", ",", text).split():
        fields = token.split(",")
        if len(fields) not in (2, 3) or not all(_NUMBER.fullmatch(f) for f in fields):
            raise MissionError(f"{path}: KML coordinate {token[:60]!r} is not lon,lat[,alt]")
        points.append((float(fields[0]), float(fields[1])))
    return tuple(points)


def _width(path: Path, placemark: ET.Element, q: Callable[..., str]) -> float | None:
    """The Placemark's ``width_m`` ExtendedData value (Data/value, or SchemaData/SimpleData as QGIS writes)."""
    text = placemark.findtext(q("ExtendedData", "Data") + "[@name='width_m']/" + q("value"))
    if text is None:
        text = placemark.findtext(q("ExtendedData", "SchemaData", "SimpleData") + "[@name='width_m']")
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        raise MissionError(f"{path}: width_m {text.strip()[:60]!r} is not a number") from None
