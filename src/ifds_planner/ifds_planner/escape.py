"""The escape manoeuvre: the MPC's fallback for a cycle in which no IFDS candidate is feasible.

Every MPC candidate follows the modulated field forward. When a moving shadow closes the channel,
none of them is feasible, and flying the best of them on lets the shadow catch the UAV. The escape
instead rolls out constant velocity commands, ``headings`` directions × ``speeds`` (multiples of V0,
capped at the top speed), through the MPC's vehicle model (``plan.predicted_step``: turn rate,
acceleration, flight-path limits, the altitude band) for ``horizon_s``, longer than the MPC's window,
against the obstacles' predicted motion. A command more than 90° off the current velocity is a
reversal, rolled out twice: flown at the crawl speed until the heading has come round, so the UAV
brakes along its heading, as a multicopter does, instead of swinging out on a V0/ω_max = 20 m
radius through whatever lies beside it; and by a stop, braking to rest along the heading and leaving
in the command's direction (the model's vehicle at rest takes any heading), the only way back that
does not take the 6 s of a turn. Of the commands it picks

0. with the MPC's survival map (``ifds_planner.viability``), the longest survival: the time a rollout
   first enters a perceived shadow, else how long the map says the vehicle can stay out after
   braking from the rollout's end; among those, a command without a stop (a stop costs the
   smoothness S up to 100, see below);
1. the largest clearance to the perceived shadows (λ = 1) over the whole rollout, counted up to
   each obstacle's safety margin and in steps of ``clearance_step_m`` (so that every command that
   keeps the full margin is equally safe);
2. among those, the least depth inside the perceived shadows, averaged over the rollout: when a
   shadow detected late is already on the UAV, every command shares that least clearance (the
   vehicle cannot leave at once), and this picks the way out that spends the least time inside,
   not the most progress through it (an average of the clearance itself would reward crossing a
   thin shadow to the open water beyond);
3. among those (every command that stays out, most of the time), the most progress along the
   reference flow, with ``keep_bonus_m`` for the last cycle's command, so that the escape does not
   flip between equal choices.

With the MPC's bank constraint (``bank``: the river and the margin inside its banks), the water
comes first: of the commands that stay over the water (no further beyond that line than the UAV is
now: ``critics.no_further_out``, the MPC's bank rule) and out of every perceived shadow
(clearance ≥ 0), the best by the keys above is flown, unless a command over the land keeps
``land_gain_m`` more clearance and survives as long. The perceived shadows are cut to the water, so the most clearance
always lies over the land; without the water first the escape would lead the UAV off the water in
a narrow channel, and with the water strictly first (the land as a shadow) a cloud shadow that
crosses the whole channel could not be passed.

The UAV thus slows in front of a shadow that blocks the way, turns back from one that comes at it,
and outruns one that overtakes it; the MPC takes over as soon as it has a feasible candidate. The
slowest command is a crawl, not a stop: a velocity through zero turns its heading at once, and each
stop costs the smoothness S (the heading rate of the velocity) up to 100, which is why a stop is
flown only where the survival map says it lasts longer than every other command. The measurements
behind each rule are in docs/history/results-2026-12.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glintguard_common.river import River
from glintguard_common.state import FlightEnvelope, UAVState
from glintguard_common.superellipsoid import ObstacleArrays, gamma
from ifds_planner.critics import no_further_out
from ifds_planner.plan import AT_REST_M2_S2, predicted_step
from ifds_planner.viability import SurvivalMap


@dataclass(frozen=True)
class EscapeConfig:
    headings: int = 16
    speeds: tuple[float, ...] = (0.15, 0.5, 1.0, 1.25)  # × V0, capped at the envelope's top speed
    horizon_s: float = 5.0  # a stop from V0 takes V0/a_max (2.5 s on the calibrated copter)
    clearance_step_m: float = 1.0  # clearances within the same step of this size are equal
    keep_bonus_m: float = 2.0  # progress credited to the last cycle's command
    land_gain_m: float = 2.0  # with the bank: the land only for this much more clearance than the water

    def __post_init__(self) -> None:
        if self.headings < 1 or not self.speeds or min(self.speeds) <= 0 or self.horizon_s <= 0:
            raise ValueError("the escape needs headings >= 1, positive speeds and a positive horizon")
        if self.clearance_step_m <= 0 or self.keep_bonus_m < 0 or self.land_gain_m < 0:
            raise ValueError("clearance_step_m must be positive, keep_bonus_m and land_gain_m >= 0")


def clearance(paths: np.ndarray, obs: ObstacleArrays, t: np.ndarray) -> np.ndarray:
    """(C, M, 3) paths at times t (M,) → (C, M) the horizontal clearance [m] of each step to the
    nearest perceived shadow (λ = 1), each obstacle's counted up to its safety margin, the thickness
    of its expanded shell (negative: inside). A point with Γ = Σ|q/a|^{2e} lies on the section scaled
    by r = Γ^{1/2e}; its clearance is taken as (r − 1)·a_min: exact for a circle."""
    if len(obs) == 0:
        return np.full(paths.shape[:2], np.inf)
    centers, expanded = obs.at(t)
    axes = expanded / obs.expansion
    g = gamma(paths, obs, center=centers, axes=axes)  # (C, M, K)
    e = np.max(obs.exponents[:, :2], axis=1)
    d = (g ** (1.0 / (2.0 * e)) - 1.0) * np.min(axes[..., :2], axis=-1)
    margin = np.min(expanded[..., :2] - axes[..., :2], axis=-1)  # (M, K)
    return np.min(np.minimum(d, margin), axis=2)


class Escape:
    def __init__(self, envelope: FlightEnvelope, config: EscapeConfig | None = None,
                 bank: tuple[River, float] | None = None) -> None:
        """``bank``: (the river, the margin [m] inside its banks): the water first (module doc)."""
        self.envelope = envelope
        self.config = config or EscapeConfig()
        self.bank = bank
        c = self.config
        psi = 2.0 * np.pi * np.arange(c.headings) / c.headings
        speeds = sorted({min(s * envelope.cruise_speed, envelope.max_speed) for s in c.speeds})
        self._commands = np.array([(np.cos(p) * s, np.sin(p) * s) for s in speeds for p in psi])  # (C, 2)
        self._crawl = speeds[0]
        self._last: int | None = None

    def reset(self) -> None:
        self._last = None

    def rollout(self, state: UAVState, desired: np.ndarray, stop: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities (C, M+1, 3) of the vehicle model under each constant command (C, 3).
        A reversal turns at the crawl speed, or where ``stop`` (C,) brakes to rest and leaves there in
        the command's direction (the model's vehicle at rest takes any heading)."""
        env = self.envelope
        m = int(round(self.config.horizon_s / env.dt))
        pos = np.empty((len(desired), m + 1, 3))
        vel = np.empty_like(pos)
        pos[:, 0], vel[:, 0] = state.position, state.velocity
        stop = np.zeros(len(desired), dtype=bool) if stop is None else stop
        crawl = desired.copy()  # the same directions at the slowest speed
        crawl[:, :2] *= self._crawl / np.maximum(np.linalg.norm(desired[:, :2], axis=1), 1e-9)[:, None]
        for i in range(m):
            # a command more than 90° off the velocity is a reversal: brake to the crawl and turn there,
            # as a multicopter does, not in a wide turn at speed (ω_max needs 6 s for 180°)
            behind = np.sum(vel[:, i, :2] * desired[:, :2], axis=1) < 0.0
            moving = np.sum(vel[:, i, :2] ** 2, axis=1) > AT_REST_M2_S2
            brake = np.column_stack((vel[:, i, :2] * 1e-6, np.zeros(len(desired))))  # along the velocity, to rest
            command = np.where((behind & stop & moving)[:, None], brake,
                               np.where((behind & ~stop)[:, None], crawl, desired))
            vel[:, i + 1] = predicted_step(vel[:, i], command, pos[:, i], env)
            pos[:, i + 1] = pos[:, i] + vel[:, i + 1] * env.dt
        return pos, vel

    def _over_water(self, pos: np.ndarray) -> np.ndarray:
        """(C,) whether each rollout (C, M+1, 3) gets no further beyond the bank line than its start
        (all True without ``bank``)."""
        if self.bank is None:
            return np.ones(len(pos), dtype=bool)
        river, margin = self.bank
        proj = river.project(pos[:, :, :2].reshape(-1, 2))
        return no_further_out((np.abs(proj.lateral) - proj.half_width + margin).reshape(pos.shape[:2]))

    def survival(self, steps: np.ndarray, pos: np.ndarray, vel: np.ndarray, survival: SurvivalMap | None) -> np.ndarray:
        """(C,) how long [s] each command keeps out, in the survival map's steps: the time its rollout
        first enters a perceived shadow (``steps``: its clearances, C × M), else the map's survival
        after braking from its end (``pos``, ``vel``: C × (M+1) × 3); all equal (0) without a map."""
        if survival is None:
            return np.zeros(len(steps))
        dt = self.envelope.dt
        inside = steps < 0.0
        entry = np.where(inside.any(axis=1), (np.argmax(inside, axis=1) + 1) * dt, np.inf)
        out = np.minimum(entry, survival.after_braking(pos[:, -1], vel[:, -1], steps.shape[1] * dt,
                                                       self.envelope.max_acceleration))
        return np.floor(out / survival.step_s + 1e-9)

    def plan(self, state: UAVState, obs: ObstacleArrays, reference: np.ndarray,
             survival: SurvivalMap | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The escape's first velocity and its predicted path (M+1, 3). ``reference`` is the reference
        flow's velocity at the UAV: progress is measured along it, and its vertical part (the altitude
        hold or DFAA's command) is kept. With a ``survival`` map, the longest survival comes first."""
        desired = np.column_stack((self._commands, np.full(len(self._commands), reference[2])))
        desired = np.vstack((desired, desired))  # each command turning at the crawl, then by a stop
        stop = np.repeat([False, True], len(self._commands))
        pos, vel = self.rollout(state, desired, stop)
        steps = clearance(pos[:, 1:], obs, self.envelope.dt * np.arange(1, pos.shape[1]))
        least = np.min(steps, axis=1)
        safe = np.floor(least / self.config.clearance_step_m)
        depth = np.mean(np.minimum(steps, 0.0), axis=1)  # 0 for a path that stays out
        ahead = reference[:2] / max(float(np.linalg.norm(reference[:2])), 1e-9)
        progress = (pos[:, -1, :2] - state.position[:2]) @ ahead
        if self._last is not None:
            progress[self._last] += self.config.keep_bonus_m
        lasting = self.survival(steps, pos, vel, survival)
        order = np.lexsort((-progress, -depth, -safe, stop, -lasting))
        water = order[(self._over_water(pos) & (least >= 0.0))[order]]
        best = int(order[0])
        if (len(water) and lasting[water[0]] >= lasting[best]
                and safe[best] < safe[water[0]] + self.config.land_gain_m / self.config.clearance_step_m):
            best = int(water[0])
        self._last = best
        return vel[best, 1], pos[best]
