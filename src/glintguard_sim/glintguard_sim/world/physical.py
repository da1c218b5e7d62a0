"""The ``physical`` family: shadows from the sun, tree belts on the banks (a DSM) and drifting clouds.

The truth is a raster world, not super-ellipsoids: a point is in shadow when
its 2 m cell is shadowed by the DSM (cast for the scenario's sun) or when it
lies inside a cloud's shadow polygon at that time; only water counts. Image
quality also loses the high-glint pixels (Cox–Munk, SeaDAS 0.005, wind from
the clouds' drift). The
planners see only what the shadow predictor makes of the observed shadow
mask (ellipses, EKF tracks), never this truth.

Sun: 15 July 2024 between 09:00 and 15:00 local time (UTC+8) at 30.5° N,
114.3° E (a river in Hubei), from the seed; clouds 800–1500 m high, drifting
with a 1.5–4 m/s wind, placed so that their shadows cross the river about
when a cruising UAV gets there.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime, timedelta, timezone
from functools import cached_property

import numpy as np
from matplotlib.path import Path
from scipy.ndimage import gaussian_filter
from scipy.spatial import cKDTree

from glintguard_common.river import River
from shadow_predictor.glint import GLINT_HIGH, glint_radiance
from shadow_predictor.raster import Raster
from shadow_predictor.shadows import Cloud, cast_shadows, water_mask
from shadow_predictor.sun import SunPosition, sun_position

CELL_M = 2.0
PLACE = (30.5, 114.3)


@dataclass(frozen=True, eq=False)
class PhysicalWorld:
    water: Raster  # bool
    dsm: Raster  # heights above the water [m]
    sun: SunPosition
    clouds: tuple[Cloud, ...]
    wind_speed: float = 3.0  # at 10 m, for the glint model [m/s]
    wind_toward_deg: float = 0.0
    utc: str = ""  # the sun's instant (ISO 8601), when known

    def glinted(self, xy: np.ndarray, camera_position: np.ndarray) -> np.ndarray:
        """True where the water seen from ``camera_position`` is high glint (SeaDAS 0.005)."""
        return glint_radiance(xy, camera_position, self.sun, self.wind_speed, self.wind_toward_deg) > GLINT_HIGH

    @cached_property
    def terrain_everywhere(self) -> np.ndarray:
        """DSM shadow on land and water (static over a mission: the sun moves < 0.3° in a minute)."""
        return cast_shadows(self.dsm, self.sun).mask.data

    @cached_property
    def terrain(self) -> np.ndarray:
        """DSM shadow on water."""
        return self.terrain_everywhere & self.water.data

    @cached_property
    def _terrain_tree(self) -> cKDTree | None:
        iy, ix = np.nonzero(self.terrain)
        if len(iy) == 0:
            return None
        xs, ys = self.water.centres()
        return cKDTree(np.column_stack((xs[ix], ys[iy])))

    @property
    def wind(self) -> tuple[float, float]:
        return self.wind_speed, self.wind_toward_deg

    def on_water(self, xy: np.ndarray) -> np.ndarray:
        return self.water.sample(xy, False)

    def shaded(self, xy: np.ndarray, t: float) -> np.ndarray:
        """(n, 2) points → True where the ground or water there is in shadow at time t."""
        shadow = self.water.like(self.terrain_everywhere).sample(xy, False)
        for cloud in self.clouds:
            shadow |= Path(cloud.shadow_outline(self.sun, t)).contains_points(xy)
        return shadow

    def in_shadow(self, xy: np.ndarray, t: float) -> np.ndarray:
        """(n, 2) points → True where the water there is in shadow at time t."""
        return self.shaded(xy, t) & self.on_water(xy)

    def observed_mask(self, t: float) -> Raster:
        """The whole shadow-on-water raster at time t (what a perfect detector would report)."""
        xs, ys = self.water.centres()
        gx, gy = np.meshgrid(xs, ys)
        pts = np.column_stack((gx.ravel(), gy.ravel()))
        return self.water.like(self.in_shadow(pts, t).reshape(self.water.shape))

    def distance_to_shadow(self, xy: np.ndarray, t: float) -> float:
        """Horizontal distance from a point to the nearest shadowed water at time t (0 inside)."""
        if self.in_shadow(xy[None], t)[0]:
            return 0.0
        best = np.inf
        if self._terrain_tree is not None:
            best = max(self._terrain_tree.query(xy)[0] - self.water.cell / 2.0, 0.0)
        for cloud in self.clouds:
            poly = cloud.shadow_outline(self.sun, t)
            a, b = poly, np.roll(poly, -1, axis=0)
            ab = b - a
            u = np.clip(np.sum((xy - a) * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
            best = min(best, float(np.min(np.linalg.norm(a + u[:, None] * ab - xy, axis=1))))
        return float(best)

    def flight(self, positions: np.ndarray, times: np.ndarray) -> tuple[bool, float]:
        """(collided, min distance) of a flight against the raster truth (docs/metrics.md): a UAV is
        "in" a shadow obstacle when the water below it is shadowed (the columns span the flight band)."""
        below = any(self.in_shadow(p[None, :2], t)[0] for p, t in zip(positions, times, strict=True))
        dist = min(self.distance_to_shadow(p[:2], t) for p, t in zip(positions, times, strict=True))
        return bool(below), float(dist)

    def to_dict(self) -> dict:
        return {"grid": {"origin": list(self.water.origin), "cell_m": self.water.cell},
                "water": self.water.data.astype(int).tolist(), "dsm_m": np.round(self.dsm.data, 2).tolist(),
                "sun": {"azimuth_deg": self.sun.azimuth_deg, "elevation_deg": self.sun.elevation_deg},
                "clouds": [{"outline0": c.outline.tolist(), "base_height_m": c.base_height_m,
                            "velocity": c.velocity.tolist()} for c in self.clouds],
                "wind": {"speed_mps": self.wind_speed, "toward_deg": self.wind_toward_deg}, "utc": self.utc,
                "shadow_model": "terrain: the DSM as a bilinear surface, shadowed where it rises above the sun ray "
                                "(shadow_predictor.shadows.cast_shadows); "
                                "cloud: outline0 + velocity*t - base_height*tan(zenith) toward the sun; "
                                "only water cells count"}

    @classmethod
    def from_dict(cls, d: dict) -> PhysicalWorld:
        origin, cell = tuple(d["grid"]["origin"]), float(d["grid"]["cell_m"])
        return cls(Raster(np.array(d["water"], dtype=bool), origin, cell), Raster(np.array(d["dsm_m"]), origin, cell),
                   SunPosition(d["sun"]["azimuth_deg"], d["sun"]["elevation_deg"]),
                   tuple(Cloud(np.array(c["outline0"]), c["base_height_m"], np.array(c["velocity"]))
                         for c in d["clouds"]), d["wind"]["speed_mps"], d["wind"]["toward_deg"], d.get("utc", ""))


def make_world(river: River, rng: np.random.Generator, cruise_speed: float) -> PhysicalWorld:
    lo = river.centerline.min(axis=0) - 60.0
    hi = river.centerline.max(axis=0) + 60.0
    nx, ny = np.ceil((hi - lo) / CELL_M).astype(int)
    grid = Raster(np.zeros((ny, nx)), (float(lo[0]), float(lo[1])), CELL_M)
    water = water_mask(grid, river)
    # tree belts: patchy canopy 8–22 m high within 25 m of the water, smoothed
    land = ~water.data
    near = gaussian_filter(water.data.astype(float), 25.0 / CELL_M) > 0.02
    canopy = gaussian_filter(rng.uniform(0.0, 1.0, (ny, nx)), 3.0)
    trees = land & near & (canopy > np.quantile(canopy, 0.45))
    dsm = grid.like(np.where(trees, 8.0 + 14.0 * (canopy - canopy.min()) / np.ptp(canopy), 0.0))
    hour = rng.uniform(9.0, 15.0)
    when = datetime(2024, 7, 15, tzinfo=timezone(timedelta(hours=8))) + timedelta(hours=hour)
    sun = sun_position(when, *PLACE)
    wind_dir = rng.uniform(0.0, 2.0 * np.pi)
    wind = rng.uniform(1.5, 4.0) * np.array([np.cos(wind_dir), np.sin(wind_dir)])
    clouds = []
    th = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
    for _ in range(int(rng.integers(3, 6))):
        s = rng.uniform(100.0, river.length - 80.0)
        t_ref = s / cruise_speed
        h = rng.uniform(800.0, 1500.0)
        radius = rng.uniform(12.0, 28.0) * (1.0 + 0.25 * np.sin(3 * th + rng.uniform(0, 6.3)))
        blob = np.column_stack((radius * np.cos(th), radius * 0.7 * np.sin(th)))
        shadow_centre = river.point_at(s) + rng.normal(0.0, 0.3) * river.half_width_at(s)
        offset = Cloud(blob, h, wind).shadow_outline(sun) - blob  # where a cloud at the origin lands, t = 0
        clouds.append(Cloud(blob + shadow_centre - offset[0] - wind * t_ref, h, wind))
    # the surface wind roughens the water for the glint model (toward = the clouds' drift, clockwise from north)
    toward = float(np.degrees(np.arctan2(wind[0], wind[1])) % 360.0)
    return PhysicalWorld(water, dsm, sun, tuple(clouds), float(np.linalg.norm(wind)), toward,
                         when.astimezone(UTC).isoformat())
