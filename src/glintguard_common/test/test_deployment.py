"""What a mission file and the vehicle set for the nodes (the launch file's overrides)."""

import json

import pytest

from glintguard_common.deployment import MissionFrame, node_overrides
from glintguard_common.state import FlightEnvelope
from glintguard_common.vehicle_model import CALIBRATED, matched_envelope, planner_margins


@pytest.fixture
def mission(tmp_path):
    path = tmp_path / "m.json"
    path.write_text(json.dumps({"river": {"centerline": [[0, -20], [500, 30]], "half_width": [50, 50]},
                                "start": [20.0, -18.0, 100.0], "survey_altitude_m": 90.0}))
    return path


def test_frame_origin_fence_and_takeoff_come_from_the_mission(mission):
    frame = MissionFrame.load(mission)
    # the fence is the centerline's box ± 150 m, in the local frame whose origin is the start
    assert frame.fence_box() == (0 - 20 - 150, 500 - 20 + 150, -20 + 18 - 150, 30 + 18 + 150)
    bridge = node_overrides(str(mission), "point_mass")["sim_bridge"]
    assert bridge["map_origin"] == [20.0, -18.0] and bridge["bridge.takeoff_altitude_m"] == 90.0
    assert bridge["bridge.target_lead_s"] == 0.0


@pytest.mark.parametrize("vehicle", sorted(CALIBRATED))
def test_the_planner_flies_the_envelope_the_simulation_matches_to_the_vehicle(mission, vehicle):
    out = node_overrides(str(mission), vehicle)
    env = matched_envelope(FlightEnvelope(), CALIBRATED[vehicle])
    assert out["ifds_planner"]["envelope.cruise_speed"] == env.cruise_speed < FlightEnvelope().cruise_speed
    assert out["ifds_planner"]["envelope.max_turn_rate"] == env.max_turn_rate
    assert out["sim_bridge"]["bridge.target_lead_s"] == CALIBRATED[vehicle].delay_s
    assert out["sim_bridge"]["bridge.geofence.max_speed"] == env.max_speed
    # and the margins its tracking budget asks for, as the simulation's planner core uses them
    margin, replan = planner_margins(vehicle)
    assert (out["ifds_planner"]["core.safety_margin_m"], out["ifds_planner"]["core.replan_distance_m"]) == \
        (margin, replan) and 0 < replan < margin
    assert "core.safety_margin_m" not in node_overrides(str(mission), "point_mass")["ifds_planner"]


def test_bad_missions_and_vehicles_are_errors(mission, tmp_path):
    with pytest.raises(ValueError, match="unknown vehicle"):
        node_overrides(str(mission), "blimp")
    broken = tmp_path / "b.json"
    broken.write_text("{}")
    with pytest.raises(ValueError, match="not a mission file"):
        MissionFrame.load(broken)
