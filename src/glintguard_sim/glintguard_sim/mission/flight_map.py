"""What a geographic flight leaves for a GIS user, and its judgement by the autopilot's own fixes.

``report`` writes ``track.csv`` (every GLOBAL_POSITION_INT the autopilot sent: its own estimate,
latitude/longitude WGS 84, altitude AMSL), ``flight.geojson``, ``flight.kml`` and ``map.png`` with
the layers

* ``water``: the mission's water polygon;
* ``shadows``: the predicted terrain shadows on the water at the mission's time (DSM + sun);
* ``track``: the reported fixes, transit and survey as separate lines, altitude AMSL;
* ``planned_path``: every target the bridge sent (map → WGS 84, altitude AMSL);
* ``footprints``: the camera's footprint every ``FOOTPRINT_EVERY_S`` of the survey, classed by the
  majority of its water cells as ``clear``, ``shadow`` or ``glint`` (Cox–Munk, SeaDAS 0.005), with
  each fraction and the GSD;

and returns the survey leg's numbers: the share of its fixes over the water polygon, the fixes
inside a true shadow, when it began.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely
from rasterio import features
from rasterio.transform import Affine
from shapely.geometry import LineString, Polygon, shape

from glintguard_common.camera import CAMERAS
from glintguard_sim.mission.gis_out import Layer, plot_map, write_geojson, write_kml
from glintguard_sim.mission.legs import water_polygon
from glintguard_sim.world.scenario import Scenario

FOOTPRINT_EVERY_S = 2.0
TRACK_HEADER = "t,lat,lon,alt_amsl_m,survey"


def report(scenario: Scenario, out: Path, geo: np.ndarray, targets: np.ndarray, survey_from: float,
           camera: str = "paper") -> dict:
    """``geo`` rows (t, lat, lon, alt AMSL, survey leg 0/1); ``targets`` as targets.csv (map frame)."""
    np.savetxt(out / "track.csv", geo, delimiter=",", header=TRACK_HEADER, comments="",
               fmt=["%.3f", "%.8f", "%.8f", "%.3f", "%d"])
    site, world = scenario.site, scenario.world
    survey = geo[(geo[:, 4] == 1) & (geo[:, 0] >= survey_from)] if np.isfinite(survey_from) else geo[:0]
    local = site.frame.to_enu(survey[:, 2], survey[:, 1], survey[:, 3]) if len(survey) else np.zeros((0, 3))
    over = shapely.contains_xy(water_polygon(scenario), local[:, 0], local[:, 1])
    shaded = np.array([world.in_shadow(p[None, :2], t)[0] for p, t in zip(local, survey[:, 0], strict=True)], bool)
    layers = [_water(scenario), _shadows(scenario), _footprints(scenario, survey, local, CAMERAS[camera]),
              _planned(scenario, targets), _track(geo)]  # drawn in this order
    write_geojson(out / "flight.geojson", layers)
    write_kml(out / "flight.kml", layers, f"glintguard flight: {Path(site.source).name}")
    plot_map(out / "map.png", layers, f"{Path(site.source).name}, {site.when}")
    return {"survey_fixes": int(len(local)), "survey_fixes_over_water": float(over.mean()) if len(local) else 0.0,
            "survey_fixes_in_shadow": int(shaded.sum()), "survey_started_s": float(survey_from),
            "take_off": geo[0, 1:4].tolist() if len(geo) else None}


def _geodetic(scenario: Scenario, geom):
    """A map-frame shapely geometry → lon/lat (z: the map z above the water → AMSL, when given)."""
    frame = scenario.site.frame

    def move(xyz: np.ndarray) -> np.ndarray:
        lonlat = frame.to_geodetic(np.column_stack((xyz[:, 0], xyz[:, 1], xyz[:, 2] if xyz.shape[1] > 2 else
                                                    np.zeros(len(xyz)))))
        return lonlat if xyz.shape[1] > 2 else lonlat[:, :2]

    return shapely.transform(geom, move, include_z=shapely.has_z(geom))


def _water(scenario: Scenario) -> Layer:
    return Layer("water", [_geodetic(scenario, water_polygon(scenario))], [{"source": scenario.site.source}],
                 "#4a90d9")


def _shadows(scenario: Scenario) -> Layer:
    """The terrain shadow on the water as polygons (rasterio's vectoriser on the 2 m cells)."""
    grid = scenario.world.water
    mask = scenario.world.terrain
    x0, y0 = grid.origin
    # row 0 is the south edge here; the vectoriser's transform maps (col, row) to the cell's corner
    transform = Affine(grid.cell, 0.0, x0, 0.0, grid.cell, y0)
    polys = [shape(g).simplify(grid.cell / 2) for g, v in features.shapes(mask.astype(np.uint8), mask=mask,
                                                                            transform=transform) if v == 1]
    props = [{"kind": "terrain", "area_m2": round(p.area, 1), "sun_elevation_deg":
              round(scenario.world.sun.elevation_deg, 2)} for p in polys]
    return Layer("shadows", [_geodetic(scenario, p) for p in polys], props, "#444444")


def _track(geo: np.ndarray) -> Layer:
    geoms, props = [], []
    for leg, name in ((0, "take-off and transit"), (1, "survey")):
        rows = geo[geo[:, 4] == leg]
        if len(rows) > 1:
            geoms.append(LineString(rows[:, [2, 1, 3]]))
            props.append({"leg": name, "fixes": int(len(rows)), "from_s": float(rows[0, 0]),
                          "to_s": float(rows[-1, 0]), "source": "autopilot GLOBAL_POSITION_INT"})
    return Layer("track", geoms, props, "#d62728")


def _planned(scenario: Scenario, targets: np.ndarray) -> Layer:
    if len(targets) < 2:
        return Layer("planned_path", [], [], "#2ca02c")
    path = LineString(targets[:, 1:4])
    return Layer("planned_path", [_geodetic(scenario, path)], [{"targets": int(len(targets))}], "#2ca02c")


def _footprints(scenario: Scenario, survey: np.ndarray, local: np.ndarray, camera) -> Layer:
    world, geoms, props = scenario.world, [], []
    next_t = -np.inf
    for i in range(1, len(survey)):
        t, p = survey[i, 0], local[i]
        if t < next_t or p[2] <= 1.0:
            continue
        next_t = t + FOOTPRINT_EVERY_S
        d = local[i, :2] - local[i - 1, :2]
        yaw = float(np.arctan2(d[1], d[0])) if np.hypot(*d) > 0.05 else 0.0
        poly = Polygon(camera.footprint_polygon(p, yaw))
        cells, _ = camera.footprint_grid(p[None], np.array([yaw]), 16, 12)
        xy = cells[0]
        on = world.on_water(xy)
        if not on.any():
            continue
        shadow = world.in_shadow(xy, t)[on].mean()
        glint = world.glinted(xy, p)[on].mean()
        clear = max(1.0 - shadow - glint, 0.0)
        fractions = {"clear": clear, "shadow": shadow, "glint": glint}
        props.append({"t": round(float(t), 2), "class": max(fractions, key=fractions.get),
                      **{f"{k}_fraction": round(float(v), 3) for k, v in fractions.items()},
                      "gsd_cm": round(float(camera.gsd_m(p[2])) * 100.0, 2), "altitude_m": round(float(p[2]), 1)})
        geoms.append(_geodetic(scenario, poly))
    return Layer("footprints", geoms, props, "#ff7f0e")

