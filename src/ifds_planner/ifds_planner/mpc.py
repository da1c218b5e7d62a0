"""IFDS + receding-horizon optimisation (paper §3.4, eq. 3-11 … 3-16).

Each cycle, for the K (≤ ``max_obstacles``) nearest obstacles in range, C candidate IFDS parameter
sets (ρ_k, σ_k, θ_k per obstacle, and a speed scale) are rolled out N steps of ΔT
through the modulated field and a vehicle model with the envelope's limits,
against the obstacles' predicted motion. The critics score each rollout, the
obstacle critic against every obstacle in range (those beyond the K too);
infeasible ones cost ∞; the first step of the cheapest becomes the setpoint.
By default the rollout and the critics run compiled (``ifds_planner.kernel``,
numba); ``rollout`` and ``score`` below are the numpy reference it is tested
against (within 1e-9), every candidate × obstacle at once, the only Python
loop over the N horizon steps.

Candidates: the grid ρ ∈ ρ₀·rho_scales × σ ∈ sigma_values × speed_scales ×
both passing sides (θ ∈ {0, π}) of the ``enumerated_sides`` nearest
obstacles; the other obstacles keep their base side: the side chosen in an
earlier cycle once the UAV came close (Γ < latch_gamma), else the natural
side, away from the obstacle's centre as seen now.

Viability (``ifds_planner.viability``, ``viability_horizon_s``): the window of N·ΔT = 2 s cannot
see a pocket close, so each cycle a survival map over the perceived shadows and the water, 15 s
ahead, says from where the UAV can still stay out; a candidate whose vehicle, braking to a stop from
its window's end, can no longer stay out to the map's horizon is infeasible. The map is passed on
to the escape, which ranks its commands by it.

Fallback when every candidate is infeasible: the escape manoeuvre (``ifds_planner.escape``):
constant commands in every direction and from a crawl to the top speed, rolled out for 5 s, the one
that keeps the most clearance from the predicted shadows and then makes the most progress. It is
what lets the UAV turn back from, or outrun, a cloud shadow that closes the channel. With ``escape``
off, the older fallback: ``fallback_speed_scale`` · V0 (absolute: scaling the current speed would
halve it at every fallback cycle and stop a lagging real vehicle in front of the shadow) along the
best-clearance heading, the first-step direction of the candidate with the largest min Γ over the
window, re-chosen every cycle. The reactive IFDS-only baseline keeps that older fallback: the escape is a
receding-horizon search of its own. The measurements behind these choices are in
docs/history/results-2026-12.md.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, replace

import numpy as np

from glintguard_common.state import FlightEnvelope, Setpoint, UAVState, heading_and_path_angle, wrap_angle
from glintguard_common.superellipsoid import ObstacleArrays, gamma
from ifds_planner.compiled import CompiledCycle, Evaluation
from ifds_planner.critics import (
    BankCritic,
    EnvelopeCritic,
    ObstacleCritic,
    Rollout,
    SmoothnessCritic,
    TerminalCritic,
    TrackingCritic,
)
from ifds_planner.escape import Escape
from ifds_planner.ifds import modulate
from ifds_planner.plan import Candidates, PlannerStatus, PlanResult, predicted_step
from ifds_planner.reference import Altitude, CenterlineField
from ifds_planner.viability import Viability, ViabilityConfig


@dataclass(frozen=True)
class MPCConfig:
    horizon: int = 20  # N (Table 1)
    gamma_safe: float = 1.2  # γ_safe (Table 1)
    exit_speed_m_s: float = 1.0  # from inside an obstacle's margin, out at least this fast (ObstacleCritic)
    rho: float = 1.5  # ρ₀ (Table 1)
    sigma: float = 1.0  # σ₀
    rho_scales: tuple[float, ...] = (0.5, 1.0, 2.0)
    sigma_values: tuple[float, ...] = (1.0, 2.0)  # tuned: docs/baselines.md
    speed_scales: tuple[float, ...] = (1.0, 0.6)
    enumerated_sides: int = 2
    max_obstacles: int = 8
    influence_range_m: float = 60.0  # ≥ horizon reach (N·v_max·ΔT) + look-ahead
    w_tracking: float = 0.2  # λ1
    w_obstacle: float = 0.2  # λ2
    w_smooth: float = 0.6  # λ3
    mu_heading: float = 1.0  # μ1
    mu_path_angle: float = 1.0  # μ2
    squared_smoothness: bool = True  # S as Σ Δψ²/ΔT (the evaluation metric) instead of Σ |Δψ|
    w_terminal: float = 1.0
    w_progress: float = 1.0  # terminal: progress shortfall
    w_lateral: float = 0.5  # terminal: (end lateral offset / half-width)²
    w_lookahead: float = 2.0  # terminal: per look-ahead point inside an obstacle
    w_switch: float = 2.0  # terminal: per parameter changed since the last cycle (tuned)
    lookahead_m: tuple[float, ...] = (10.0, 20.0, 30.0)
    fallback_speed_scale: float = 0.5  # the heading fallback's speed (escape off)
    escape: bool = True  # the fallback is the escape manoeuvre (see module doc); False: the heading fallback
    viability_horizon_s: float = 15.0  # a plan must leave a way to stay out this long (viability.py; 0: off)
    latch_gamma: float = 4.0  # an obstacle's passing side is remembered once Γ < this
    bank_constraint: bool = True  # the planned path stays over the water (critics.BankCritic; False: land allowed)
    bank_margin_m: float = 0.0  # … this far inside the banks
    compiled: bool = True  # the numba cycle (ifds_planner.kernel); False: the numpy reference below

    def __post_init__(self) -> None:
        if not 1 <= self.horizon <= 200:
            raise ValueError("horizon must be in [1, 200]")
        if self.gamma_safe <= 1.0:
            raise ValueError("gamma_safe must exceed 1")
        weights = (self.w_tracking, self.w_obstacle, self.w_smooth)
        if min(weights) < 0 or abs(sum(weights) - 1.0) > 1e-6:
            raise ValueError("λ1, λ2, λ3 must be non-negative and sum to 1 (eq. 3-12)")
        grids = (self.rho_scales, self.sigma_values, self.speed_scales)
        if self.rho <= 0 or self.sigma <= 0 or not all(g and min(g) > 0 for g in grids):
            raise ValueError("ρ, σ and their candidate grids must be positive and non-empty")
        if not 0 < self.fallback_speed_scale <= 1 or self.max_obstacles < 1 or self.enumerated_sides < 0:
            raise ValueError("invalid fallback_speed_scale, max_obstacles or enumerated_sides")
        if self.exit_speed_m_s < 0 or self.viability_horizon_s < 0:
            raise ValueError("exit_speed_m_s and viability_horizon_s must be >= 0")


TIE = 1e-9  # relative: costs (or clearances) this close are equal (IfdsMpcPlanner.choose)


def obstacle_on_left(position: np.ndarray, heading: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """True where an obstacle's centre lies left of the line of travel (seen from above)."""
    d = centers[:, :2] - position[:2]
    return heading[0] * d[:, 1] - heading[1] * d[:, 0] > 0


def natural_sides(position: np.ndarray, heading: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """θ ∈ {0, π} per obstacle that passes it on the side away from its centre.

    Flying into an obstacle (nᵀu < 0), θ = 0 deflects along −t₁, to the right of
    the direction of travel: the natural side for an obstacle on the left.
    """
    return np.where(obstacle_on_left(position, heading, centers), 0.0, np.pi)


class IfdsMpcPlanner:
    name = "ifds_mpc"

    def __init__(self, field: CenterlineField, envelope: FlightEnvelope, config: MPCConfig | None = None,
                 optimise: bool = True) -> None:
        self.field = field
        self.envelope = envelope
        self.config = config or MPCConfig()
        self.optimise = optimise
        c = self.config
        # also scores the obstacles beyond the K (_checked)
        self.obstacle_critic = ObstacleCritic(c.gamma_safe, c.exit_speed_m_s * c.horizon * envelope.dt)
        self.terminal_critic = TerminalCritic(c.horizon * envelope.cruise_speed * envelope.dt, c.w_progress,
                                              c.w_lateral, c.w_lookahead, c.w_switch)
        self.critics = [
            (c.w_tracking, TrackingCritic()),
            (c.w_obstacle, self.obstacle_critic),
            (c.w_smooth, SmoothnessCritic(c.mu_heading, c.mu_path_angle, c.squared_smoothness, envelope.dt)),
            (1.0, EnvelopeCritic(envelope.max_turn_rate * envelope.dt, envelope.min_flight_path_angle,
                                 envelope.max_flight_path_angle, envelope.min_altitude, envelope.max_altitude)),
            (c.w_terminal, self.terminal_critic),
        ]
        if c.bank_constraint:
            self.critics.append((1.0, BankCritic(c.bank_margin_m)))
        # (ρ, σ, speed scale) grid, ρ slowest; the same for every cycle
        self._grid = np.array(list(itertools.product([c.rho * r for r in c.rho_scales], c.sigma_values,
                                                     c.speed_scales)))
        self._kernel = CompiledCycle(self) if c.compiled else None
        self._escape = Escape(envelope, bank=(field.river, c.bank_margin_m) if c.bank_constraint else None)
        grid = ViabilityConfig(horizon_s=max(c.viability_horizon_s, self._escape.config.horizon_s))
        self._viability = (Viability(field.river if c.bank_constraint else None, envelope.max_speed, grid)
                           if c.viability_horizon_s > 0 else None)
        self._grids: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._sides: dict[int, float] = {}
        self._last: np.ndarray | None = None

    def reset(self) -> None:
        self._sides.clear()
        self._last = None
        self._escape.reset()

    # -- candidates -----------------------------------------------------------------
    def _ranked(self, position: np.ndarray, obs: ObstacleArrays) -> ObstacleArrays:
        """The obstacles within the influence range, nearest (expanded) surface first."""
        if len(obs) == 0:
            return obs
        reach = np.linalg.norm(obs.center[:, :2] - position[:2], axis=1) - np.max(
            obs.semi_axes[:, :2] * obs.expansion[:, :2], axis=1)
        order = np.argsort(reach)
        return obs.subset(order[reach[order] < self.config.influence_range_m])

    def _in_range(self, position: np.ndarray, obs: ObstacleArrays) -> ObstacleArrays:
        """The ``max_obstacles`` nearest in range: the ones the candidates' fields are modulated by."""
        return self._ranked(position, obs).subset(slice(0, self.config.max_obstacles))

    def _checked(self, state: UAVState, evaluation: Evaluation, others: ObstacleArrays) -> Evaluation:
        """The candidates also scored against the obstacles in range beyond the ``max_obstacles`` the
        fields avoid (ObstacleCritic: a rollout into one is infeasible): the cap bounds the work of the
        modulation, not what the chosen path may cross, and a river bank's row of small tree shadows
        fills it."""
        if len(others) == 0:
            return evaluation
        t = self.envelope.dt * np.arange(evaluation.positions.shape[1])
        centers, axes = others.at(t)
        g = gamma(evaluation.positions[:, 1:], others, center=centers[1:], axes=axes[1:])
        g_now = gamma(state.position, others, center=centers[0], axes=axes[0])
        extra = self.obstacle_critic.score_gammas(g, g_now, self.obstacle_critic.end_floor(g_now, axes[0],
                                                                                             others.exponents))
        return replace(evaluation, cost=evaluation.cost + self.config.w_obstacle * extra,
                       min_gamma=np.minimum(evaluation.min_gamma, g.min(axis=(1, 2))))

    def candidates(self, state: UAVState, obs: ObstacleArrays) -> Candidates:
        """The grid of (ρ, σ, speed scale) times the enumerated sides, the others' sides as last latched or
        natural; a switch is a side other than the base one, or a ρ, σ or slower speed other than the last
        cycle's."""
        k = len(obs)
        base = natural_sides(state.position, self._heading_vector(state), obs.center)
        for j, oid in enumerate(obs.ids):
            base[j] = self._sides.get(int(oid), base[j])
        g, flips = self._grid_and_flips(k)
        theta = np.tile(base, (len(g), 1))
        theta[:, : flips.shape[1]] = np.mod(theta[:, : flips.shape[1]] + flips, 2 * np.pi)
        switches = np.sum(theta != base, axis=1)
        if self._last is not None:  # a slower speed scale is a switch, a return to a faster one is not
            changed = g != self._last
            changed[:, 2] = g[:, 2] < self._last[2]
            switches = switches + np.sum(changed, axis=1)
        return Candidates(np.repeat(g[:, :1], k, axis=1), np.repeat(g[:, 1:2], k, axis=1), theta, g[:, 2],
                          switches, g)

    def _grid_and_flips(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """(ρ, σ, speed scale) per candidate (C, 3), and the side flips (C, min(enumerated_sides, k)) added
        to the base sides; the same for every cycle with k obstacles, so kept."""
        if k not in self._grids:
            c = self.config
            if not self.optimise:
                grid, flips = np.array([[c.rho, c.sigma, 1.0]]), np.zeros((1, 0))
            else:
                grid = self._grid if k else self._grid[: len(c.speed_scales)]  # ρ, σ moot without obstacles
                flips = np.array(list(itertools.product((0.0, np.pi), repeat=min(c.enumerated_sides, k))))
                flips = flips.reshape(len(flips), -1)
            self._grids[k] = (np.repeat(grid, len(flips), axis=0), np.tile(flips, (len(grid), 1)))
        return self._grids[k]

    def _heading_vector(self, state: UAVState) -> np.ndarray:
        v = state.velocity
        if np.hypot(v[0], v[1]) > 0.5:
            return v
        return self.field(state.position[None])[0]

    # -- rollout --------------------------------------------------------------------
    @property
    def window_half_length(self) -> float:
        """The river window the rollout projects on: ± the farthest the horizon can fly, and 30 m."""
        return float(self.config.horizon * self.envelope.max_speed * self.envelope.dt + 30.0)

    def rollout(self, state: UAVState, obs: ObstacleArrays, params: Candidates,
                altitude: Altitude) -> Rollout:
        env, n = self.envelope, self.config.horizon
        dt = env.dt
        speed = env.cruise_speed * params.speed
        n_cand = len(speed)
        centers, axes = obs.at(dt * np.arange(n + 1))  # (N+1, K, 3)
        s0 = float(self.field.river.project(state.position).s)
        river = self.field.river.window(s0, self.window_half_length)
        pos = np.empty((n_cand, n + 1, 3))
        vel = np.empty((n_cand, n + 1, 3))
        ref = np.empty((n_cand, n, 3))
        outside = np.empty((n_cand, n + 1))
        pos[:, 0] = state.position
        vel[:, 0] = state.velocity
        p, v = pos[:, 0].copy(), vel[:, 0].copy()
        proj = river.project(p)
        outside[:, 0] = np.abs(proj.lateral) - proj.half_width
        for i in range(n):
            u = self.field(p, altitude=altitude, projection=proj) * params.speed[:, None]
            ubar, _ = modulate(p, u, obs, centers[i], axes[i], params.rho, params.sigma,
                               params.theta, speed)
            v = predicted_step(v, ubar, p, env)  # the modulation deflects vertically too: kept in the band
            p = p + v * dt
            proj = river.project(p, near=proj.segment)
            ref[:, i], pos[:, i + 1], vel[:, i + 1] = u, p, v
            outside[:, i + 1] = np.abs(proj.lateral) - proj.half_width
        heading, path_angle = heading_and_path_angle(vel)
        gam = gamma(pos[:, 1:], obs, center=centers[1:], axes=axes[1:])
        # beyond the window: straight on along the terminal velocity
        look_d = np.array(self.config.lookahead_m)
        vhat = v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)
        look_pts = p[:, None] + look_d[None, :, None] * vhat[:, None]
        look_c, look_a = obs.at(n * dt + look_d / env.cruise_speed)
        look_g = gamma(look_pts, obs, center=look_c, axes=look_a)
        g_now = gamma(state.position, obs, center=centers[0], axes=axes[0])
        floor_end = self.obstacle_critic.end_floor(g_now, axes[0], obs.exponents)
        return Rollout(pos, vel, ref, heading, path_angle, gam, g_now, floor_end, look_g, proj.s - s0,
                       np.abs(proj.lateral) / proj.half_width, params.switches, outside)

    def score(self, rollout: Rollout) -> np.ndarray:
        total = np.zeros(rollout.positions.shape[0])
        for weight, critic in self.critics:
            total = total + weight * critic.score(rollout)
        return total

    def evaluate(self, state: UAVState, obs: ObstacleArrays, params: Candidates,
                 altitude: Altitude) -> Evaluation:
        """Every candidate rolled out and scored: by the compiled kernel where it applies (a
        CenterlineField, a river window the kernel searches whole), else by the numpy reference."""
        if self._kernel is not None:
            evaluation = self._kernel.evaluate(state, obs, params, altitude)
            if evaluation is not None:
                return evaluation
        roll = self.rollout(state, obs, params, altitude)
        low = roll.gammas.min(axis=(1, 2)) if len(obs) else None
        return Evaluation.of(self.score(roll), low, len(obs), roll.gamma_now, roll.positions, roll.velocities)

    @staticmethod
    def choose(evaluation: Evaluation) -> tuple[int, bool]:
        """The cheapest feasible candidate, or without one the best-clearance candidate (max min Γ);
        whether it is feasible. Values within TIE (relative) of the best are a tie, won by the first in
        grid order: equal candidates (an obstacle's side that changes nothing) are not picked by rounding."""
        cost = evaluation.cost
        if np.any(np.isfinite(cost)):
            low = float(np.min(cost))
            return int(np.argmax(cost <= low + TIE * max(1.0, abs(low)))), True
        high = float(np.max(evaluation.min_gamma))
        return int(np.argmax(evaluation.min_gamma >= high - TIE * max(1.0, abs(high)))), False

    # -- one cycle ------------------------------------------------------------------
    def plan(self, state: UAVState, obstacles: ObstacleArrays,
             altitude: Altitude = None) -> PlanResult:
        t0 = time.perf_counter()
        near = self._ranked(state.position, obstacles)
        k = self.config.max_obstacles
        obs, others = near.subset(slice(0, k)), near.subset(slice(k, None))

        params = self.candidates(state, obs)
        roll = self._checked(state, self.evaluate(state, obs, params, altitude), others)
        survival = None
        if self._viability is not None and len(obstacles):  # every obstacle: a far one may come within reach
            survival = self._viability.survival(state.position, obstacles)
            ends = survival.after_braking(roll.positions[:, -1], roll.velocities[:, -1],
                                          self.config.horizon * self.envelope.dt, self.envelope.max_acceleration)
            roll = replace(roll, cost=np.where(ends < survival.horizon_s - 1e-9, np.inf, roll.cost))
        cost = roll.cost
        best, feasible = self.choose(roll)
        scale = 1.0 if feasible else self.config.fallback_speed_scale
        if self.optimise:
            self._last = params.grid[best].copy()
        engaged = roll.gamma_now < self.config.latch_gamma
        for j, oid in enumerate(obs.ids):
            if engaged[j]:
                self._sides[int(oid)] = float(params.theta[best, j])
        env = self.envelope
        vel, path, best_cost = roll.velocities[best, 1], roll.positions[best], float(cost[best])
        if feasible:
            self._escape.reset()
        elif self.config.escape:
            vel, path = self._escape.plan(state, near, self.field(state.position[None], altitude=altitude)[0],
                                          survival)
        else:  # fallback_speed_scale·V0, not of the current speed: repeated fallbacks must not stop the UAV
            vel = vel / max(float(np.linalg.norm(vel)), 1e-9) * (scale * env.cruise_speed)
        yaw = float(np.arctan2(vel[1], vel[0]))
        turn = float(wrap_angle(yaw - np.arctan2(state.velocity[1], state.velocity[0]))) / env.dt
        setpoint = Setpoint(state.t + env.dt, state.position + vel * env.dt, vel, yaw,
                            yaw_rate=float(np.clip(turn, -env.max_turn_rate, env.max_turn_rate)))
        mode = "fallback" if not feasible else ("avoid" if len(obs) else "track")
        status = PlannerStatus(mode, feasible, not feasible, time.perf_counter() - t0, len(cost),
                               best_cost if feasible else float("inf"))
        return PlanResult(setpoint, status, path)
