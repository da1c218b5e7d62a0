"""A mission's place on the Earth: its geodetic origin, the water polygon, the survey's date and time.

The ``map`` frame of a geographic mission is the ENU tangent plane at ``origin``
(``glintguard_common.geodesy.LocalFrame``); ``origin.alt_amsl`` is the water surface's altitude
above mean sea level, so map z is the height above the water, as in every other mission. The sun
comes from here: ``sun()`` at the origin and the survey time (pvlib), one source for the CLI and
the nodes. A generated mission (``glintguard scenario``) has no site: its ``SunPlace`` is the nodes'
``latitude``/``longitude`` parameters (the paper's site), and the same refusal applies to it.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from functools import cached_property, lru_cache
from pathlib import Path

from glintguard_common.geodesy import GeoPoint, LocalFrame
from shadow_predictor.sun import SunPosition, sun_position

ALTITUDE_REFERENCE = "AMSL (mean sea level, as MAVLink reports it); WGS 84 horizontal datum"
HOME_REFERENCE = "home: the water's altitude is unknown (no DSM, no --water-altitude); the take-off point's is used"
MIN_SUN_ELEVATION_DEG = 10.0  # below this the survey is refused: the banks shade most of the water
PAPER_SITE = GeoPoint(30.5, 114.3, 20.0)  # the place of a mission without a site (the paper's river, Wuhan)


def parse_when(text: str) -> datetime:
    """An ISO 8601 time with its zone (``2025-05-20T08:30+08:00``); a time without one is refused."""
    try:
        when = datetime.fromisoformat(text)
    except ValueError as err:
        raise ValueError(f"not an ISO 8601 time: {text!r}") from err
    if when.tzinfo is None:
        raise ValueError(f"the time {text!r} has no zone: add one (e.g. +08:00 or Z)")
    return when


SUN_SAMPLE_S = 60  # pvlib is evaluated at whole minutes; the sun between them is interpolated


@lru_cache(maxsize=16)
def _sun_at(second: int, lat: float, lon: float, alt_amsl: float) -> SunPosition:
    return sun_position(datetime.fromtimestamp(second, UTC), lat, lon, alt_amsl)


@dataclass(frozen=True)
class SunPlace:
    """Where the sun is taken, and whether the survey can be flown there at a given time."""

    origin: GeoPoint
    min_sun_elevation_deg: float = MIN_SUN_ELEVATION_DEG

    def sun(self, when: datetime) -> SunPosition:
        """The sun at ``when``: its direction interpolated between pvlib's at the whole minutes around
        it, then normalised. The nodes ask at 10 Hz and one SPA evaluation costs about 4 ms; the sun
        turns 0.25° a minute along a smooth arc, so the chord is within 1e-4° of it (the azimuth is
        not interpolated itself: near the zenith it can swing fast)."""
        if when.tzinfo is None:
            raise ValueError("the time must be time-zone aware (a naive time is ambiguous)")
        t = when.timestamp()
        start = math.floor(t / SUN_SAMPLE_S) * SUN_SAMPLE_S
        here = (self.origin.lat, self.origin.lon, self.origin.alt_amsl)
        a, b = _sun_at(start, *here), _sun_at(start + SUN_SAMPLE_S, *here)
        w = (t - start) / SUN_SAMPLE_S
        return SunPosition.toward((1.0 - w) * a.direction_enu + w * b.direction_enu)

    def refusal(self, when: datetime) -> str:
        """Why the survey cannot be flown at ``when`` ("" if it can): night, or a sun too low. Nothing
        observed is not nothing to avoid: at night every shadow is invisible, not gone."""
        sun = self.sun(when)
        t = when.isoformat(timespec="seconds")
        if sun.below_horizon:
            return f"night at the site at {t} (sun {sun.elevation_deg:.1f}° elevation): nothing can be observed"
        if sun.elevation_deg < self.min_sun_elevation_deg:
            return (f"sun {sun.elevation_deg:.1f}° above the horizon at {t}, below the survey's minimum "
                    f"{self.min_sun_elevation_deg:g}°: the banks shade the water (see glintguard mission windows)")
        return ""

    @classmethod
    def of_mission(cls, mission_file: str, latitude: float, longitude: float, altitude_m: float) -> SunPlace:
        """The mission's site, or for a mission without one (or none given) the parameters' place."""
        site = Site.from_mission(mission_file) if mission_file else None
        return site.place if site is not None else cls(GeoPoint(latitude, longitude, altitude_m))


def survey_refusal(mission_file: str, predictor_yaml: str, when: datetime) -> str:
    """The launch's check before it starts anything: ``SunPlace.refusal`` at the mission's site, or for a
    generated mission at the place of the predictor's parameter file."""
    from glintguard_common.params import load_node_params

    yaml = load_node_params(predictor_yaml, "shadow_predictor")
    place = [float(yaml.get(k, d)) for k, d in (("latitude", PAPER_SITE.lat), ("longitude", PAPER_SITE.lon),
                                                 ("site_altitude_m", PAPER_SITE.alt_amsl))]
    return SunPlace.of_mission(mission_file, *place).refusal(when)


@dataclass(frozen=True)
class Site:
    origin: GeoPoint
    when: str  # ISO 8601 with its zone: the survey's planned start
    water: tuple[tuple[float, float], ...]  # the water polygon's exterior ring in the map frame [m]
    holes: tuple[tuple[tuple[float, float], ...], ...] = ()
    source: str = ""  # the file it was imported from
    min_sun_elevation_deg: float = MIN_SUN_ELEVATION_DEG
    fence: tuple[tuple[float, float], ...] = ()  # the geofence's ring: the water plus a margin (map frame)
    altitude_known: bool = True  # False: heights are above the take-off point (its altitude taken as the water's)

    @cached_property
    def frame(self) -> LocalFrame:
        return LocalFrame(self.origin)

    @property
    def time(self) -> datetime:
        return parse_when(self.when)

    @property
    def place(self) -> SunPlace:
        return SunPlace(self.origin, self.min_sun_elevation_deg)

    def sun(self, after_s: float = 0.0, when: datetime | None = None) -> SunPosition:
        """The sun at the site, ``after_s`` seconds after ``when`` (default: the mission's time)."""
        return self.place.sun((when or self.time) + timedelta(seconds=after_s))

    def refusal(self, when: datetime | None = None) -> str:
        """Why the survey cannot be flown at ``when`` (default: the mission's time); "" if it can."""
        return self.place.refusal(when or self.time)

    def to_dict(self) -> dict:
        return {"origin": {"lat": self.origin.lat, "lon": self.origin.lon, "alt_m": self.origin.alt_amsl,
                           "alt_reference": ALTITUDE_REFERENCE if self.altitude_known else HOME_REFERENCE,
                           "datum": "WGS 84"},
                "frame": "ENU (REP-103) tangent plane at the origin, pyproj topocentric; z above the water",
                "when": self.when, "water": [list(p) for p in self.water],
                "holes": [[list(p) for p in h] for h in self.holes], "fence": [list(p) for p in self.fence],
                "source": self.source,
                "min_sun_elevation_deg": self.min_sun_elevation_deg}

    @classmethod
    def from_mission(cls, path: str | Path) -> Site | None:
        """The site of a mission file (None for a generated mission, which has none)."""
        try:
            d = json.loads(Path(path).read_text()).get("site")
            return None if d is None else cls.from_dict(d)
        except (OSError, AttributeError, KeyError, TypeError, ValueError) as err:
            raise ValueError(f"{path}: not a mission file with a valid site ({err})") from err

    @classmethod
    def from_dict(cls, d: dict) -> Site:
        o = d["origin"]
        parse_when(d["when"])
        return cls(GeoPoint(float(o["lat"]), float(o["lon"]), float(o["alt_m"])), d["when"],
                   tuple(tuple(map(float, p)) for p in d["water"]),
                   tuple(tuple(tuple(map(float, p)) for p in h) for h in d.get("holes", [])),
                   d.get("source", ""), float(d.get("min_sun_elevation_deg", MIN_SUN_ELEVATION_DEG)),
                   tuple(tuple(map(float, p)) for p in d.get("fence", [])),
                   not str(o.get("alt_reference", ALTITUDE_REFERENCE)).startswith("home"))


if __name__ == "__main__":  # python -m shadow_predictor.site MISSION PREDICTOR_YAML WHEN: the refusal, or nothing
    import sys

    print(survey_refusal(sys.argv[1], sys.argv[2], parse_when(sys.argv[3])))
