"""A multirotor under its autopilot's position controller: the response to our targets.

What the autopilot does with a SET_POSITION_TARGET_LOCAL_NED (position p_t, velocity v_t and
acceleration a_t feed-forward), as a cascade with the limits both PX4 and ArduPilot apply:

    v_cmd = v_t + k_pos·(p_t − p)              |v_cmd,xy| ≤ v_max,xy, −v_descent ≤ v_cmd,z ≤ v_climb
    a_cmd = a_t + k_vel·(v_cmd − v)            |a_cmd,xy| ≤ a_max,xy, |a_cmd,z| ≤ a_max,z
                                               (a_t dropped on an axis whose v_cmd saturates;
                                               |k_vel·(v_cmd − v)| ≤ √(2 j_max |v_cmd − v|))
    ȧ     = clip((a_cmd − a)/h, |·| ≤ j_max)    (jerk limit; h the integration step)
    v̇ = a,  ṗ = v

The square-root bound on the velocity feedback is the "sqrt controller" of ArduPilot's position control:
the acceleration can ramp down at j_max before the velocity error closes, so a low jerk limit gives a slow
response, not a limit cycle around the target velocity (it binds only for |v_cmd − v| > 2 j_max/k_vel²,
over 40 m/s for both calibrated autopilots).
Every target takes effect ``delay_s`` after it is sent (estimator, control and transport
delays together): the whole response is shifted, so a target moving at v is followed ``delay_s``·v
behind, which is what the bridge's ``target_lead_s`` makes up for. The parameters are fitted per
autopilot against its SITL (``glintguard calibrate``, ``glintguard_sim.live.calibrate``; docs/bridge.md
has the fit and its error on whole dense flights): ``CALIBRATED``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import asdict, astuple, dataclass, replace

import numpy as np

from glintguard_common.state import FlightEnvelope


@dataclass(frozen=True)
class ResponseModel:
    delay_s: float = 0.1
    k_pos: float = 1.0  # [1/s]
    k_vel: float = 2.0  # [1/s]
    max_speed_xy: float = 12.0  # [m/s]
    max_climb: float = 2.5  # [m/s] (ArduPilot WPNAV_SPEED_UP, PX4 MPC_Z_VEL_MAX_UP)
    max_descent: float = 1.5  # [m/s] (ArduPilot WPNAV_SPEED_DN, PX4 MPC_Z_VEL_MAX_DN)
    max_accel_xy: float = 4.0  # [m/s²]
    max_accel_z: float = 3.0
    max_jerk: float = 20.0  # [m/s³]
    step_s: float = 0.02  # integration step

    def __post_init__(self) -> None:
        values = asdict(self)
        if not all(math.isfinite(v) and v > 0 for k, v in values.items() if k != "delay_s"):
            raise ValueError(f"response model parameters must be positive and finite: {values}")
        if not 0 <= self.delay_s <= 2.0:
            raise ValueError("delay_s must be in [0, 2] s")


class ModelVehicle:
    """The response model integrated in time (compiled: ``vehicle_kernel.integrate``); targets queued by the time
    they take effect.

    A target is (p_t, v_t, a_t) valid at its stamp: between targets the position target moves
    along v_t, as both autopilots propagate it. ``p``, ``v`` and ``a`` are views of the state.
    """

    def __init__(self, model: ResponseModel, t: float, position, velocity=(0.0, 0.0, 0.0)) -> None:
        # numba is loaded where a model vehicle flies, not where the calibrated constants are read (the launch)
        from glintguard_common.vehicle_kernel import integrate

        self._integrate = integrate
        self.model = model
        self._params = np.array(astuple(model), dtype=float)
        self.reset(t, position, velocity)

    def reset(self, t: float, position, velocity=(0.0, 0.0, 0.0)) -> None:
        """At ``t``, at ``position`` with ``velocity``, no acceleration and no target."""
        self.t = float(t)
        self._x = np.concatenate((np.asarray(position, dtype=float), np.asarray(velocity, dtype=float), np.zeros(3)))
        self.p, self.v, self.a = self._x[0:3], self._x[3:6], self._x[6:9]
        self._queue: deque = deque()
        self._target = np.full(10, np.nan)  # (stamp, p, v, a) in effect

    def command(self, t: float, position, velocity, accel=(0.0, 0.0, 0.0)) -> None:
        """A target sent at ``t`` (positions valid at ``t``)."""
        row = np.empty(10)
        row[0], row[1:4], row[4:7], row[7:10] = t, position, velocity, accel
        self._queue.append((t + self.model.delay_s, row))

    def advance(self, t_end: float) -> None:
        while self.t < t_end - 1e-9:
            while self._queue and self._queue[0][0] <= self.t + 1e-9:
                self._target = self._queue.popleft()[1]
            stop_at = self._queue[0][0] if self._queue else math.inf
            self.t = self._integrate(self._x, self.t, t_end, stop_at, self._target, self._params)

    @property
    def position(self) -> np.ndarray:
        return self.p.copy()

    @property
    def velocity(self) -> np.ndarray:
        return self.v.copy()


def replay(model: ResponseModel, targets: np.ndarray, times: np.ndarray, position, velocity) -> np.ndarray:
    """Positions (len(times), 3) of a model vehicle driven by ``targets`` rows
    (t, p[3], v[3], a[3]), starting at ``times[0]`` from ``position``, ``velocity``."""
    veh = ModelVehicle(model, times[0], position, velocity)
    out = np.empty((len(times), 3))
    k = 0
    for i, t in enumerate(times):
        while k < len(targets) and targets[k, 0] <= t:
            row = targets[k]
            veh.advance(row[0])
            veh.command(row[0], row[1:4], row[4:7], row[7:10])
            k += 1
        veh.advance(t)
        out[i] = veh.p
    return out


# fitted by ``glintguard calibrate --fit`` to the SITLs of ../shared/sitl flying the manoeuvre schedule
# at the matched envelope (docs/bridge.md, "The calibrated model"; recordings in glintguard_sim/data/sitl):
# ArduCopter 4.7.0-dev with WPNAV_SPEED 1200, WPNAV_ACCEL 500, PSC_JERK_XY 20 (RMS 0.58 m over the schedule); PX4 1.15.4
# SIH (RMS 1.28 m; its acceleration limit was never reached, so max_accel_xy is loosely determined).
# Climb and descent limits are the autopilots' reported WPNAV_SPEED_UP/DN and MPC_Z_VEL_MAX_UP/DN.
CALIBRATED: dict[str, ResponseModel] = {
    "ardupilot": ResponseModel(delay_s=0.106, k_pos=0.854, k_vel=1.656, max_speed_xy=9.59, max_climb=2.5,
                               max_descent=1.5, max_accel_xy=3.86, max_jerk=57.1),
    "px4": ResponseModel(delay_s=0.381, k_pos=0.723, k_vel=1.557, max_speed_xy=9.98, max_climb=3.0,
                         max_descent=1.5, max_accel_xy=13.15, max_jerk=89.1),
}
VEHICLES = ("point_mass", "ardupilot", "px4")
# The tracking-error budget (``glintguard tracking-budget`` over the real-SITL campaign; docs/bridge.md,
# docs/data/sitl-campaign/margins.json): each autopilot's p99 cross-track error from its targets in the
# survey at speed, the larger of calm air and wind.
TRACKING_P99_M = {"ardupilot": 2.88, "px4": 3.21}
CLEARANCE_M = 4.0  # what the planner keeps from a shadow beyond the autopilot's tracking error
MARGIN = 0.8  # the planner asks at most this fraction of the vehicle's speed and acceleration


def planner_margins(vehicle: str) -> tuple[float, float] | None:
    """(safety margin, re-anchor distance) [m] that a calibrated vehicle's tracking error asks of the
    planner (``ifds_planner.core.CoreConfig``): CLEARANCE_M plus its p99 cross-track error, and that error,
    so that the planner re-plans from the measured state before the vehicle has used up the margin; None for
    a vehicle without a measured budget (the ideal point mass)."""
    error = TRACKING_P99_M.get(vehicle)
    return None if error is None else (CLEARANCE_M + error, error)


def matched_envelope(envelope: FlightEnvelope, model: ResponseModel, margin: float = MARGIN) -> FlightEnvelope:
    """The envelope the vehicle can follow: speeds up to its top speed, cruise at most ``margin`` of
    it (room to catch up), acceleration at most ``margin`` of its own, and a turn rate whose
    centripetal acceleration ω·V0 stays within that, and flight-path angles the climb and descent
    limits allow at cruise speed. Never loosens ``envelope``; idempotent."""
    cruise = min(envelope.cruise_speed, margin * model.max_speed_xy)
    accel = min(envelope.max_acceleration, margin * model.max_accel_xy)
    return replace(envelope, max_speed=min(envelope.max_speed, model.max_speed_xy), cruise_speed=cruise,
                   max_acceleration=accel, max_turn_rate=min(envelope.max_turn_rate, accel / cruise),
                   min_flight_path_angle=max(envelope.min_flight_path_angle,
                                             -math.atan(margin * model.max_descent / cruise)),
                   max_flight_path_angle=min(envelope.max_flight_path_angle,
                                             math.atan(margin * model.max_climb / cruise)))
