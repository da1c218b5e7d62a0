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
  middle 40 % of the river (see glintguard_sim.narrow).
* ``physical``: no super-ellipsoids; the truth is a raster world of tree
  shadows and cloud shadows (see glintguard_sim.physical).
Every obstacle is placed for the time t_ref = s/V0 at which a UAV at cruise
speed reaches it; pairs near each other at those times keep a passable gap.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.interpolate import CubicSpline

from glintguard_common.river import River
from glintguard_common.superellipsoid import MIN_SEMI_AXIS_M, ObstacleArrays, SuperEllipsoid
from glintguard_sim.narrow import NARROW_RIVER_M, narrow_obstacles
from glintguard_sim.physical import PhysicalWorld, make_world

FAMILIES = ("sparse", "dense", "narrow", "physical")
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
    world: PhysicalWorld | None = None  # the raster truth of the ``physical`` family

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
                   PhysicalWorld.from_dict(d["world"]) if "world" in d else None)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=1))

    @classmethod
    def load(cls, path: str | Path) -> Scenario:
        return cls.from_dict(json.loads(Path(path).read_text()))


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
                     s_range: tuple[float, float], cruise: float) -> _Draw:
    s = rng.uniform(*s_range)
    proj_pt = river.point_at(s)
    i = min(int(np.searchsorted(river.arc_length, s)), len(river.centerline) - 2)
    tan = river.centerline[i + 1] - river.centerline[i]
    tan /= np.linalg.norm(tan)
    normal = np.array([-tan[1], tan[0]])
    lat = np.clip(rng.normal(0.0, spec.lateral_sigma), -1.1, 1.1) * river.half_width_at(s)
    ref_xy = proj_pt + lat * normal
    a, b = rng.uniform(*spec.semi_axis, 2)
    p, q = rng.choice([1.0, 2.0], 2)
    heading = rng.uniform(0, 2 * np.pi)
    vel = rng.uniform(*spec.speed) * np.array([np.cos(heading), np.sin(heading), 0.0])
    growth = rng.uniform(-spec.growth, spec.growth, 2)
    t_ref = s / cruise
    axes0 = np.array([a, b, 55.0]) - np.append(growth, 0.0) * t_ref
    center0 = np.append(ref_xy, 80.0) - vel * t_ref
    return _Draw(center0, np.maximum(axes0, 1.0), (float(p), float(q)), float(rng.uniform(0, np.pi)), vel,
                 np.append(growth, 0.0), t_ref)


def _radius(semi_axes: np.ndarray, growth: np.ndarray, factor: np.ndarray | float, t: np.ndarray) -> np.ndarray:
    """Radius of a vertical cylinder around an obstacle at times t (horizontal axes (…, 2))."""
    axes = np.maximum(semi_axes + growth * t[..., None], MIN_SEMI_AXIS_M)
    return axes.max(axis=-1) * factor


class _Placed:
    """The draws accepted so far, with their horizontal parameters stacked (P, ·) so that a new
    draw is tested against all of them at once."""

    def __init__(self) -> None:
        self.draws: list[_Draw] = []
        self._rows: list[tuple] = []

    def add(self, d: _Draw) -> None:
        self.draws.append(d)
        self._rows.append((d.center[:2], d.velocity[:2], d.semi_axes[:2], d.growth[:2], d.radius_factor, d.t_ref))
        self.center, self.velocity, self.semi_axes, self.growth, self.factor, self.t_ref = (
            np.array(col) for col in zip(*self._rows, strict=True))

    def compatible(self, d: _Draw, start: np.ndarray, goal: np.ndarray, goal_time: float, gap: float) -> bool:
        """Clear of the start and goal zones, and a ``gap`` from every placed obstacle the UAV
        meets within 15 s of it, at 7 times spanning both encounters ± 6 s."""
        factor = d.radius_factor
        for pt, t in ((start, 0.0), (goal, goal_time)):
            if np.linalg.norm(d.center[:2] + d.velocity[:2] * t - pt[:2]) < \
                    _radius(d.semi_axes[:2], d.growth[:2], factor, np.array(t)) + 40.0:
                return False
        if not self.draws:
            return True
        near = np.abs(d.t_ref - self.t_ref) < 15.0
        if not near.any():
            return True
        t_other = self.t_ref[near]
        t = np.maximum(np.linspace(np.minimum(d.t_ref, t_other) - 6.0, np.maximum(d.t_ref, t_other) + 6.0, 7,
                                   axis=-1), 0.0)  # (P, 7)
        dist = np.linalg.norm((d.center[:2] - self.center[near])[:, None]
                              + (d.velocity[:2] - self.velocity[near])[:, None] * t[..., None], axis=-1)
        clear = _radius(d.semi_axes[:2], d.growth[:2], factor, t) \
            + _radius(self.semi_axes[near][:, None], self.growth[near][:, None], self.factor[near][:, None], t) + gap
        return not np.any(dist < clear)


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
        placed = _Placed()
        goal_time = (river.length - 40.0) / cruise_speed
        for _ in range(4000):
            if len(placed.draws) == target:
                break
            draw = _sample_obstacle(rng, river, spec, (70.0, river.length - 70.0), cruise_speed)
            if placed.compatible(draw, start, goal, goal_time, spec.gap_m):
                placed.add(draw)
        obstacles = tuple(d.obstacle(i) for i, d in enumerate(placed.draws))
    return Scenario(family, seed, river, tuple(obstacles), start, goal, 15.0, time_limit, altitude, world)
