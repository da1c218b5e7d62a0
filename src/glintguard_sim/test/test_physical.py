"""The physical family: a raster truth of tree and cloud shadows, seen only through the predictor."""

import numpy as np
import pytest

from glintguard_sim.flight.closed_loop import SimConfig, run_episode
from glintguard_sim.world.scenario import Scenario, generate


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return generate("physical", 0)


def test_world_is_physical_and_round_trips(scenario, tmp_path):
    w = scenario.world
    assert not scenario.obstacles and w is not None and not w.sun.below_horizon
    assert w.terrain.any() and not (w.terrain & ~w.water.data).any()  # tree shadows, on water only
    scenario.save(tmp_path / "p.json")
    again = Scenario.load(tmp_path / "p.json").world
    np.testing.assert_array_equal(again.observed_mask(12.0).data, w.observed_mask(12.0).data)


def test_cloud_shadows_drift_with_the_wind(scenario):
    w = scenario.world
    cloud = w.clouds[0]
    c0, c1 = cloud.shadow_outline(w.sun, 0.0).mean(axis=0), cloud.shadow_outline(w.sun, 10.0).mean(axis=0)
    np.testing.assert_allclose(c1 - c0, 10.0 * cloud.velocity)
    inside = c1[None]
    if w.on_water(inside)[0]:
        assert w.in_shadow(inside, 10.0)[0] and w.distance_to_shadow(c1, 10.0) == 0.0


@pytest.mark.campaign
def test_ifds_mpc_avoids_the_true_shadows_it_never_sees(scenario):
    # perception under test: the ideal vehicle (on this seed the ArduPilot model collides: docs/history)
    m = run_episode(scenario, "ifds_mpc", SimConfig(vehicle="point_mass")).metrics()
    assert m["reached_goal"] and not m["collided"]
    assert m["min_obstacle_distance_m"] > 0.0


@pytest.mark.campaign
def test_the_escape_lets_a_cloud_shadow_that_closes_the_channel_pass():
    """Physical seed 25 (docs/history/results-2026-12.md): a cloud shadow drifts across the river onto the bank's tree
    shadows just as the UAV gets there, and no forward candidate stays feasible; the escape must keep
    the UAV out of it (the heading fallback flew on at half speed and was caught)."""
    cfg = SimConfig()
    m = run_episode(generate("physical", 25, cfg.envelope.cruise_speed), "ifds_mpc", cfg).metrics()
    assert m["fallback_steps"] > 0 and m["reached_goal"] and not m["collided"]


def test_glint_is_not_valid_data(scenario):
    from glintguard_common.camera import PAPER_CAMERA
    from glintguard_sim.world.coverage import WaterRaster, coverage
    from shadow_predictor.sun import SunPosition

    w = scenario.world
    # a high sun over calm water: the specular point, 100 m · tan 15° = 27 m toward the sun, is in the frame
    calm = type(w)(w.water, w.dsm, SunPosition(w.sun.azimuth_deg, 75.0), (), wind_speed=0.5)
    spot = scenario.river.point_at(scenario.river.length / 2)
    pos, yaw, t = np.array([[*spot, 100.0]]), np.zeros(1), np.zeros(1)
    cells, area = PAPER_CAMERA.footprint_grid(pos, yaw)
    assert calm.glinted(cells[0], pos[0]).any()
    with_glint = coverage(pos, yaw, t, PAPER_CAMERA, WaterRaster.from_river(scenario.river),
                          scenario.obstacle_arrays(), calm)[0][0]
    without = float(np.sum(calm.on_water(cells[0]) & ~calm.in_shadow(cells[0], 0.0)) * area[0])
    assert with_glint < without
