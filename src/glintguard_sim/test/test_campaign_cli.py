"""Closed loop end to end, and the campaign contract: files, columns, independence of --workers."""

import csv

import numpy as np
import pytest

from glintguard_sim.cli import main
from glintguard_sim.flight.closed_loop import SimConfig, run_episode
from glintguard_sim.world.scenario import generate


def test_ifds_mpc_flies_a_dense_scenario_safely():
    ep = run_episode(generate("dense", 3), "ifds_mpc")
    m = ep.metrics()
    assert m["reached_goal"] and not m["collided"]
    assert np.all(np.isfinite(ep.positions)) and np.all(np.isfinite(ep.velocities))


def test_noise_is_seeded_by_the_scenario():
    sc = generate("sparse", 2)
    a = run_episode(sc, "ifds", SimConfig(noise_sigma_m=2.0)).positions
    b = run_episode(sc, "ifds", SimConfig(noise_sigma_m=2.0)).positions
    # the same noise (a different draw moves metres); numpy 1.26's SIMD reductions can differ in
    # the last bit between calls (seen here at 3.6e-15 m), so not bit-equality
    np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-9)


def test_a_start_from_a_hover_costs_the_acceleration_time_on_a_clear_river(straight_scenario):
    """From rest the UAV covers V0²/2a while accelerating, in V0/a: V0/2a later than from the cruise
    speed, if nothing else changes (no shadow: the planner's choices must not slow it any further)."""
    scenario = straight_scenario()
    cruise, rest = (run_episode(scenario, "ifds_mpc", SimConfig(start_speed_m_s=v)) for v in (None, 0.0))
    env = SimConfig().envelope
    assert np.linalg.norm(rest.velocities[0]) == 0.0 and np.linalg.norm(cruise.velocities[0]) > 0.99 * env.cruise_speed
    lost = rest.metrics()["flight_time_s"] - cruise.metrics()["flight_time_s"]
    assert lost == pytest.approx(env.cruise_speed / (2.0 * env.max_acceleration), abs=0.4)
    with pytest.raises(ValueError, match="start_speed_m_s"):
        SimConfig(start_speed_m_s=-1.0)


@pytest.mark.parametrize(("family", "seed"), [("dense", 31), ("sparse", 2)])
def test_a_start_from_a_hover_among_shadows_costs_little_more_than_the_acceleration(family, seed):
    """From a hover, as the SITL flights start, the planner must not keep the slower speed scale it
    took while both scales' rollouts began alike: 1.50× and 1.78× the flight time from the cruise
    speed before the hysteresis let it return to V0 (docs/history/results-2026-12.md), the acceleration costing ~2 %."""
    scenario = generate(family, seed, SimConfig().envelope.cruise_speed)
    cruise, rest = (run_episode(scenario, "ifds_mpc", SimConfig(start_speed_m_s=v)).metrics() for v in (None, 0.0))
    assert cruise["success"] and rest["success"]
    assert rest["flight_time_s"] < 1.1 * cruise["flight_time_s"]


def _rows(path):
    with open(path) as fh:
        return [{k: v for k, v in r.items() if not k.endswith("step_ms")} for r in csv.DictReader(fh)]


def test_campaign_outputs_do_not_depend_on_workers(tmp_path):
    args = ["campaign", "--scenario", "sparse", "--runs", "2", "--seed", "4", "--algorithms", "pid,ifds", "--quiet"]
    assert main(args + ["--workers", "1", "--out", str(tmp_path / "w1")]) == 0
    assert main(args + ["--workers", "2", "--out", str(tmp_path / "w2")]) == 0
    assert _rows(tmp_path / "w1" / "runs.csv") == _rows(tmp_path / "w2" / "runs.csv")
    out = tmp_path / "w1"
    header = (out / "runs.csv").read_text().splitlines()[0].split(",")
    for col in ("scenario", "seed", "algorithm", "success", "collided", "reached_goal", "path_length_m",
                "smoothness", "min_obstacle_distance_m", "mean_coverage_ratio", "peak_effective_coverage_m2",
                "mean_step_ms", "p95_step_ms"):
        assert col in header
    assert (out / "scenarios" / "4.json").exists() and (out / "scenarios" / "5.json").exists()
    traj = (out / "trajectories" / "ifds_5.csv").read_text().splitlines()
    assert traj[0] == "t,x,y,z,vx,vy,vz,yaw,pitch" and len(traj) > 100
    assert "| pid |" in (out / "summary.md").read_text()
    assert len(list((out / "plots").glob("*.png"))) >= 4


@pytest.mark.parametrize("argv", [["campaign", "--scenario", "nowhere", "--out", "x"],
                                  ["campaign", "--scenario", "dense", "--algorithms", "rrt", "--out", "x"],
                                  ["campaign", "--scenario", "dense", "--runs", "0", "--out", "x"]])
def test_cli_rejects_bad_arguments(argv):
    with pytest.raises(SystemExit) as err:
        main(argv)
    assert err.value.code == 2


def test_sweeps_write_their_tables_and_figures(tmp_path):
    assert main(["noise-sweep", "--scenario", "sparse", "--runs", "1", "--sigmas", "0,3", "--algorithms", "ifds",
                 "--quiet", "--out", str(tmp_path / "noise")]) == 0
    rows = list(csv.DictReader((tmp_path / "noise" / "summary.csv").read_text().splitlines()))
    assert [float(r["noise_sigma_m"]) for r in rows] == [0.0, 3.0]
    assert (tmp_path / "noise" / "plots" / "noise_sweep.png").exists()
    assert main(["horizon-sweep", "--scenario", "sparse", "--runs", "1", "--horizons", "3,6", "--quiet",
                 "--out", str(tmp_path / "hz")]) == 0
    rows = list(csv.DictReader((tmp_path / "hz" / "summary.csv").read_text().splitlines()))
    assert [int(r["horizon"]) for r in rows] == [3, 6] and all(float(r["path_cost"]) > 0 for r in rows)
    assert (tmp_path / "hz" / "plots" / "horizon_sweep.png").exists()


def test_tracked_perception_flies_safely_through_noise():
    ep = run_episode(generate("sparse", 1), "ifds_mpc", SimConfig(noise_sigma_m=2.0, track_obstacles=True))
    m = ep.metrics()
    assert m["reached_goal"] and not m["collided"]


def test_dfaa_ablation_descends_in_the_channel_and_climbs_back(tmp_path):
    out = tmp_path / "abl"
    assert main(["dfaa-ablation", "--runs", "1", "--seed", "2", "--workers", "1", "--quiet", "--out", str(out)]) == 0
    rows = {r["dfaa"]: r for r in csv.DictReader((out / "summary.csv").read_text().splitlines())}
    on, off = rows["1"], rows["0"]
    for col in ("success_rate", "min_altitude_m", "min_gsd_cm", "mean_gsd_cm", "effective_data_gain_pct"):
        assert col in on
    assert float(on["success_rate"]) == 1.0 and float(off["success_rate"]) == 1.0
    assert float(on["narrow_min_altitude_m"]) < 60.0 and float(on["after_max_altitude_m"]) > 95.0
    assert float(off["min_altitude_m"]) > 99.0
    # the lowest GSD is the camera formula's at the lowest altitude (paper camera: 0.15 cm per m)
    assert float(on["min_gsd_cm"]) == pytest.approx(0.15 * float(on["min_altitude_m"]), rel=1e-3)
    trace = np.loadtxt(out / "traces" / "dfaa_2.csv", delimiter=",", skiprows=1)
    assert (out / "traces" / "dfaa_2.csv").read_text().startswith("t,z,target_altitude_m,dfaa_active,w_eff_m")
    assert np.all((trace[:, 1] >= 40.0 - 0.5) & (trace[:, 1] <= 120.0))  # the band, within the vehicle's lag
    assert (out / "plots" / "dfaa_seed2.png").exists()


def test_every_sub_command_has_its_handler():
    import argparse

    from glintguard_sim.cli import HANDLERS, build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert set(sub.choices) == set(HANDLERS)
