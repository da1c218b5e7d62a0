"""The ``glintguard`` command: the ROS-free runtime's experiments (README.md lists its sub-commands).

Sub-command names, flags and output columns are a published contract: add, don't rename.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

from glintguard_common.vehicle_model import VEHICLES
from glintguard_sim.bags.record import record, replay
from glintguard_sim.experiments import studies
from glintguard_sim.experiments.campaign import default_workers, summary_markdown
from glintguard_sim.flight.closed_loop import ALGORITHMS, SimConfig, sim_config_from_yaml
from glintguard_sim.live import calibrate, sitl_campaign, tracking_budget
from glintguard_sim.live.fly import FlyConfig, fly
from glintguard_sim.mission import commands as mission_commands
from glintguard_sim.perception.image_shadows import PERCEPTIONS
from glintguard_sim.world.scenario import FAMILIES, Scenario, generate
from sim_bridge.serve import serve_vehicle
from sim_bridge.vehicle_sim import VehicleConfig


def _algorithms(text: str) -> tuple[str, ...]:
    algs = tuple(a.strip() for a in text.split(",") if a.strip())
    bad = [a for a in algs if a not in ALGORITHMS]
    if bad or not algs:
        raise argparse.ArgumentTypeError(f"unknown algorithm(s) {bad}; choose from {','.join(ALGORITHMS)}")
    return algs


def _families(text: str) -> list[str]:
    fams = [f.strip() for f in text.split(",") if f.strip()]
    bad = [f for f in fams if f not in FAMILIES]
    if bad or not fams:
        raise argparse.ArgumentTypeError(f"unknown scenario family {bad}; choose from {','.join(FAMILIES)}")
    return fams


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError("must be a positive integer")
    return value


def _config(args: argparse.Namespace) -> SimConfig:
    # fly matches the envelope to the autopilot it finds; the simulations to the vehicle they model
    vehicle = "point_mass" if args.command == "fly" else getattr(args, "vehicle", "ardupilot")
    cfg = SimConfig(noise_sigma_m=getattr(args, "noise_sigma", 0.0) or 0.0,
                    track_obstacles=getattr(args, "track", False), dfaa=not getattr(args, "no_dfaa", False),
                    vehicle=vehicle, centre_filter_gain=getattr(args, "centre_filter", 1.0),
                    perception=getattr(args, "perception", "world"),
                    terrain_from_dsm=not getattr(args, "no_dsm", False),
                    start_speed_m_s=getattr(args, "start_speed", None))
    if getattr(args, "config_dir", None):
        cfg = sim_config_from_yaml(args.config_dir, cfg)
    if getattr(args, "horizon", None):
        cfg = replace(cfg, mpc=replace(cfg.mpc, horizon=args.horizon))
    return cfg


def _centre_filter(p: argparse.ArgumentParser) -> None:
    p.add_argument("--centre-filter", type=float, default=1.0, metavar="GAIN",
                   help="the planner core's filter gain α on each obstacle's centre, for untracked detections "
                        "(default 1: off; docs/history/results-2026-12.md)")


def _yaml(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config-dir", type=Path, default=None,
                   help="the nodes' parameter YAML (e.g. src/glintguard_bringup/config): fly with the ROS settings")


def _vehicle(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", choices=VEHICLES, default="ardupilot",
                   help="the simulated vehicle: a SITL's calibrated response or the ideal point mass "
                        "(default %(default)s; docs/bridge.md)")


def _common(p: argparse.ArgumentParser, runs: int) -> None:
    _yaml(p)
    _vehicle(p)
    p.add_argument("--runs", type=_positive_int, default=runs, help="number of seeds (default %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="first seed (default %(default)s)")
    p.add_argument("--start-speed", type=float, default=None, metavar="M_S",
                   help="speed along the river at the start (default: the cruise speed, as the paper; 0: from a "
                        "hover, as the ROS and SITL flights after their take-off)")
    p.add_argument("--workers", type=_positive_int, default=default_workers(), help="worker processes")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786",
                   help="run the seeds as tasks on this dask.distributed scheduler's cluster (docs/campaigns.md); "
                        "--workers is then unused")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _signing(p: argparse.ArgumentParser) -> None:
    p.add_argument("--key-file", type=Path, default=None, help="MAVLink 2 signing key (64 hex digits); off if unset")
    p.add_argument("--allow-unsigned", action="store_true", help="with a key: still accept unsigned messages")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="glintguard", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("demo", help="dense family, 10 seeds, all three algorithms")
    p.add_argument("--out", type=Path, default=Path("out/demo"))
    p.add_argument("--workers", type=_positive_int, default=default_workers())
    _vehicle(p)

    p = sub.add_parser("campaign", help="Monte Carlo campaign (paper Table 2)")
    p.add_argument("--scenario", type=_families, required=True, help=f"one or more of {','.join(FAMILIES)}")
    p.add_argument("--algorithms", type=_algorithms, default=ALGORITHMS)
    p.add_argument("--noise-sigma", type=float, default=0.0, help="σ [m] of noise on perceived obstacle centres")
    p.add_argument("--horizon", type=_positive_int, default=None, help="MPC horizon N (default 20)")
    p.add_argument("--track", action="store_true",
                   help="perceive through the shadow predictor's EKF tracker (estimated motion, not the truth)")
    p.add_argument("--no-dfaa", action="store_true", help="IFDS+MPC at the fixed survey altitude (no DFAA)")
    p.add_argument("--perception", choices=PERCEPTIONS, default="world",
                   help="the shadow predictor observes the whole river's truth (world: physical family; the "
                        "others give the planner the truth itself), the camera footprint's truth (camera: any "
                        "family, as the ROS flights) or shadows segmented from rendered frames (image: physical)")
    p.add_argument("--no-dsm", action="store_true",
                   help="with --perception camera or image: the predictor does not cast the terrain's shadows "
                        "from the physical family's DSM (it knows only what the camera has seen)")
    _centre_filter(p)
    _common(p, 50)

    p = sub.add_parser("scenario", help="write one scenario as JSON")
    p.add_argument("--scenario", choices=FAMILIES, required=True)
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--out", type=Path, required=True)

    p = sub.add_parser("horizon-sweep", help="IFDS+MPC over N = 5 … 30 (paper Fig. 12)")
    p.add_argument("--scenario", choices=FAMILIES, default="dense")
    p.add_argument("--horizons", default="5,10,15,20,25,30")
    _common(p, 10)

    p = sub.add_parser("noise-sweep", help="success against perception noise σ = 0 … 4 m")
    p.add_argument("--scenario", choices=FAMILIES, default="dense")
    p.add_argument("--sigmas", default="0,1,2,3,4")
    p.add_argument("--algorithms", type=_algorithms, default=ALGORITHMS)
    p.add_argument("--track", action="store_true", help="perceive through the EKF tracker")
    _centre_filter(p)
    _common(p, 20)

    p = sub.add_parser("vehicle-sim", help="a MAVLink vehicle (PX4 or ArduPilot behaviour) for tests and demos")
    p.add_argument("--listen", required=True, help="pymavlink connection string, e.g. udpin:127.0.0.1:14540")
    p.add_argument("--autopilot", choices=("px4", "ardupilot"), required=True)
    p.add_argument("--boot-s", type=float, default=5.0, help="seconds without a position estimate (default 5)")
    p.add_argument("--duration", type=float, default=None, help="stop after this many seconds (default: never)")
    p.add_argument("--target-log", type=Path, default=None, help="CSV of every position target received")
    p.add_argument("--home", default="30.5,114.3,20", metavar="LAT,LON,ALT",
                   help="the vehicle's home (its local origin), altitude AMSL [m] (default %(default)s)")
    _signing(p)

    p = sub.add_parser("calibrate", help="record an autopilot's response to the manoeuvre schedule, or fit the "
                                         "response model to recordings (docs/bridge.md)")
    p.add_argument("--connect", help="record: pymavlink connection string of the vehicle")
    p.add_argument("--autopilot", choices=("auto", "px4", "ardupilot"), default="auto")
    p.add_argument("--speed", type=float, default=10.0, help="manoeuvre speed V [m/s] (default %(default)s)")
    p.add_argument("--turn-rate", type=float, default=0.5, help="half-turn rate ω [rad/s] (default %(default)s)")
    p.add_argument("--altitude", type=float, default=40.0, help="take-off altitude [m] (default %(default)s)")
    p.add_argument("--set-param", default="", help="NAME=VALUE,... set and verified before engaging")
    p.add_argument("--fit", type=Path, nargs="+", default=None, help="fit: recording folders (targets/telemetry)")
    p.add_argument("--validate", type=Path, nargs="*", default=(),
                   help="fit: folders (e.g. fly --out) whose error is reported, not fitted")
    p.add_argument("--out", type=Path, required=True, help="record: output folder; fit: model JSON file")

    p = sub.add_parser("fly", help="the live pipeline against a MAVLink vehicle (simulator, SITL or real)")
    p.add_argument("--connect", required=True, help="pymavlink connection string, e.g. udpout:127.0.0.1:14540")
    p.add_argument("--autopilot", choices=("auto", "px4", "ardupilot"), default="auto")
    p.add_argument("--scenario", choices=FAMILIES, default="dense")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--mission", type=Path, default=None,
                   help="a mission file instead of --scenario/--seed; a geographic one (glintguard mission import) "
                        "is placed by the autopilot's GPS origin, from wherever it took off")
    p.add_argument("--when", default="", help="a geographic mission's sun: 'now' (a real flight), an ISO 8601 time "
                                              "with its zone, or (default) the mission's own time")
    p.add_argument("--max-distance", type=float, default=1000.0,
                   help="refuse a geographic mission farther than this from the vehicle [m] (default %(default)s)")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--no-arm", action="store_true", help="never send an arm command: wait for the pilot to arm")
    p.add_argument("--no-dfaa", action="store_true", help="fly at the fixed survey altitude")
    p.add_argument("--engage-timeout", type=float, default=120.0, help="give up engaging after this [s]")
    _signing(p)
    _yaml(p)

    p = sub.add_parser("sitl-campaign", help="missions against the real ArduPilot and PX4 SITLs, compared with the "
                                             "calibrated simulation (docs/bridge.md)")
    p.add_argument("--scenario", type=_families, default=["dense"],
                   help=f"one or more of {','.join(FAMILIES)} (default dense)")
    p.add_argument("--perception", choices=PERCEPTIONS, default="world",
                   help="what a physical mission's shadow predictor observes (as in campaign; default world)")
    p.add_argument("--runs", type=_positive_int, default=10, help="number of seeds (default %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="first seed (default %(default)s)")
    p.add_argument("--autopilots", default="ardupilot,px4", help="comma-separated (default %(default)s)")
    p.add_argument("--ardupilot-lanes", type=_positive_int, default=1,
                   help="ArduPilot SITL instances flying at once, beside the one PX4 (default %(default)s; on 2 "
                        "cores 2 lanes beside PX4 let PX4's SIH fall behind real time: bridge.md)")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--quiet", action="store_true", help="no progress bar")

    p = sub.add_parser("tracking-budget", help="the autopilots' tracking error by speed and turn rate, from "
                                               "sitl-campaign flights, and the margins it asks for (docs/bridge.md)")
    p.add_argument("flights", type=Path, nargs="+", help="sitl-campaign flights/ folders, or flight folders")
    p.add_argument("--clearance", type=float, default=4.0,
                   help="the clearance [m] the vehicle must keep from a shadow (default %(default)s)")
    p.add_argument("--quantile", type=float, default=0.99, help="of the error (default %(default)s)")
    p.add_argument("--out", type=Path, required=True)

    p = sub.add_parser("record", help="a simulated mission as a rosbag2 (MCAP) bag with every topic of the graph")
    p.add_argument("--scenario", choices=FAMILIES, default="dense")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, help="bag directory (must not exist)")
    p.add_argument("--no-dfaa", action="store_true")
    _yaml(p)
    _vehicle(p)

    p = sub.add_parser("replay", help="the node cores on a bag's recorded inputs; their outputs to a new bag")
    p.add_argument("bag", type=Path)
    p.add_argument("--out", type=Path, required=True, help="bag directory (must not exist)")
    p.add_argument("--no-dfaa", action="store_true")
    p.add_argument("--mission", type=Path, default=None, help="mission file (default: BAG/scenario.json)")
    p.add_argument("--namespace", default="", help="the recorded topics' namespace, e.g. /uav1 (a live bag)")
    _yaml(p)
    _vehicle(p)

    p = sub.add_parser("dfaa-ablation", help="IFDS+MPC with and without DFAA on the narrow family (Fig. 13)")
    p.add_argument("--scenario", choices=FAMILIES, default="narrow")
    _common(p, 50)
    mission_commands.add_parser(sub)
    return parser


def _seeds(args: argparse.Namespace) -> list[int]:
    return list(range(args.seed, args.seed + args.runs))


def _scenario(args: argparse.Namespace) -> int:
    args.out.parent.mkdir(parents=True, exist_ok=True)
    generate(args.scenario, args.seed).save(args.out)
    print(f"wrote {args.out}")
    return 0


def _vehicle_sim(args: argparse.Namespace) -> int:
    lat, lon, alt = (float(v) for v in args.home.split(","))
    vehicle = VehicleConfig(boot_s=args.boot_s, position_s=min(2.0, args.boot_s), home_lat=lat, home_lon=lon,
                            home_alt=alt)
    serve_vehicle(args.listen, args.autopilot, vehicle, args.duration, args.target_log, args.key_file,
                  args.allow_unsigned)
    return 0


def _sitl_campaign(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    autopilots = tuple(a.strip() for a in args.autopilots.split(",") if a.strip())
    if not autopilots or set(autopilots) - {"ardupilot", "px4"}:
        raise ValueError(f"--autopilots takes ardupilot and/or px4, got {args.autopilots!r}")
    table = sitl_campaign.run(_seeds(args), args.out, autopilots, args.ardupilot_lanes, not args.quiet,
                              args.scenario, args.perception)
    print(sitl_campaign.markdown(table))
    print(f"wrote {args.out}/runs.csv, summary.csv, summary.md, flights/ in {time.perf_counter() - t0:.0f} s")
    return 0


def _tracking_budget(args: argparse.Namespace) -> int:
    if not 0.5 <= args.quantile < 1.0 or args.clearance < 0:
        raise ValueError("--quantile must lie in [0.5, 1) and --clearance be >= 0")
    dirs = [d for f in args.flights for d in ([f] if (f / "targets.csv").exists() else sorted(f.iterdir()))
            if d.is_dir()]
    print(json.dumps(tracking_budget.run(dirs, args.out, args.clearance, args.quantile), indent=1))
    print(f"wrote {args.out}/budget.csv, budget.md, margins.json")
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    print(json.dumps(calibrate.main(args), indent=1))
    return 0


def _fly(args: argparse.Namespace) -> int:
    cruise = SimConfig(vehicle=args.autopilot).envelope.cruise_speed if args.autopilot != "auto" else 10.0
    scenario = Scenario.load(args.mission) if args.mission else generate(args.scenario, args.seed, cruise)
    summary = fly(scenario, FlyConfig(
        args.connect, args.autopilot, allow_arming=not args.no_arm, key_file=args.key_file,
        allow_unsigned=args.allow_unsigned, engage_timeout_s=args.engage_timeout, dfaa=not args.no_dfaa,
        max_distance_m=args.max_distance, when=args.when), args.out, _config(args))
    print(json.dumps(summary, indent=1))
    print(f"wrote {args.out}/trajectory.csv and {args.out}/summary.json")
    return 0 if summary["success"] else 1


def _record_or_replay(args: argparse.Namespace) -> int:
    cfg = _config(args)
    info = (record(generate(args.scenario, args.seed), args.out, cfg) if args.command == "record"
            else replay(args.bag, args.out, cfg, args.mission, args.namespace))
    print(json.dumps({k: v for k, v in info.items() if not isinstance(v, float) or k == "path_length_m"}))
    print(f"wrote {args.out}")
    return 0


def _print_campaign(summary, out: Path, t0: float) -> int:
    print(summary_markdown(summary))
    print(f"wrote {out}/runs.csv, summary.csv, summary.md, scenarios/, trajectories/")
    print(f"plots: {', '.join(sorted(str(p) for p in (out / 'plots').glob('*.png')))}")
    print(f"done in {time.perf_counter() - t0:.0f} s")
    return 0


def _demo(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    summary = studies.campaign(["dense"], list(range(10)), ALGORITHMS, _config(args), args.workers, args.out)
    return _print_campaign(summary, args.out, t0)


def _campaign(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    summary = studies.campaign(args.scenario, _seeds(args), args.algorithms, _config(args), args.workers,
                                   args.out, not args.quiet, args.scheduler)
    return _print_campaign(summary, args.out, t0)


def _horizon_sweep(args: argparse.Namespace) -> int:
    horizons = [int(h) for h in args.horizons.split(",")]
    table = studies.horizon_sweep(horizons, args.scenario, _seeds(args), _config(args), args.workers, args.out,
                                      not args.quiet, args.scheduler)
    for r in table:
        print(f"N={r['horizon']:3d}  path cost {r['path_cost']:8.2f}  step {r['mean_step_ms']:.2f} ms "
              f"(p95 {r['p95_step_ms']:.2f})  success {r['success_rate_pct']:.0f} %")
    print(f"wrote {args.out}/summary.csv and {args.out}/plots/horizon_sweep.png")
    return 0


def _dfaa_ablation(args: argparse.Namespace) -> int:
    table = studies.dfaa_ablation(args.scenario, _seeds(args), _config(args), args.workers, args.out,
                                      not args.quiet, args.scheduler)
    for r in table:
        print(f"dfaa={r['dfaa']!s:5}  success {100 * r['success_rate']:.0f} %  min altitude "
              f"{r['min_altitude_m']:.1f} m  min GSD {r['min_gsd_cm']:.2f} cm  effective data "
              f"{r['effective_data_mpx_s']:.3f} Mpx/s ({r['effective_data_gain_pct']:+.1f} %)")
    print(f"wrote {args.out}/summary.csv, runs.csv, traces/ and plots/")
    return 0


def _noise_sweep(args: argparse.Namespace) -> int:
    sigmas = [float(s) for s in args.sigmas.split(",")]
    table = studies.noise_sweep(sigmas, args.scenario, _seeds(args), args.algorithms, _config(args),
                                    args.workers, args.out, not args.quiet, args.scheduler)
    for r in table:
        print(f"σ={r['noise_sigma_m']:.1f} m  {r['algorithm']:9s} success {r['success_rate_pct']:.0f} %")
    print(f"wrote {args.out}/summary.csv and {args.out}/plots/noise_sweep.png")
    return 0


HANDLERS = {"demo": _demo, "campaign": _campaign, "scenario": _scenario, "horizon-sweep": _horizon_sweep,
            "noise-sweep": _noise_sweep, "vehicle-sim": _vehicle_sim, "calibrate": _calibrate, "fly": _fly,
            "sitl-campaign": _sitl_campaign, "tracking-budget": _tracking_budget, "record": _record_or_replay,
            "replay": _record_or_replay, "dfaa-ablation": _dfaa_ablation, "mission": mission_commands.run}


def main(argv: list[str] | None = None) -> int:
    """Each sub-command's handler (HANDLERS) on its parsed arguments; a bad input is an error message and
    exit code 2, not a traceback."""
    args = build_parser().parse_args(argv)
    try:
        return HANDLERS[args.command](args)
    except (ValueError, OSError) as err:
        print(f"glintguard: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
