"""What ``glintguard fly`` needs of a geographic mission besides its planner (whose transit and survey
legs are ``ifds_planner.legs``): the bridge's anchor and the geofence.

Geofence (map frame): the site's fence ring (the water polygon plus 30 m, made at import), which the
bridge joins to the transit corridor (take-off point to the start, the same 30 m either side) when
it anchors; altitudes from the water surface to the envelope's ceiling.
"""

from __future__ import annotations

import numpy as np
from shapely.geometry import Polygon

from glintguard_sim.world.scenario import Scenario
from sim_bridge.anchor import MissionAnchor
from sim_bridge.safety import Geofence


def anchor(scenario: Scenario, max_distance_m: float) -> MissionAnchor:
    """The bridge's anchor of a geographic mission: its origin, its start, the refusal distance."""
    site = scenario.site
    return MissionAnchor(site.origin, site.frame.point([*scenario.start[:2], 0.0]), max_distance_m,
                         site.altitude_known)


def water_polygon(scenario: Scenario) -> Polygon:
    """The site's water (with its islands) in the map frame."""
    return Polygon(scenario.site.water, scenario.site.holes)


def geofence(scenario: Scenario, max_altitude: float, max_speed: float) -> Geofence:
    """The site's fence ring (the water plus its margin) in the map frame; the bridge joins the transit
    corridor to it when it anchors."""
    ring = np.asarray(scenario.site.fence)[:-1]
    (x0, y0), (x1, y1) = ring.min(axis=0), ring.max(axis=0)
    return Geofence(x0, x1, y0, y1, 0.0, max_altitude, max_speed, tuple(ring.ravel().tolist()))
