"""What a river source file says, before projection: WGS 84 longitude/latitude, as drawn."""

from __future__ import annotations

from dataclasses import dataclass, field

LonLat = tuple[float, float]


@dataclass(frozen=True)
class GeoRiver:
    """A river as a GIS user draws it (lon, lat in degrees, WGS 84).

    ``centreline``: the survey line, start to goal (may be empty when only ``water`` is given);
    ``water``: the water polygon's exterior ring (may be empty when only a line is given);
    ``width_m``: the river's width for a line without a polygon (from the file, or None);
    ``start``/``goal``: named points that override the line's ends; ``altitude_m``: a survey
    altitude the file states (a QGroundControl plan's items), or None.
    """

    source: str  # the file's path, for messages
    centreline: tuple[LonLat, ...] = ()
    water: tuple[LonLat, ...] = ()
    width_m: float | None = None
    start: LonLat | None = None
    goal: LonLat | None = None
    altitude_m: float | None = None
    holes: tuple[tuple[LonLat, ...], ...] = field(default=())  # islands in the water polygon
