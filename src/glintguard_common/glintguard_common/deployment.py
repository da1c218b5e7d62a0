"""What a mission file and the vehicle decide about the nodes' parameters (ROS-free; the launch file uses it).

* The map frame: the autopilot's local frame has its origin at home, where the vehicle
  took off; a generated mission's start point is put there, so map = local + (start_x, start_y).
  A geographic mission (one with a ``site``) is placed by the autopilot's GPS origin instead: the
  bridge reads the mission file and anchors itself (``sim_bridge.anchor``); its fence and take-off
  altitude are then given in the map frame and moved into the local frame by the bridge.
* The geofence: the river's bounding box plus 150 m, in the local frame; a geographic mission's
  is its site's fence ring (the water plus 30 m) in the map frame, to which the bridge joins the
  transit corridor when it anchors. Its ceiling is the planner's top altitude.
* The take-off altitude is the mission's survey altitude.
* The planner's flight envelope is matched to the vehicle's calibrated response model
  (``vehicle_model.matched_envelope``), as the simulation's ``SimConfig(vehicle=...)`` does,
  and the bridge leads its targets by the model's response delay.

``glintguard fly`` applies the same frame and fence to its own loop.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from glintguard_common.state import FlightEnvelope
from glintguard_common.vehicle_model import CALIBRATED, matched_envelope, planner_margins

FENCE_MARGIN_M = 150.0


@dataclass(frozen=True)
class MissionFrame:
    """The mission's start (map frame), the river's bounding box and the survey altitude."""

    start: np.ndarray  # (x, y) in the map frame
    river_lo: np.ndarray  # (x, y) corners of the centerline's bounding box
    river_hi: np.ndarray
    survey_altitude: float
    geographic: bool = False  # has a site: placed by GPS, the fence stays in the map frame
    fence_ring: tuple[float, ...] = ()  # a geographic mission's fence polygon (map frame, flat x, y, ...)

    @classmethod
    def load(cls, path: str | Path) -> MissionFrame:
        try:
            d = json.loads(Path(path).read_text())
            c = np.asarray(d["river"]["centerline"], dtype=float)
            ring = np.asarray(d["site"].get("fence", []), dtype=float)[:-1] if "site" in d else np.zeros((0, 2))
            return cls(np.asarray(d["start"][:2], dtype=float), c.min(axis=0), c.max(axis=0),
                       float(d["survey_altitude_m"]), "site" in d, tuple(ring.ravel().tolist()))
        except (OSError, KeyError, IndexError, TypeError, ValueError) as err:
            raise ValueError(f"{path}: not a mission file with a river, a start and a survey altitude ({err})") \
                from err

    def fence_box(self, margin_m: float = FENCE_MARGIN_M) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the geofence in the vehicle's local frame (the map frame for
        a geographic mission: the bridge moves it once anchored)."""
        origin = np.zeros(2) if self.geographic else self.start
        lo, hi = self.river_lo - origin - margin_m, self.river_hi - origin + margin_m
        return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


def envelope_params(envelope: FlightEnvelope) -> dict[str, float]:
    return {f"envelope.{k}": float(v) for k, v in vars(envelope).items()}


def node_overrides(mission_file: str, vehicle: str, envelope: FlightEnvelope | None = None) -> dict[str, dict]:
    """Per-node parameter overrides for flying ``mission_file`` with ``vehicle`` (a calibrated model
    name of vehicle_model.CALIBRATED: its matched envelope and its tracking budget's planner margins; or
    "point_mass": the envelope and margins as given)."""
    frame = MissionFrame.load(mission_file)
    env = envelope or FlightEnvelope()
    if vehicle in CALIBRATED:
        env = matched_envelope(env, CALIBRATED[vehicle])
    elif vehicle != "point_mass":
        raise ValueError(f"unknown vehicle {vehicle!r}; choose from {sorted(CALIBRATED)} or point_mass")
    x_min, x_max, y_min, y_max = frame.fence_box()
    lead = CALIBRATED[vehicle].delay_s if vehicle in CALIBRATED else 0.0
    margins = planner_margins(vehicle)
    core = {"core.safety_margin_m": margins[0], "core.replan_distance_m": margins[1]} if margins else {}
    return {
        "ifds_planner": {**envelope_params(env), "survey_altitude": frame.survey_altitude, **core},
        "dfaa_altitude": {"core.guidance.survey_altitude_m": frame.survey_altitude},
        "sim_bridge": {"map_origin": [0.0, 0.0] if frame.geographic else [float(v) for v in frame.start],
                       "mission_file": mission_file, "bridge.takeoff_altitude_m":
                       frame.survey_altitude, "bridge.target_lead_s": lead,
                       "bridge.geofence.x_min": x_min, "bridge.geofence.x_max": x_max,
                       "bridge.geofence.y_min": y_min, "bridge.geofence.y_max": y_max,
                       "bridge.geofence.max_altitude": env.max_altitude,
                       "bridge.geofence.max_speed": env.max_speed,
                       **({"bridge.geofence.polygon": list(frame.fence_ring)} if frame.fence_ring else {})},
    }
