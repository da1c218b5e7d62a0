"""UAV state, setpoint and flight envelope (paper Table 1 defaults, eq. 3-6 limits).

All quantities are SI and in the REP-103 ENU ``map`` frame: x east, y north,
z up, yaw measured from +x (east) counter-clockwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


def _finite_vec(value, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.isfinite(arr).all():
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return arr


@dataclass(frozen=True)
class FlightEnvelope:
    """Limits every planner output is clamped to (Table 1 and eq. 3-6).

    The paper gives V0, ω_max and the 40–120 m altitude band; the flight-path
    angle, speed and acceleration limits are ours (a survey multirotor).
    """

    cruise_speed: float = 10.0  # V0 [m/s]
    max_speed: float = 12.0  # [m/s]
    max_turn_rate: float = 0.5  # ω_max [rad/s]
    min_flight_path_angle: float = -0.35  # θ_min [rad]
    max_flight_path_angle: float = 0.35  # θ_max [rad]
    min_altitude: float = 40.0  # h_min [m]
    max_altitude: float = 120.0  # h_max [m]
    max_acceleration: float = 4.0  # [m/s²]
    dt: float = 0.1  # ΔT [s]

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not math.isfinite(value):
                raise ValueError(f"envelope {name} must be finite, got {value}")
        if not 0 < self.cruise_speed <= self.max_speed:
            raise ValueError("need 0 < cruise_speed <= max_speed")
        if self.max_turn_rate <= 0 or self.max_acceleration <= 0 or self.dt <= 0:
            raise ValueError("max_turn_rate, max_acceleration and dt must be positive")
        if not self.min_flight_path_angle < 0 < self.max_flight_path_angle < math.pi / 2:
            raise ValueError("need min_flight_path_angle < 0 < max_flight_path_angle < pi/2")
        if not 0 <= self.min_altitude < self.max_altitude:
            raise ValueError("need 0 <= min_altitude < max_altitude")

    def clamp_velocity(self, velocity: np.ndarray) -> np.ndarray:
        """Clamp speed to max_speed and the flight-path angle to [θ_min, θ_max]."""
        v = np.asarray(velocity, dtype=float)
        horiz = math.hypot(v[0], v[1])
        speed = min(float(np.linalg.norm(v)), self.max_speed)
        theta = math.atan2(v[2], horiz) if speed > 0 else 0.0
        theta = min(max(theta, self.min_flight_path_angle), self.max_flight_path_angle)
        psi = math.atan2(v[1], v[0]) if horiz > 0 else 0.0
        return speed * np.array([math.cos(theta) * math.cos(psi), math.cos(theta) * math.sin(psi), math.sin(theta)])

    def clamp_altitude(self, z: float) -> float:
        return min(max(z, self.min_altitude), self.max_altitude)


@dataclass(frozen=True)
class UAVState:
    """Vehicle state at time ``t`` (seconds of the run's clock)."""

    t: float
    position: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    yaw: float = 0.0

    def __post_init__(self) -> None:
        if not math.isfinite(self.t):
            raise ValueError("state time must be finite")
        object.__setattr__(self, "position", _finite_vec(self.position, "position"))
        object.__setattr__(self, "velocity", _finite_vec(self.velocity, "velocity"))
        if not math.isfinite(self.yaw):
            raise ValueError("yaw must be finite")


@dataclass(frozen=True)
class Setpoint:
    """What the planner asks of the vehicle for the next ΔT: always finite."""

    t: float
    position: np.ndarray
    velocity: np.ndarray
    yaw: float
    yaw_rate: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _finite_vec(self.position, "setpoint position"))
        object.__setattr__(self, "velocity", _finite_vec(self.velocity, "setpoint velocity"))
        if not (math.isfinite(self.t) and math.isfinite(self.yaw) and math.isfinite(self.yaw_rate)):
            raise ValueError("setpoint time, yaw and yaw_rate must be finite")


@dataclass(frozen=True)
class AltitudeCommand:
    """DFAA's output (paper eq. 3-10, 3-23): the altitude the planner steers to.

    ``vertical_speed`` is the vertical guidance term δu_z = −k_h·h·(h² − H²)
    (eq. 3-23) saturated at ±``max_rate``: a Lyapunov-decreasing law for
    V = (h² − H²)² (eq. 3-30), so h converges monotonically to H.
    """

    t: float
    target_altitude: float  # H [m]
    active: bool  # W_eff < τ: DFAA is holding a lower target
    effective_width_m: float = math.nan  # W_eff ahead (NaN: undefined, e.g. off the river)
    gsd_m: float = math.nan  # expected ground sampling distance at H
    k_h: float = 2e-4  # [1/(m²·s)]
    max_rate: float = 3.0  # |δu_z| limit [m/s]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t) and math.isfinite(self.target_altitude) and self.target_altitude > 0):
            raise ValueError(f"altitude command needs a finite time and a positive target, got {self}")
        if not (self.k_h > 0 and self.max_rate > 0):
            raise ValueError("k_h and max_rate must be positive")

    def vertical_speed(self, h: np.ndarray | float) -> np.ndarray:
        """δu_z at altitude(s) h (eq. 3-23 with the paper's proportionality −k_h)."""
        h = np.asarray(h, dtype=float)
        big_h = self.target_altitude
        return np.clip(-self.k_h * h * (h * h - big_h * big_h), -self.max_rate, self.max_rate)


def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """Wrap to (−π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(angle), 2.0 * np.pi)


def arctan2(y: np.ndarray | float, x: np.ndarray | float) -> np.ndarray:
    """``np.arctan2`` of contiguous copies of its arguments (0-d stays 0-d). numpy 1.26 with AVX-512 computes
    arctan2 of strided views (a column of an (N, 3) array) by a path that now and then differs
    in the last bit from run to run in one process; contiguous arguments always take the same
    (SIMD) path, and numpy 2.x gives the same bits for both. Flight metrics must be reproducible
    to the bit (a campaign on a cluster equals a local one), so every vector arctan2 goes here."""
    return np.arctan2(np.array(y, dtype=float, order="C"), np.array(x, dtype=float, order="C"))


def heading_and_path_angle(velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Heading ψ and flight-path angle θ of (..., 3) velocities."""
    v = np.asarray(velocity, dtype=float)
    horiz = np.hypot(v[..., 0], v[..., 1])
    return arctan2(v[..., 1], v[..., 0]), arctan2(v[..., 2], horiz)
