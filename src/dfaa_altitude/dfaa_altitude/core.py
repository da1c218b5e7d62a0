"""The DFAA node core: state, predicted obstacles and planner status in, altitude command out.

No ROS. ``tick`` never raises on bad input: with no valid state yet it returns
None (nothing to command); a state at or below the water (z ≤ 0) holds the
current command; obstacles older than ``obstacle_timeout_s`` are
ignored (W_eff then counts only the river banks); a planner in fallback or
hold counts as an unsafe flight, so no descent starts (guidance module doc).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

from dfaa_altitude.guidance import AltitudeGuidance, DfaaConfig
from dfaa_altitude.width import InvalidMask, WidthConfig, WidthResult, effective_width
from glintguard_common.camera import CAMERAS, Camera
from glintguard_common.river import River
from glintguard_common.state import AltitudeCommand, UAVState
from glintguard_common.superellipsoid import ObstacleArrays


@dataclass(frozen=True)
class DfaaCoreConfig:
    guidance: DfaaConfig = field(default_factory=DfaaConfig)
    width: WidthConfig = field(default_factory=WidthConfig)
    obstacle_timeout_s: float = 1.0
    state_timeout_s: float = 0.5

    def __post_init__(self) -> None:
        if self.obstacle_timeout_s <= 0 or self.state_timeout_s <= 0:
            raise ValueError("timeouts must be positive")


class DfaaCore:
    def __init__(self, river: River, camera: Camera, config: DfaaCoreConfig | None = None,
                 invalid: InvalidMask | None = None) -> None:
        self.river = river
        self.config = config or DfaaCoreConfig()
        self.guidance = AltitudeGuidance(camera, self.config.guidance)
        self.invalid = invalid
        self.state: UAVState | None = None
        self.obstacles = ObstacleArrays.from_obstacles([])
        self.obstacles_stamp = -math.inf
        self.planner_safe = True
        self.last_width: WidthResult | None = None

    def on_state(self, state: UAVState) -> None:
        self.state = state

    def on_obstacles(self, obstacles: ObstacleArrays, stamp: float) -> None:
        self.obstacles, self.obstacles_stamp = obstacles, stamp

    def on_planner_status(self, feasible: bool, fallback_active: bool) -> None:
        self.planner_safe = bool(feasible and not fallback_active)

    def retune(self, config: DfaaCoreConfig) -> None:
        """New thresholds and look-ahead from the next tick; the trigger state is kept."""
        self.config = config
        self.guidance.config = config.guidance

    def tick(self, now: float) -> AltitudeCommand | None:
        state = self.state
        if state is None:
            return None
        safe = self.planner_safe and now - state.t <= self.config.state_timeout_s
        obs = self.obstacles
        if len(obs) and now - self.obstacles_stamp > self.config.obstacle_timeout_s:
            obs = ObstacleArrays.from_obstacles([])
        elif len(obs):
            obs = obs.advanced(now - self.obstacles_stamp)
        self.last_width = effective_width(self.river, obs, state.position, self.config.width, self.invalid)
        altitude = float(state.position[2])
        if altitude <= 0:
            return self.guidance.command(now, self.last_width.w_eff)
        return self.guidance.update(now, self.last_width.w_eff, altitude, safe)


@dataclass(frozen=True)
class DfaaNodeConfig:
    """The DFAA node's parameters (glintguard_bringup/config/dfaa_altitude.yaml)."""

    # what may change in flight (the guidance's tuning, the look-ahead); the rest is flight-critical
    DYNAMIC: ClassVar[tuple[str, ...]] = ("core.guidance.threshold_m", "core.guidance.hysteresis_m",
                                          "core.guidance.release_delay_s", "core.guidance.fill", "core.width.")
    mission_file: str = ""  # mission JSON with the river
    camera: str = "paper"  # a glintguard_common.camera preset
    rate_hz: float = 10.0
    core: DfaaCoreConfig = field(default_factory=DfaaCoreConfig)

    def __post_init__(self) -> None:
        if self.camera not in CAMERAS:
            raise ValueError(f"unknown camera {self.camera!r}; choose from {sorted(CAMERAS)}")


def build_dfaa_core(cfg: DfaaNodeConfig, river: River | None = None) -> DfaaCore:
    return DfaaCore(river or River.from_mission(cfg.mission_file), CAMERAS[cfg.camera], cfg.core)
