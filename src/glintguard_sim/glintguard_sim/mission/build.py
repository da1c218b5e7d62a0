"""A river drawn in a GIS (``GeoRiver``) + a DSM + a time → a mission (a ``Scenario`` with a ``Site``).

* Frame: the ENU tangent plane at the river's start on the water surface (``LocalFrame``, pyproj).
* Water: the drawn polygon, else a band of the given width around the line; rasterised on 2 m cells
  (shapely) for the truth and the shadow predictor.
* Centreline: the drawn line, else a polygon's cross-section midpoints along its principal axis, from
  the end nearer the polygon's first vertex (draw the line for a strongly meandering reach).
  Resampled every 2 m; its half-width at each vertex is the distance to the nearer bank (a line off
  the middle gets the narrower side).
* Geofence: the water polygon grown by 30 m (the bridge joins the transit corridor to it once it knows
  where the vehicle took off).
* Terrain: the DSM resampled onto the grid (``mission.dsm``), heights above the water surface; no DSM,
  no terrain shadows. The sun at the origin and the mission's time (pvlib); no clouds are predicted.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.validation import explain_validity

from glintguard_common.geodesy import GeoPoint, LocalFrame
from glintguard_common.river import River
from glintguard_common.vehicle_model import TRACKING_P99_M, planner_margins
from glintguard_sim.mission.dsm import relative_heights, resample_dsm
from glintguard_sim.mission.geometry import GeoRiver
from glintguard_sim.world.physical import CELL_M, PhysicalWorld
from glintguard_sim.world.scenario import Scenario
from glintguard_sim.world.schema import MissionError
from shadow_predictor.raster import Raster
from shadow_predictor.site import MIN_SUN_ELEVATION_DEG, Site, parse_when
from sim_bridge.anchor import FENCE_MARGIN_M

SPACING_M = 2.0  # centreline vertex spacing, as the generated rivers
MIN_SURVEY_M = 100.0  # the planner needs this much river between start and goal (its horizon is ~50 m)
GOAL_RADIUS_M = 15.0
DEFAULT_ALTITUDE_M = 100.0  # the paper's survey altitude, without --survey-altitude or the plan's
START_CLEARANCE_M = 12.0  # the start keeps this far from the predicted shadow (the planner's margin + 6 m)
# the goal, so far that its whole arrival circle lies outside every vehicle's margin: a goal nearer the shadow is
# approached head-on at cruise speed while the MPC's rollouts reach beyond it into the margin, so an autopilot
# running a few metres behind its targets meets an infeasible cycle short of the circle and is led away
GOAL_CLEARANCE_M = GOAL_RADIUS_M + max(planner_margins(v)[0] for v in TRACKING_P99_M)
BANK_MARGIN_M = 60.0  # the grid and the DSM cover the water and this much of its banks


@dataclass(frozen=True)
class ImportOptions:
    when: str  # ISO 8601 with zone
    width_m: float | None = None  # overrides the file's
    survey_altitude_m: float | None = None  # default: the file's (a .plan's items), else 100 m
    dsm: Path | None = None
    water_altitude_m: float | None = None  # AMSL; default: the DSM's water surface, else the take-off point's
    cruise_speed: float = 10.0
    min_sun_elevation_deg: float = MIN_SUN_ELEVATION_DEG


def build_mission(river: GeoRiver, opts: ImportOptions, log=print) -> Scenario:
    """The mission; ``log`` hears of every end moved out of the predicted shadow."""
    src = river.source
    try:
        parse_when(opts.when)
    except ValueError as err:
        raise MissionError(f"{src}: {err}") from err
    width = opts.width_m if opts.width_m is not None else river.width_m
    if width is not None and not (np.isfinite(width) and width > 0):
        raise MissionError(f"{src}: the river width must be a positive number of metres, got {width}")
    if not river.water and width is None:
        raise MissionError(f"{src}: a centreline without a water polygon needs a width (width_m or --width)")
    first = river.centreline[0] if river.centreline else river.water[0]
    frame = LocalFrame(GeoPoint(first[1], first[0], opts.water_altitude_m or 0.0))
    line, water = _geometry(river, frame, width)
    grid = _grid(water)
    xs, ys = grid.centres()
    gx, gy = np.meshgrid(xs, ys)
    on_water = shapely.contains_xy(water, gx, gy)
    if opts.dsm is not None:  # the DSM fixes the water surface's altitude (unless given), the frame's origin
        needed = shapely.contains_xy(water.buffer(20.0), gx, gy)
        heights, surface = relative_heights(opts.dsm, resample_dsm(opts.dsm, frame, grid), on_water, needed,
                                            opts.water_altitude_m)
        # the tangent plane at the surface's altitude: the drawn geometry moves by h·d/R (millimetres), the
        # DSM sampled above is kept
        frame = LocalFrame(GeoPoint(first[1], first[0], surface))
        line, water = _geometry(river, frame, width)
    else:
        heights = np.zeros(grid.shape)
    centre = _resample(line)
    start, goal = _ends(river, frame, centre, water)
    half = _half_widths(centre, water, src)
    fence = Polygon(water.buffer(FENCE_MARGIN_M).exterior).simplify(1.0)
    site = Site(frame.origin, opts.when, tuple(map(tuple, np.round(water.exterior.coords, 3))),
                tuple(tuple(map(tuple, np.round(h.coords, 3))) for h in water.interiors), src,
                opts.min_sun_elevation_deg, tuple(map(tuple, np.round(fence.exterior.coords, 3))),
                opts.dsm is not None or opts.water_altitude_m is not None)
    world = PhysicalWorld(grid.like(on_water), grid.like(heights), site.sun(), (), utc=site.time.isoformat())
    survey = River(np.asarray(centre.coords), half)
    s_start, s_goal = centre.project(start), centre.project(goal)
    if s_goal - s_start < MIN_SURVEY_M:
        raise MissionError(f"{src}: the survey from start to goal is {max(s_goal - s_start, 0):.0f} m along the "
                           f"river, shorter than the {MIN_SURVEY_M:.0f} m the planner needs (or start after goal)")
    if site.refusal():  # not flyable at this time (the fly refuses): the ends stay where they were drawn
        start_xy, goal_xy = np.array(start.coords[0]), np.array(goal.coords[0])
    else:
        start_xy = _clear(world, survey, s_start, +1.0, "start", START_CLEARANCE_M, log, src)
        goal_xy = _clear(world, survey, s_goal, -1.0, "goal", GOAL_CLEARANCE_M, log, src)
    altitude = next((a for a in (opts.survey_altitude_m, river.altitude_m) if a is not None), DEFAULT_ALTITUDE_M)
    if not (np.isfinite(altitude) and altitude > 0):
        raise MissionError(f"{src}: the survey altitude must be a positive number of metres above the water, "
                           f"got {altitude}")
    return Scenario("site", 0, survey, (), np.append(start_xy, altitude), np.append(goal_xy, altitude),
                    GOAL_RADIUS_M, 2.0 * (s_goal - s_start) / opts.cruise_speed + 60.0, altitude, world, site)


def _geometry(river: GeoRiver, frame: LocalFrame, width: float | None) -> tuple[LineString, Polygon]:
    """The centreline and the water polygon in the frame, checked."""
    src = river.source

    def local(points) -> np.ndarray:
        lonlat = np.asarray(points, float)
        return frame.to_enu(lonlat[:, 0], lonlat[:, 1])[:, :2]

    water = None
    if river.water:
        water = Polygon(local(river.water), [local(h) for h in river.holes])
        if not water.is_valid:
            raise MissionError(f"{src}: the water polygon is not valid ({explain_validity(water)})")
    if river.centreline:
        line = LineString(local(river.centreline))
        if not line.is_simple:
            raise MissionError(f"{src}: the centreline crosses itself")
    else:
        line = _derived_centreline(water, src)
    if water is None:
        water = line.buffer(width / 2.0, cap_style="flat")
    elif not water.buffer(1.0).contains(line if not river.centreline else line.interpolate(0.5, normalized=True)):
        raise MissionError(f"{src}: the centreline does not run over the water polygon" +
                           ("" if river.centreline else " (an island or a meander: draw the line)"))
    return line, water


def _derived_centreline(water: Polygon, src: str) -> LineString:
    """Midpoints of the polygon's cross-sections every 10 m along its principal axis."""
    ring = np.asarray(water.exterior.coords)
    centre = ring.mean(axis=0)
    axis = np.linalg.svd(ring - centre, full_matrices=False)[2][0]
    normal = np.array([-axis[1], axis[0]])
    along = (ring - centre) @ axis
    span = 4.0 * float(np.ptp(ring @ normal)) + 1.0
    mids = []
    for a in np.arange(along.min() + 5.0, along.max() - 5.0, 10.0):
        p = centre + a * axis
        cut = water.intersection(LineString([p - span * normal, p + span * normal]))
        parts = [g for g in getattr(cut, "geoms", [cut]) if g.length > 0]
        if parts:  # the widest channel where an island splits the section
            mids.append(np.asarray(max(parts, key=lambda g: g.length).centroid.coords)[0])
    if len(mids) < 2:
        raise MissionError(f"{src}: the water polygon is too small to derive a centreline: draw the line")
    if np.linalg.norm(mids[0] - ring[0]) > np.linalg.norm(mids[-1] - ring[0]):
        mids.reverse()  # the survey starts at the end nearer the polygon's first vertex
    return LineString(mids)


def _resample(line: LineString) -> LineString:
    s = np.arange(0.0, line.length, SPACING_M)
    return LineString([line.interpolate(d).coords[0] for d in np.append(s, line.length)])


def _clear(world: PhysicalWorld, river: River, s: float, step: float, name: str, clearance_m: float, log,
           src: str) -> np.ndarray:
    """The point nearest the centreline at ``s`` that keeps ``clearance_m`` from the predicted
    shadow: across the river first, then along it in the direction of ``step`` (the planner can
    neither start nor finish inside a shadow)."""
    for k in range(int(river.length / 2.0)):
        here = s + step * 2.0 * k
        if not 0.0 <= here <= river.length:
            break
        p, half = river.point_at(here), float(river.half_width_at(here))
        a, b = river.point_at(min(here + 1.0, river.length)), river.point_at(max(here - 1.0, 0.0))
        normal = np.array([b[1] - a[1], a[0] - b[0]]) / np.linalg.norm(a - b)
        reach = 2.0 * np.arange(int(0.35 * half) + 1)  # 0, ±2 m, ... within 70 % of the half-width
        for off in sorted(np.concatenate((reach, -reach[1:])), key=abs):
            q = p + off * normal
            if world.on_water(q[None])[0] and world.distance_to_shadow(q, 0.0) >= clearance_m:
                if k or abs(off) > 1e-9:
                    log(f"the {name} lies within {clearance_m:.0f} m of the predicted shadow at the mission's "
                        f"time: moved {2.0 * k:.0f} m along the river and {abs(off):.0f} m across it")
                return q
    raise MissionError(f"{src}: the river has no {name} clear of the predicted shadow at the mission's time: "
                       "choose another time (glintguard mission windows)")


def _half_widths(centre: LineString, water: Polygon, src: str) -> np.ndarray:
    """At each vertex, the distance along the river's normal to the nearer bank (≥ 1 m; a vertex whose
    normal only touches the water, as at a flat end, takes its neighbours')."""
    pts = np.asarray(centre.coords)
    tangent = np.gradient(pts, axis=0)
    normal = np.column_stack((-tangent[:, 1], tangent[:, 0])) / np.linalg.norm(tangent, axis=1)[:, None]
    span = float(np.hypot(*np.ptp(np.asarray(water.exterior.coords), axis=0)))
    cuts = shapely.intersection(water, shapely.linestrings(np.stack((pts - span * normal, pts + span * normal), 1)))
    half = np.full(len(pts), np.nan)
    for i, cut in enumerate(cuts):
        p = Point(pts[i])
        parts = [g for g in getattr(cut, "geoms", [cut]) if g.distance(p) < 1e-6 and g.length > 0]
        if parts:
            ends = np.asarray(parts[0].coords)[[0, -1]]
            half[i] = float(np.min(np.linalg.norm(ends - pts[i], axis=1)))
    ok = np.isfinite(half) & (half > 0)
    if not ok.any():
        raise MissionError(f"{src}: the centreline does not run over the water polygon")
    idx = np.arange(len(pts))
    return np.maximum(np.interp(idx, idx[ok], half[ok]), 1.0)


def _ends(river: GeoRiver, frame: LocalFrame, centre: LineString, water: Polygon) -> tuple[Point, Point]:
    """Start and goal on the centreline: the named points (snapped to it), else 20 m in from its ends."""
    def snapped(p) -> Point:
        x, y = frame.to_enu(p[0], p[1])[0, :2]
        if not water.buffer(5.0).contains(Point(x, y)):
            raise MissionError(f"{river.source}: the point {p} is not over the water")
        return centre.interpolate(centre.project(Point(x, y)))
    start = snapped(river.start) if river.start else centre.interpolate(min(20.0, centre.length / 4))
    goal = snapped(river.goal) if river.goal else centre.interpolate(max(centre.length - 20.0, centre.length * 3 / 4))
    return start, goal


def _grid(water: Polygon) -> Raster:
    lo = np.array(water.bounds[:2]) - BANK_MARGIN_M
    hi = np.array(water.bounds[2:]) + BANK_MARGIN_M
    nx, ny = np.ceil((hi - lo) / CELL_M).astype(int)
    return Raster(np.zeros((ny, nx)), (float(lo[0]), float(lo[1])), CELL_M)
