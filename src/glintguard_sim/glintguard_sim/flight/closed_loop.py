"""One closed-loop flight: scenario truth → perception → planner → vehicle, at ΔT.

The planner sees the obstacles expanded by the safety margin and, with
``noise_sigma_m`` > 0, with Gaussian noise on their centres, drawn afresh
every step from a generator seeded by the scenario alone (so every algorithm
meets the same noise). Without tracking it is also told each obstacle's true
velocity and growth; with ``track_obstacles`` the noisy detections (shape
only) go through the shadow predictor's EKF tracker, and the planner gets the
tracks: estimated motion, ids and extents inflated for the horizon. Scoring
always uses the truth.

With ``dfaa`` (the default) the IFDS+MPC flight also runs the DFAA core at
every step on the perceived obstacles (no safety margin: W_eff is about what
the camera sees): its altitude command is the planner's vertical guidance
term. The baselines fly at the survey altitude, as in the paper.

The vehicle (``vehicle``) is by default the ArduPilot Copter SITL's fitted response
(``CalibratedVehicle``; "px4" for PX4's, "point_mass" for the older ideal vehicle), and the
planners' envelope is matched to it (``vehicle_model.matched_envelope``): top speed, cruise
speed, acceleration, turn rate and flight-path angles the vehicle can follow, as ``glintguard
fly`` matches it to the real autopilot.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from dfaa_altitude.core import DfaaCore, DfaaCoreConfig
from dfaa_altitude.kernel import warm_up as dfaa_warm_up
from glintguard_common.camera import CAMERAS
from glintguard_common.params import from_params, load_node_params
from glintguard_common.state import FlightEnvelope, UAVState, heading_and_path_angle
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid
from glintguard_common.vehicle_model import CALIBRATED, VEHICLES, matched_envelope, planner_margins
from glintguard_sim.flight.vehicle import CalibratedVehicle, PointMassVehicle
from glintguard_sim.perception.image_shadows import PERCEPTIONS, PredictedShadows
from glintguard_sim.world import metrics
from glintguard_sim.world.coverage import WaterRaster, coverage
from glintguard_sim.world.scenario import KINDS, Scenario
from glintguard_sim.world.truth import truth_of
from ifds_planner.baselines import IFDSConfig, PIDConfig, PidPlanner, ifds_only_planner
from ifds_planner.core import CoreConfig, PlannerCore
from ifds_planner.mpc import IfdsMpcPlanner, MPCConfig
from ifds_planner.plan import Planner
from ifds_planner.reference import CenterlineField
from ifds_planner.warm import warm_up
from shadow_predictor.tracking import ShadowTracker, TrackerConfig

ALGORITHMS = ("pid", "ifds", "ifds_mpc")
PREDICTOR_EVERY = 2  # control steps per shadow-predictor cycle (5 Hz)
POINT_MASS_MARGIN_M = 6.0  # the ideal vehicle has no tracking error to budget: the paper set-up's margin


@dataclass(frozen=True)
class SimConfig:
    envelope: FlightEnvelope = field(default_factory=FlightEnvelope)
    mpc: MPCConfig = field(default_factory=MPCConfig)
    pid: PIDConfig = field(default_factory=PIDConfig)
    ifds: IFDSConfig = field(default_factory=IFDSConfig)
    safety_margin_m: float | None = None  # None: the vehicle's tracking budget (planner_margins); point mass 6 m
    replan_distance_m: float | None = None  # None: likewise; point mass CoreConfig's 5 m
    noise_sigma_m: float = 0.0
    camera: str = "paper"
    track_obstacles: bool = False
    dfaa: bool = True  # DFAA altitude guidance for ifds_mpc (off: the ablation's fixed altitude)
    dfaa_config: DfaaCoreConfig = field(default_factory=DfaaCoreConfig)
    frame_interval_s: float = 1.0  # camera trigger period for the effective-data rate
    vehicle: str = "ardupilot"  # "ardupilot" / "px4": the calibrated SITL response; "point_mass": ideal
    compiled_coverage: bool = True  # the coverage's shadow mask by numba (False: numpy, the reference)
    field_gains: tuple[float, float] | None = None  # (χ_∞ [deg], L [m]) instead of CenterlineField's (tuning)
    centre_filter_gain: float = 1.0  # the planner core's α on obstacle centres (CoreConfig; 1: off)
    perception: str = "world"  # what the shadow predictor observes (image_shadows.ObservedShadows)
    terrain_from_dsm: bool = True  # with a camera: the predictor also casts the DSM's shadows (PredictedShadows)
    start_speed_m_s: float | None = None  # along the river at the start (None: the cruise speed; 0: a hover)

    def __post_init__(self) -> None:
        if self.vehicle not in VEHICLES:
            raise ValueError(f"unknown vehicle {self.vehicle!r}; choose from {VEHICLES}")
        if self.vehicle in CALIBRATED:  # plan only what the vehicle can follow
            object.__setattr__(self, "envelope", matched_envelope(self.envelope, CALIBRATED[self.vehicle]))
        if min(self.margins) < 0 or self.noise_sigma_m < 0:
            raise ValueError("safety_margin_m, replan_distance_m and noise_sigma_m must be >= 0")
        if self.camera not in CAMERAS:
            raise ValueError(f"unknown camera {self.camera!r}; choose from {sorted(CAMERAS)}")
        if self.perception not in PERCEPTIONS:
            raise ValueError(f"unknown perception {self.perception!r}; choose from {PERCEPTIONS}")
        if self.start_speed_m_s is not None and not 0.0 <= self.start_speed_m_s <= self.envelope.max_speed:
            raise ValueError(f"start_speed_m_s must lie in [0, {self.envelope.max_speed}] m/s, "
                             f"got {self.start_speed_m_s}")

    @property
    def margins(self) -> tuple[float, float]:
        """(safety margin, re-anchor distance) flown: the fields, or where None the vehicle's
        (planner_margins), resolved here so that ``replace(cfg, vehicle=...)`` takes the new vehicle's."""
        margin, replan = planner_margins(self.vehicle) or (POINT_MASS_MARGIN_M, CoreConfig.replan_distance_m)
        return (margin if self.safety_margin_m is None else self.safety_margin_m,
                replan if self.replan_distance_m is None else self.replan_distance_m)

    def core_config(self) -> CoreConfig:
        """The planner core's configuration: this flight's margins and centre filter."""
        margin, replan = self.margins
        return CoreConfig(safety_margin_m=margin, replan_distance_m=replan, centre_filter_gain=self.centre_filter_gain)

    def reference(self) -> SimConfig:
        """The same configuration with every compiled kernel replaced by its numpy reference (the
        planner's cycle, DFAA's width, the coverage's shadow mask): the same flights, only slower."""
        width = replace(self.dfaa_config.width, compiled=False)
        return replace(self, mpc=replace(self.mpc, compiled=False), compiled_coverage=False,
                       dfaa_config=replace(self.dfaa_config, width=width))


@dataclass
class Episode:
    scenario: Scenario
    algorithm: str
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    yaws: np.ndarray
    step_s: np.ndarray
    fallback_steps: int
    reached_goal: bool
    config: SimConfig
    altitude_commands: np.ndarray  # (steps, 3): target H, active, W_eff (NaN without DFAA)

    def trajectory_rows(self) -> np.ndarray:
        """t, x, y, z, vx, vy, vz, yaw, pitch per control step."""
        _, pitch = heading_and_path_angle(self.velocities)
        return np.column_stack((self.times, self.positions, self.velocities, self.yaws, pitch))

    def coverage(self, water: WaterRaster | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Effective coverage area [m²] and valid ratio of the footprint per step."""
        water = water or WaterRaster.from_river(self.scenario.river)
        return coverage(self.positions, self.yaws, self.times, CAMERAS[self.config.camera], water,
                        self.scenario.obstacle_arrays(), self.scenario.world, self.config.compiled_coverage)

    def altitude_trace(self, valid_ratio: np.ndarray) -> np.ndarray:
        """t, z, target H, active, W_eff, swath [m], GSD [cm], valid ratio per step (Fig. 13)."""
        cam = CAMERAS[self.config.camera]
        cmd = np.vstack((self.altitude_commands, self.altitude_commands[-1:]))[: len(self.times)]
        z = self.positions[:, 2]
        return np.column_stack((self.times, z, cmd, cam.footprint_size_m(z)[0], cam.gsd_m(z) * 100.0, valid_ratio))

    def metrics(self, water: WaterRaster | None = None,
                covered: tuple[np.ndarray, np.ndarray] | None = None) -> dict:
        """The run's metrics (docs/metrics.md); ``covered`` is ``self.coverage()`` if known."""
        obs = self.scenario.obstacle_arrays()
        dt = float(self.times[1] - self.times[0]) if len(self.times) > 1 else 0.1
        collided, min_dist = truth_of(self.scenario).flight(self.positions, self.times)
        cam = CAMERAS[self.config.camera]
        area, ratio = covered or self.coverage(water)
        gsd_cm = cam.gsd_m(self.positions[:, 2]) * 100.0
        return {
            "success": bool(self.reached_goal and not collided),
            "collided": collided,
            "reached_goal": bool(self.reached_goal),
            "path_length_m": metrics.path_length(self.positions),
            "smoothness": metrics.smoothness(self.velocities, dt),
            "min_obstacle_distance_m": min_dist,
            "mean_coverage_ratio": float(ratio.mean()),
            "peak_effective_coverage_m2": float(area.max()),
            "mean_effective_coverage_m2": float(area.mean()),
            "flight_time_s": float(self.times[-1] - self.times[0]),
            "path_cost": metrics.path_cost(self.positions, self.velocities, self.times, obs,
                                           reference_field(self.scenario, self.config),
                                           self.config.mpc),
            "fallback_steps": self.fallback_steps,
            "min_altitude_m": float(self.positions[:, 2].min()),
            "min_gsd_cm": float(gsd_cm.min()),
            "mean_gsd_cm": float(gsd_cm.mean()),
            "effective_data_mpx_s": effective_data_rate(ratio, cam.width_px * cam.height_px,
                                                        self.config.frame_interval_s),
            "dfaa_active_s": float(np.nansum(self.altitude_commands[:, 1]) * dt),
            "mean_step_ms": float(self.step_s.mean() * 1e3),
            "p95_step_ms": float(np.percentile(self.step_s, 95) * 1e3),
        }


def sim_config_from_yaml(config_dir: Path, base: SimConfig | None = None) -> SimConfig:
    """The simulation flown with the nodes' parameter files (glintguard_bringup/config): the
    planner's envelope, MPC tuning and centre filter, DFAA's camera and configuration; the YAML's
    margins for the point mass, a calibrated vehicle's own otherwise (as the launch file overrides them)."""
    from dfaa_altitude.core import DfaaNodeConfig
    from ifds_planner.core import PlannerNodeConfig

    planner = from_params(PlannerNodeConfig, load_node_params(config_dir / "ifds_planner.yaml", "ifds_planner"))
    dfaa = from_params(DfaaNodeConfig, load_node_params(config_dir / "dfaa_altitude.yaml", "dfaa_altitude"))
    base = base or SimConfig()
    margins = {} if planner_margins(base.vehicle) else {"safety_margin_m": planner.core.safety_margin_m,
                                                        "replan_distance_m": planner.core.replan_distance_m}
    return replace(base, envelope=planner.envelope, mpc=planner.mpc, centre_filter_gain=planner.core.centre_filter_gain,
                   camera=dfaa.camera, dfaa_config=dfaa.core, **margins)


def effective_data_rate(valid_ratio: np.ndarray, pixels: int, frame_interval_s: float) -> float:
    """Valid water pixels (not shadow, not glint, on the river) acquired per second [Mpx/s]:
    a frame every ``frame_interval_s``, each worth its valid fraction of the sensor (docs/metrics.md)."""
    return float(np.mean(valid_ratio)) * pixels / frame_interval_s / 1e6


def reference_field(scenario: Scenario, cfg: SimConfig) -> CenterlineField:
    """The centerline field every algorithm follows, converging on the scenario's goal."""
    gains = {} if cfg.field_gains is None else {"approach_angle": np.deg2rad(cfg.field_gains[0]),
                                                "lateral_scale": float(cfg.field_gains[1])}
    return CenterlineField(scenario.river, cfg.envelope.cruise_speed, scenario.survey_altitude,
                           goal=(float(scenario.goal[0]), float(scenario.goal[1])), **gains)


def make_planner(algorithm: str, scenario: Scenario, cfg: SimConfig) -> Planner:
    if algorithm == "ifds" or (algorithm == "ifds_mpc" and cfg.mpc.compiled):
        warm_up()  # once per process: the kernel's load is not a step time
    field_ = reference_field(scenario, cfg)
    if algorithm == "pid":
        return PidPlanner(field_, cfg.envelope, cfg.pid)
    if algorithm == "ifds":
        return ifds_only_planner(field_, cfg.envelope, cfg.ifds)
    if algorithm == "ifds_mpc":
        return IfdsMpcPlanner(field_, cfg.envelope, cfg.mpc)
    raise ValueError(f"unknown algorithm {algorithm!r}; choose from {ALGORITHMS}")


def initial_state(scenario: Scenario, speed: float) -> UAVState:
    tan = scenario.river.project(scenario.start).tangent
    return UAVState(0.0, scenario.start, np.append(tan * speed, 0.0), float(np.arctan2(tan[1], tan[0])))


def predicted_shadows(scenario: Scenario, cfg: SimConfig) -> PredictedShadows | None:
    """The shadow predictor the flight perceives through (None: the ellipsoid truth itself)."""
    if scenario.world is None and cfg.perception == "world":
        return None
    sun = truth_of(scenario).sun  # the ellipsoid families have no DSM: any sun above the horizon does
    return PredictedShadows(scenario, cfg.perception, PREDICTOR_EVERY * cfg.envelope.dt,
                            cfg.mpc.horizon * cfg.envelope.dt, sun, cfg.terrain_from_dsm)


def _tracked(tracker: ShadowTracker, detected: ObstacleArrays, horizon_s: float) -> ObstacleArrays:
    """Detections (shapes now, motion unknown) → EKF tracks → what the planner sees."""
    tracker.step([SuperEllipsoid(center=c, semi_axes=a, exponents=e, yaw=y) for c, a, e, y in
                  zip(detected.center, detected.semi_axes, detected.exponents, detected.yaw, strict=True)])
    return ObstacleArrays.from_obstacles(tracker.predicted_obstacles(horizon_s))


def run_episode(scenario: Scenario, algorithm: str, cfg: SimConfig | None = None, on_step=None) -> Episode:
    """One flight. ``on_step(state, perceived, altitude_command, result)`` sees every control
    step's inputs and outputs (``glintguard record`` writes them to a bag)."""
    cfg = cfg or SimConfig()
    env = cfg.envelope
    planner = make_planner(algorithm, scenario, cfg)
    truth = scenario.obstacle_arrays()
    noise_rng = np.random.default_rng([KINDS.index(scenario.family), scenario.seed, 17])
    start = initial_state(scenario, env.cruise_speed if cfg.start_speed_m_s is None else cfg.start_speed_m_s)
    vehicle = CalibratedVehicle(CALIBRATED[cfg.vehicle], start, lead_s=CALIBRATED[cfg.vehicle].delay_s) \
        if cfg.vehicle in CALIBRATED else PointMassVehicle(env, start)
    steps = int(round(scenario.time_limit / env.dt))
    rec = np.empty((steps + 1, 5))  # t, x, y, z, yaw
    step_s = np.empty(steps)
    fallback = 0
    reached = False
    commands = np.full((steps, 3), np.nan)
    if cfg.dfaa and algorithm == "ifds_mpc" and cfg.dfaa_config.width.compiled:
        dfaa_warm_up()  # once per process
    dfaa = DfaaCore(scenario.river, CAMERAS[cfg.camera], cfg.dfaa_config) \
        if cfg.dfaa and algorithm == "ifds_mpc" else None
    s = vehicle.state
    rec[0] = (s.t, *s.position, s.yaw)
    vel = [s.velocity]
    n = 0
    core = PlannerCore(planner, env, cfg.core_config())
    tracker = ShadowTracker(TrackerConfig(dt=env.dt, position_noise_m=max(cfg.noise_sigma_m, 0.3))) \
        if cfg.track_obstacles else None
    predictor = predicted_shadows(scenario, cfg)
    for n in range(1, steps + 1):
        perceived = truth.advanced(s.t)
        if cfg.noise_sigma_m > 0:
            noise = noise_rng.normal(0.0, 1.0, (len(truth), 3)) * cfg.noise_sigma_m
            noise[:, 2] = 0.0
            perceived = perceived.with_centers(perceived.center + noise)
        if tracker is not None:
            perceived = _tracked(tracker, perceived, cfg.mpc.horizon * env.dt)
        if predictor is not None:
            if (n - 1) % PREDICTOR_EVERY == 0:  # the shadow predictor runs at 5 Hz on the observed mask
                predictor.update(s.t, s.position, s.yaw)
            perceived = predictor.at(s.t)
        core.on_state(s)
        core.on_obstacles(perceived, s.t)
        t0 = time.perf_counter()
        if dfaa is not None:
            dfaa.on_state(s)
            dfaa.on_obstacles(perceived, s.t)
            command = dfaa.tick(s.t)
            core.on_altitude(command)
            commands[n - 1] = (command.target_altitude, command.active, command.effective_width_m)
        result = core.tick(s.t)
        step_s[n - 1] = time.perf_counter() - t0
        fallback += result.status.fallback_active
        if dfaa is not None:
            dfaa.on_planner_status(result.status.feasible, result.status.fallback_active)
        if on_step is not None:
            on_step(s, perceived, core.altitude, result)
        s = vehicle.step(result.setpoint, env.dt)
        rec[n] = (s.t, *s.position, s.yaw)
        vel.append(s.velocity)
        if np.linalg.norm(s.position[:2] - scenario.goal[:2]) <= scenario.goal_radius:
            reached = True
            break
    rec = rec[: n + 1]
    return Episode(scenario, algorithm, rec[:, 0], rec[:, 1:4], np.array(vel), rec[:, 4], step_s[:n],
                   fallback, reached, cfg, commands[:n])
