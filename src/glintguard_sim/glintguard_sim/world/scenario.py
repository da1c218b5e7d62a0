"""River scenarios, deterministic from (family, seed), with a JSON form anyone can read.

A river of about 500 m: its centerline y(x) and half-width w(x) are cubic
splines through random control points every 100 m, resampled every 2 m of arc.
Obstacles are 3-D super-ellipsoid shadow columns drifting with constant
velocity and growing or shrinking linearly (clamped at 0.5 m):

    centre(t) = centre0 + velocity·t,   semi_axes(t) = max(semi_axes0 + growth·t, 0.5)

Families (the paper's §4.2.3 plus one for DFAA):
* ``sparse``: 5–7 obstacles scattered across the river.
* ``dense``: 12 obstacles crowded on and near the centerline, so that flying
  the centerline collides.
* ``narrow``: shadows along both banks leave a narrow clear channel over the
  middle 40 % of the river (see glintguard_sim.world.narrow).
* ``physical``: no super-ellipsoids; the truth is a raster world of tree
  shadows and cloud shadows (see glintguard_sim.world.physical).
Every obstacle is placed for the time t_ref = s/V0 at which a UAV at cruise
speed reaches it; pairs near each other at those times keep a passable gap.
"""

from __future__ import annotations

import json
import math
from bisect import bisect_left
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numba import njit
from scipy.interpolate import CubicSpline

from glintguard_common.river import River
from glintguard_common.superellipsoid import MIN_SEMI_AXIS_M, ObstacleArrays, SuperEllipsoid
from glintguard_sim.world.narrow import NARROW_RIVER_M, narrow_obstacles
from glintguard_sim.world.physical import PhysicalWorld, make_world
from glintguard_sim.world.schema import validated
from shadow_predictor.site import Site

FAMILIES = ("sparse", "dense", "narrow", "physical")
KINDS = (*FAMILIES, "site")  # a scenario's ``family``: a generated family, or an imported site
SCHEMA = "glintguard.scenario/1"


@dataclass(frozen=True)
class Scenario:
    family: str
    seed: int
    river: River
    obstacles: tuple[SuperEllipsoid, ...]
    start: np.ndarray
    goal: np.ndarray
    goal_radius: float
    time_limit: float
    survey_altitude: float
    world: PhysicalWorld | None = None  # the raster truth of the ``physical`` family and of imported sites
    site: Site | None = None  # where on the Earth an imported mission is (``glintguard mission import``)

    def obstacle_arrays(self) -> ObstacleArrays:
        return ObstacleArrays.from_obstacles(list(self.obstacles))

    def to_dict(self) -> dict:
        return {
            "schema": SCHEMA,
            "family": self.family,
            "seed": self.seed,
            "frame": "ENU map frame, metres; z is height above the water surface",
            "obstacle_model": {
                "gamma": "sum_j |x'_j/(lambda_j*s_j(t))|^(2*e_j), x' = Rz(yaw)^T (P - centre(t)); "
                         "inside if gamma <= 1 (true obstacles: lambda = 1)",
                "centre": "centre(t) = centre0 + velocity * t",
                "semi_axes": f"s(t) = max(semi_axes0 + growth * t, {MIN_SEMI_AXIS_M})",
                "shadow_on_water": "the horizontal section: |x'/a|^(2p) + |y'/b|^(2q) <= 1",
            },
            "river": {"centerline": self.river.centerline.tolist(),
                      "half_width": self.river.half_width.tolist(),
                      "water": "points whose distance to the centerline polyline <= the half-width "
                               "interpolated at the foot point"},
            "start": self.start.tolist(), "goal": self.goal.tolist(),
            "goal_radius_m": self.goal_radius, "time_limit_s": self.time_limit,
            "survey_altitude_m": self.survey_altitude,
            "obstacles": [{"id": o.obstacle_id, "centre0": o.center.tolist(), "yaw": o.yaw,
                           "semi_axes0": o.semi_axes.tolist(), "exponents": o.exponents.tolist(),
                           "velocity": o.velocity.tolist(), "growth": o.growth.tolist()}
                          for o in self.obstacles],
            **({"world": self.world.to_dict()} if self.world is not None else {}),
            **({"site": self.site.to_dict()} if self.site is not None else {}),
        }

    @classmethod
    def from_dict(cls, d: dict) -> Scenario:
        if d.get("schema") != SCHEMA:
            raise ValueError(f"not a {SCHEMA} document")
        obstacles = tuple(SuperEllipsoid(center=o["centre0"], semi_axes=o["semi_axes0"], exponents=o["exponents"],
                                         yaw=o["yaw"], velocity=o["velocity"], growth=o["growth"],
                                         obstacle_id=o["id"]) for o in d["obstacles"])
        return cls(d["family"], int(d["seed"]), River(np.array(d["river"]["centerline"]),
                                                      np.array(d["river"]["half_width"])),
                   obstacles, np.array(d["start"], float), np.array(d["goal"], float),
                   float(d["goal_radius_m"]), float(d["time_limit_s"]), float(d["survey_altitude_m"]),
                   PhysicalWorld.from_dict(d["world"]) if "world" in d else None,
                   Site.from_dict(d["site"]) if "site" in d else None)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=1))

    @classmethod
    def load(cls, path: str | Path) -> Scenario:
        """A mission file, checked against its JSON Schema (``world/mission.schema.json``) first."""
        return cls.from_dict(validated(path))


def make_river(rng: np.random.Generator, length: float = 540.0, width_range=(60.0, 120.0),
               meander: float = 35.0, spacing: float = 2.0) -> River:
    xs = np.linspace(0.0, length, int(round(length / 100.0)) + 1)
    ys = rng.uniform(-meander, meander, len(xs))
    ys[0] = 0.0
    ws = rng.uniform(*width_range, len(xs)) / 2.0
    fy, fw = CubicSpline(xs, ys, bc_type="natural"), CubicSpline(xs, ws, bc_type="natural")
    x = np.linspace(0.0, length, int(length * 4) + 1)
    pts = np.stack((x, fy(x)), axis=1)
    arc = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))))
    s = np.arange(0.0, arc[-1], spacing)
    xr = np.interp(s, arc, x)
    half = np.clip(fw(xr), width_range[0] / 2.0, width_range[1] / 2.0)
    return River(np.stack((xr, fy(xr)), axis=1), half)


@dataclass(frozen=True)
class FamilySpec:
    count: tuple[int, int]  # inclusive range
    semi_axis: tuple[float, float]
    lateral_sigma: float  # lateral offset ~ N(0, σ·half-width), clipped to ±1.1
    speed: tuple[float, float]
    growth: float  # |growth| ≤ this [m/s]
    gap_m: float  # free horizontal gap kept between neighbouring obstacles


SPECS = {
    "sparse": FamilySpec((5, 7), (8.0, 16.0), 0.5, (0.2, 1.0), 0.06, 30.0),
    "dense": FamilySpec((12, 12), (7.0, 14.0), 0.3, (0.2, 1.0), 0.06, 22.0),
}


class _Draw(NamedTuple):
    """One sampled obstacle, not yet accepted: its parameters at t = 0 and its t_ref."""

    center: np.ndarray  # (3,)
    semi_axes: np.ndarray  # (3,) clamped at 1 m
    exponents: tuple[float, float]
    yaw: float
    velocity: np.ndarray  # (3,)
    growth: np.ndarray  # (3,)
    t_ref: float  # when a UAV at cruise speed reaches it

    def obstacle(self, oid: int) -> SuperEllipsoid:
        return SuperEllipsoid(center=self.center, semi_axes=self.semi_axes, exponents=[*self.exponents, 2.0],
                              yaw=self.yaw, velocity=self.velocity, growth=self.growth, obstacle_id=oid)

    @property
    def radius_factor(self) -> float:
        """The farthest point of |x/a|^{2p} + |y/b|^{2p} = 1 is at most max(a, b)·2^{1/2 − 1/(2p)}
        from the centre (p the larger horizontal exponent)."""
        return 2.0 ** (0.5 - 0.5 / max(self.exponents))


def _sample_obstacle(rng: np.random.Generator, river: River, spec: FamilySpec,
                     s_range: tuple[float, float], cruise: float, normals: dict[int, tuple]) -> _Draw:
    """One obstacle drawn for arc length s ~ U(s_range); ``normals`` caches each segment's unit normal."""
    s = rng.uniform(*s_range)
    arc = river.arc_length
    i = min(bisect_left(arc, s), len(arc) - 2)  # np.searchsorted's index
    if i not in normals:
        tan = river.centerline[i + 1] - river.centerline[i]
        tan = tan / np.linalg.norm(tan)
        normals[i] = (-float(tan[1]), float(tan[0]))
    nx, ny = normals[i]
    lat = min(max(rng.normal(0.0, spec.lateral_sigma), -1.1), 1.1) * np.interp(s, arc, river.half_width)
    s_on = min(max(s, arc[0]), arc[-1])  # river.point_at(s)
    ref_x = np.interp(s_on, arc, river.centerline[:, 0]) + lat * nx
    ref_y = np.interp(s_on, arc, river.centerline[:, 1]) + lat * ny
    a, b = rng.uniform(*spec.semi_axis, 2)
    p, q = rng.choice([1.0, 2.0], 2)
    heading = rng.uniform(0, 2 * np.pi)
    vel = rng.uniform(*spec.speed) * np.array([np.cos(heading), np.sin(heading), 0.0])
    gx, gy = rng.uniform(-spec.growth, spec.growth, 2)
    t_ref = s / cruise
    axes0 = np.array([a - gx * t_ref, b - gy * t_ref, 55.0])
    center0 = np.array([ref_x - vel[0] * t_ref, ref_y - vel[1] * t_ref, 80.0])
    return _Draw(center0, np.maximum(axes0, 1.0), (float(p), float(q)), float(rng.uniform(0, np.pi)), vel,
                 np.array([gx, gy, 0.0]), t_ref)


@njit(cache=True)
def _radius(ax: float, ay: float, gx: float, gy: float, factor: float, t: float) -> float:
    """Radius of a vertical cylinder around an obstacle at time t."""
    return max(max(ax + gx * t, MIN_SEMI_AXIS_M), max(ay + gy * t, MIN_SEMI_AXIS_M)) * factor


@njit(cache=True)
def _clear(d: np.ndarray, zones: np.ndarray, placed: np.ndarray, gap: float) -> bool:
    """Is the draw ``d`` (cx, cy, vx, vy, ax, ay, gx, gy, factor, t_ref) 40 m clear of the zones (x, y, t)
    and ``gap`` clear of each placed row it meets within 15 s of, at 7 times spanning both encounters
    ± 6 s?"""
    for z in range(zones.shape[0]):
        x, y, t = zones[z, 0], zones[z, 1], zones[z, 2]
        if math.hypot(d[0] + d[2] * t - x, d[1] + d[3] * t - y) < _radius(d[4], d[5], d[6], d[7], d[8], t) + 40.0:
            return False
    for j in range(placed.shape[0]):
        o = placed[j]
        if abs(d[9] - o[9]) >= 15.0:
            continue
        lo, hi = min(d[9], o[9]) - 6.0, max(d[9], o[9]) + 6.0
        for k in range(7):
            t = max(lo + k * (hi - lo) / 6.0, 0.0)
            dist = math.hypot(d[0] - o[0] + (d[2] - o[2]) * t, d[1] - o[1] + (d[3] - o[3]) * t)
            if dist < _radius(d[4], d[5], d[6], d[7], d[8], t) + _radius(o[4], o[5], o[6], o[7], o[8], t) + gap:
                return False
    return True


def _row(d: _Draw) -> list[float]:
    """The horizontal parameters ``_clear`` reads."""
    return [*d.center[:2], *d.velocity[:2], *d.semi_axes[:2], *d.growth[:2], d.radius_factor, d.t_ref]


def generate(family: str, seed: int, cruise_speed: float = 10.0, altitude: float = 100.0) -> Scenario:
    """The scenario of (family, seed): the same inputs always give the same scenario."""
    if family not in FAMILIES:
        raise ValueError(f"unknown scenario family {family!r}; choose from {FAMILIES}")
    if seed < 0:
        raise ValueError("seed must be >= 0")
    rng = np.random.default_rng([FAMILIES.index(family), seed])
    river = make_river(rng, length=NARROW_RIVER_M if family == "narrow" else 540.0)
    start = np.append(river.point_at(20.0), altitude)
    goal = np.append(river.point_at(river.length - 20.0), altitude)
    time_limit = 2.0 * river.length / cruise_speed + 20.0
    world = None
    if family == "narrow":
        obstacles = narrow_obstacles(river, cruise_speed)
    elif family == "physical":
        obstacles, world = (), make_world(river, rng, cruise_speed)
    else:
        spec = SPECS[family]
        target = int(rng.integers(spec.count[0], spec.count[1] + 1))
        zones = np.array([[*start[:2], 0.0], [*goal[:2], (river.length - 40.0) / cruise_speed]])
        placed: list[_Draw] = []
        rows = np.empty((0, 10))
        normals: dict[int, tuple] = {}
        for _ in range(4000):
            if len(placed) == target:
                break
            draw = _sample_obstacle(rng, river, spec, (70.0, river.length - 70.0), cruise_speed, normals)
            row = _row(draw)
            if _clear(np.array(row), zones, rows, spec.gap_m):
                placed.append(draw)
                rows = np.vstack((rows, row))
        obstacles = tuple(d.obstacle(i) for i, d in enumerate(placed))
    return Scenario(family, seed, river, tuple(obstacles), start, goal, 15.0, time_limit, altitude, world)
