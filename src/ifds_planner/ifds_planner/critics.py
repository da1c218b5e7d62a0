"""Cost terms of the receding-horizon optimisation (eq. 3-12 … 3-16), one class each.

Every critic has ``score(rollout) -> (C,)``, with C the number of candidates;
``np.inf`` marks a violated hard constraint. J = Σ weight · score.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glintguard_common.state import wrap_angle


@dataclass(frozen=True)
class Rollout:
    """Predicted motion of C candidates over N steps."""

    positions: np.ndarray  # (C, N+1, 3), index 0 = now
    velocities: np.ndarray  # (C, N+1, 3)
    reference: np.ndarray  # (C, N, 3) reference field u_i along the rollout
    heading: np.ndarray  # (C, N+1) ψ
    path_angle: np.ndarray  # (C, N+1) θ
    gammas: np.ndarray  # (C, N, K) Γ_w(P_i), i = 1 … N, predicted obstacles
    gamma_now: np.ndarray  # (K,) Γ_w(P_0)
    floor_end: np.ndarray  # (K,) the least Γ_w(P_N) allowed (ObstacleCritic.end_floor)
    lookahead_gammas: np.ndarray  # (C, L, K) Γ beyond the horizon along the terminal velocity
    progress: np.ndarray  # (C,) arc length gained along the river [m]
    terminal_lateral: np.ndarray  # (C,) |lateral offset| / half-width at P_N
    switches: np.ndarray  # (C,) parameters (sides, ρ, σ, speed) changed since the last cycle
    outside: np.ndarray  # (C, N+1) |lateral offset| − half-width [m]: > 0 beyond the bank, index 0 = now


@dataclass(frozen=True)
class TrackingCritic:
    """T_k = Σ (1 − cos∠(u_i, u'_i)) (eq. 3-13): reference vs. predicted velocity."""

    def score(self, r: Rollout) -> np.ndarray:
        return self.score_arrays(r.velocities[:, 1:], r.reference)

    @staticmethod
    def score_arrays(v: np.ndarray, reference: np.ndarray) -> np.ndarray:
        dot = np.sum(v * reference, axis=-1)
        norm = np.linalg.norm(v, axis=-1) * np.linalg.norm(reference, axis=-1)
        return np.sum(1.0 - dot / np.maximum(norm, 1e-9), axis=-1)


@dataclass(frozen=True)
class ObstacleCritic:
    """A_k = Σ_w Σ_i φ(Γ_w(P_i)) (eq. 3-14/3-15), Γ ≤ 1 infeasible.

    φ = 1/(Γ−1) − 1/(γ_safe−1) inside the safety shell 1 < Γ ≤ γ_safe, 0 beyond:
    the paper's 1/(Γ−1) shifted so that φ is continuous at γ_safe.
    A UAV already inside an (expanded) obstacle, Γ_w(P_0) ≤ 1, cannot satisfy
    Γ > 1 at once; for that obstacle the constraint becomes "no deeper than
    now", Γ_w(P_i) ≥ Γ_w(P_0), so that the way out stays feasible, and the
    window's end must lie ``exit_gain_m`` further out (``end_floor``): "no
    deeper" alone is measured against each cycle's new estimate of the
    obstacle, and a perceived shadow whose extent changes from frame to frame
    lets the floor sink a little each cycle, so that the UAV could ride inside
    a shadow's margin, and on into the shadow, with a feasible plan.
    """

    gamma_safe: float = 1.2
    exit_gain_m: float = 0.0

    def end_floor(self, gamma_now: np.ndarray, axes: np.ndarray, exponents: np.ndarray) -> np.ndarray:
        """(K,) the least Γ_w(P_N) allowed, for Γ_w(P_0) (K,) and the expanded semi-axes and exponents
        (K, 3) now (``exit_floor``, obstacle by obstacle)."""
        return np.array([exit_floor(g, float(np.min(a[:2])), float(np.max(e[:2])), self.exit_gain_m)
                         for g, a, e in zip(gamma_now, axes, exponents, strict=True)])

    def shell_penalty(self, g: np.ndarray) -> np.ndarray:
        """φ(Γ) elementwise for Γ > 1 (0 for Γ ≤ 1: the constraint handles those)."""
        shell = (g > 1.0) & (g <= self.gamma_safe)
        return np.where(shell, 1.0 / np.maximum(g - 1.0, 1e-9) - 1.0 / (self.gamma_safe - 1.0), 0.0)

    def score(self, r: Rollout) -> np.ndarray:
        return self.score_gammas(r.gammas, r.gamma_now, r.floor_end)

    def score_gammas(self, g: np.ndarray, gamma_now: np.ndarray, floor_end: np.ndarray) -> np.ndarray:
        """The score of Γ (C, N, K) along each rollout, given Γ (K,) at its start and the least Γ (K,)
        allowed at its end."""
        if g.shape[-1] == 0:
            return np.zeros(g.shape[0])
        cost = self.shell_penalty(g).sum(axis=(1, 2))
        floor = np.minimum(gamma_now, 1.0)
        bad = np.any(np.where(floor < 1.0, g < floor, g <= 1.0), axis=(1, 2))
        bad |= np.any(np.where(floor_end < 1.0, g[:, -1] < floor_end, g[:, -1] <= 1.0), axis=1)
        return np.where(bad, np.inf, cost)


def exit_floor(gamma_now: float, min_axis: float, exponent: float, gain_m: float) -> float:
    """The least Γ allowed at the window's end for an obstacle with Γ = ``gamma_now`` at its start: 1
    (outside) from outside; from inside, the point ``gain_m`` further out, Γ = (Γ_now^{1/2e} + gain/a)^{2e}
    with a the least horizontal semi-axis and e the exponent (exact for a circle, as escape.clearance),
    at most 1; with no gain, Γ_now itself ("no deeper"). A scalar function: the compiled kernel calls it too."""
    if gamma_now >= 1.0:
        return 1.0
    if gain_m <= 0.0:
        return gamma_now
    r = gamma_now ** (0.5 / exponent) + gain_m / min_axis
    return min(r ** (2.0 * exponent), 1.0)


@dataclass(frozen=True)
class SmoothnessCritic:
    """S_k = Σ μ1|ψ_{i+1} − ψ_i| + μ2|θ_{i+1} − θ_i| (eq. 3-16), or with ``squared`` the
    discrete form of the evaluation metric, Σ (μ1 Δψ² + μ2 Δθ²)/ΔT ≈ ∫ μ1ψ̇² + μ2θ̇² dt.

    The sum of |Δψ| is the total heading change, the same for a sharp and a
    gentle turn through the same angle; the squared form prefers the gentle one.
    """

    mu_heading: float = 1.0
    mu_path_angle: float = 1.0
    squared: bool = True
    dt: float = 0.1

    def score(self, r: Rollout) -> np.ndarray:
        return self.score_arrays(r.heading, r.path_angle)

    def score_arrays(self, heading: np.ndarray, path_angle: np.ndarray) -> np.ndarray:
        dpsi = wrap_angle(np.diff(heading, axis=1))
        dth = np.diff(path_angle, axis=1)
        if self.squared:
            return np.sum(self.mu_heading * dpsi**2 + self.mu_path_angle * dth**2, axis=1) / self.dt
        return np.sum(self.mu_heading * np.abs(dpsi) + self.mu_path_angle * np.abs(dth), axis=1)


@dataclass(frozen=True)
class EnvelopeCritic:
    """Hard limits of eq. 3-6: turn rate, flight-path angle, altitude (0 or ∞).

    A rollout that starts outside the altitude band (a descent that undershot
    h_min by centimetres) is feasible as long as it gets no further out: the
    band is widened to the start altitude, so the planner can recover.
    """

    max_heading_step: float  # ω_max·ΔT
    min_path_angle: float
    max_path_angle: float
    min_altitude: float
    max_altitude: float

    def score(self, r: Rollout) -> np.ndarray:
        tol = 1e-9
        dpsi = np.abs(wrap_angle(np.diff(r.heading, axis=1)))
        th = r.path_angle[:, 1:]
        z = r.positions[:, 1:, 2]
        z0 = r.positions[:, :1, 2]
        low, high = np.minimum(self.min_altitude, z0) - tol, np.maximum(self.max_altitude, z0) + tol
        bad = (np.any(dpsi > self.max_heading_step + tol, axis=1)
               | np.any((th < self.min_path_angle - tol) | (th > self.max_path_angle + tol), axis=1)
               | np.any((z < low) | (z > high), axis=1))
        return np.where(bad, np.inf, 0.0)


def no_further_out(excess: np.ndarray) -> np.ndarray:
    """(C,) whether each path's excess (C, M+1) [m beyond a limit, ≤ 0 within it] stays within the
    limit or, from a start beyond it, gets no further out: the bank rule of BankCritic and the escape."""
    return np.all(excess[:, 1:] <= np.maximum(excess[:, :1], 0.0) + 1e-9, axis=1)


@dataclass(frozen=True)
class BankCritic:
    """The river's banks as a hard limit (0 or ∞), part of the safe set X_safe of Assumption 4: a
    survey over land images no water, and the perceived shadows are cut to the water, so that beyond
    the bank nothing tells the planner where a shadow lies. Every predicted point stays ``margin`` [m]
    inside the bank; as with the altitude band, a rollout that starts further out is feasible as long
    as it gets no further out, so the planner can come back."""

    margin: float = 0.0

    def score(self, r: Rollout) -> np.ndarray:
        return np.where(no_further_out(r.outside + self.margin), 0.0, np.inf)


@dataclass(frozen=True)
class TerminalCritic:
    """Terminal term (Assumption 4): progress shortfall, end-of-window lateral offset,
    obstacles met just beyond the window, and a hysteresis cost per parameter
    changed since the last cycle (no chattering between near-equal candidates)."""

    nominal_progress: float  # N·V0·ΔT [m]
    w_progress: float = 1.0
    w_lateral: float = 0.5
    w_lookahead: float = 2.0
    w_switch: float = 0.5

    def score(self, r: Rollout) -> np.ndarray:
        shortfall = np.clip(1.0 - r.progress / self.nominal_progress, 0.0, None)
        look = r.lookahead_gammas
        blocked = np.sum(look <= 1.0, axis=(1, 2)) if look.shape[-1] else 0.0
        return (self.w_progress * shortfall + self.w_lateral * r.terminal_lateral**2
                + self.w_lookahead * blocked + self.w_switch * r.switches)
