"""Simulated UAVs: the calibrated autopilot response (the default) and an ideal point mass.

``CalibratedVehicle`` flies the planner's setpoints as PX4 or ArduPilot SITL does (fitted in
docs/bridge.md). ``PointMassVehicle`` is the older idealisation: the commanded velocity is the
setpoint's feed-forward plus a proportional correction toward the setpoint position; the
vehicle then turns at most ω_max, climbs within the flight-path
angle limits and changes speed at most a_max·ΔT per step. A setpoint that
asks for more (a sharp turn, a jump in speed) is not met: the planner gets
what the vehicle does, never what it asked for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glintguard_common.state import FlightEnvelope, Setpoint, UAVState
from glintguard_common.vehicle_model import ModelVehicle, ResponseModel
from ifds_planner.plan import steer_velocity


@dataclass
class PointMassVehicle:
    envelope: FlightEnvelope
    state: UAVState
    position_gain: float = 0.5  # [1/s]

    def step(self, setpoint: Setpoint, dt: float) -> UAVState:
        env, s = self.envelope, self.state
        lead = setpoint.t - s.t  # the setpoint position is for time setpoint.t
        want = setpoint.velocity + self.position_gain * (setpoint.position - (s.position + setpoint.velocity * lead))
        speed = np.linalg.norm(want)
        if speed > env.max_speed:
            want = want * (env.max_speed / speed)
        vel = steer_velocity(s.velocity, want, env.max_turn_rate * dt, env.min_flight_path_angle,
                             env.max_flight_path_angle, env.max_acceleration * dt)
        pos = s.position + vel * dt
        yaw = float(np.arctan2(vel[1], vel[0])) if np.hypot(vel[0], vel[1]) > 0.5 else s.yaw
        self.state = UAVState(s.t + dt, pos, vel, yaw)
        return self.state


@dataclass
class CalibratedVehicle:
    """The vehicle as the bridge drives it (``sim_bridge.bridge``): the autopilot's fitted response
    (``glintguard_common.vehicle_model``) to targets streamed at ``stream_hz``, each the setpoint's
    position moved along its velocity to the send time + ``lead_s``, with the acceleration
    feed-forward of successive setpoints."""

    model: ResponseModel
    state: UAVState
    stream_hz: float = 20.0
    lead_s: float = 0.0

    def __post_init__(self) -> None:
        s = self.state
        self._vehicle = ModelVehicle(self.model, s.t, s.position, s.velocity)
        self._last_velocity: np.ndarray | None = None

    def step(self, setpoint: Setpoint, dt: float) -> UAVState:
        t0 = self.state.t
        accel = np.zeros(3) if self._last_velocity is None else (setpoint.velocity - self._last_velocity) / dt
        self._last_velocity = setpoint.velocity
        sends = max(1, int(round(dt * self.stream_hz)))
        for k in range(sends):
            t = t0 + k * dt / sends
            self._vehicle.advance(t)
            self._vehicle.command(t, setpoint.position + setpoint.velocity * (t + self.lead_s - setpoint.t),
                                  setpoint.velocity, accel)
        self._vehicle.advance(t0 + dt)
        vel = self._vehicle.velocity
        yaw = float(np.arctan2(vel[1], vel[0])) if np.hypot(vel[0], vel[1]) > 0.5 else self.state.yaw
        self.state = UAVState(t0 + dt, self._vehicle.position, vel, yaw)
        return self.state
