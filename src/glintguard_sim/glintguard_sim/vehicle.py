"""Simulated UAV: a point mass that tracks setpoints within its own limits.

The commanded velocity is the setpoint's feed-forward plus a proportional
correction toward the setpoint position (as PX4/ArduPilot position control
does); the vehicle then turns at most ω_max, climbs within the flight-path
angle limits and changes speed at most a_max·ΔT per step. A setpoint that
asks for more (a sharp turn, a jump in speed) is not met: the planner gets
what the vehicle does, never what it asked for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glintguard_common.state import FlightEnvelope, Setpoint, UAVState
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
