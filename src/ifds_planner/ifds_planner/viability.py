"""How long the UAV can stay out of the perceived shadows: a viability kernel on a local grid.

The MPC's window (N·ΔT = 2 s) and the escape's rollouts (5 s) are too short to see a pocket close: a
cloud shadow drifting at 2 m/s onto the row of tree shadows along a bank closes the gap the UAV flies in
over ten seconds or more, and by the time no short plan stays out, no way out is left (the cornered
escape, docs/history/results-2026-12.md). This module looks further ahead, by dynamic programming over
a grid of the water around the UAV and time layers t_k = k·Δt, k = 0 … K (K·Δt = ``horizon_s``):

    S_K(x) = 0 where x is free at t_K, else −1;
    S_k(x) = −1 where x is occupied at t_k, else 1 + max over the disc of radius v·Δt of S_{k+1},

so that S_k(x) is the number of steps a vehicle at x at time t_k can keep out of every perceived shadow
(λ = 1, predicted along its motion model) and over the water, up to the horizon. The vehicle is taken
as holonomic at v = ``speed_fraction`` of its top speed: the grid knows no inertia, so the speed is kept
below the top one (a multicopter brakes from V0 in 2.5 s), and the planners' own rollouts carry the
vehicle model over their first seconds. On the calibrated copter (12 m/s) v·Δt is 4 m, two cells: the
lattice moves 8 m/s along its axes and 5.7 m/s diagonally (one cell each way a step). A cell counts
as occupied at t_k when its centre lies within half a diagonal of a shadow's section (the semi-axes
grown by it) at some time of the step into t_k, so that no path between free centres cuts through a
shadow's corner or jumps through a shadow that crosses it during the step.

Beyond the banks is occupied (the river is part of the safe set X_safe, Assumption 4: the perceived
shadows are cut to the water, and over the land nothing says where they are), unless the UAV is over
the land already, when the banks are left out so that the way back is not closed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from glintguard_common.river import River
from glintguard_common.superellipsoid import MIN_SEMI_AXIS_M, ObstacleArrays

TILE = 32  # cells per side of a cached tile of the water mask
TABLE = 256  # steps of a section's tabulated edge (_occupancy)


@dataclass(frozen=True)
class ViabilityConfig:
    horizon_s: float = 15.0  # K·Δt
    step_s: float = 0.5  # Δt
    cell_m: float = 2.0
    speed_fraction: float = 2.0 / 3.0  # of the top speed, for the holonomic grid (module doc)
    reach_m: float = 50.0  # how far from the UAV the planners look the map up (the escape's 5 s at top speed)

    def __post_init__(self) -> None:
        if min(self.horizon_s, self.step_s, self.cell_m, self.speed_fraction) <= 0 or self.reach_m < 0:
            raise ValueError("the viability grid needs a positive horizon, step, cell, speed and reach >= 0")
        if self.horizon_s < self.step_s:
            raise ValueError("horizon_s must be at least one step_s")


@njit(cache=True, nogil=True)
def _occupancy(x0, y0, cell, n, cone, times, center, semi_axes, growth, velocity, exponents, yaw, buffer):
    """(K+1, n, n) True where a cell's centre lies within ``buffer`` of an obstacle's section at any
    time of the step into t_k, [t_{k−1}, t_k], in each layer's square ``cone[k]`` cells either side of
    the centre. The sweep is sampled so that the section moves at most ``buffer`` between samples: a
    vehicle that steps from one free cell to the next cannot jump through a shadow that moves across
    its way during the step, if the shadow grown by the buffer is thicker than the step (4 m on the
    calibrated copter: every semi-axis above 0.6 m).

    The section |u|^2p + |w|^2q <= 1 is tested as w <= g(u) = (1 − u^2p)^(1/2q), g tabulated once per
    obstacle and read at the table's point below u (g falls with u: a cell is never missed, and the
    table's step of 1/``TABLE`` of a semi-axis errs on the occupied side)."""
    occ = np.zeros((times.shape[0], n, n), dtype=np.bool_)
    mid = n // 2
    edge = np.empty(TABLE + 1)
    step = times[1] - times[0] if times.shape[0] > 1 else 0.0
    for o in range(center.shape[0]):
        p2, q2 = 2.0 * exponents[o, 0], 2.0 * exponents[o, 1]
        for m in range(TABLE + 1):
            edge[m] = max(1.0 - (m / TABLE) ** p2, 0.0) ** (1.0 / q2)
        c, s = math.cos(yaw[o]), math.sin(yaw[o])
        motion = (math.hypot(velocity[o, 0], velocity[o, 1]) + abs(growth[o, 0]) + abs(growth[o, 1])) * step
        samples = max(1, int(math.ceil(motion / buffer)))
        for k in range(times.shape[0]):
            lo, hi = mid - cone[k], mid + cone[k]
            for sample in range(samples + 1 if k > 0 else 1):
                t = times[k] - step * sample / samples
                cx, cy = center[o, 0] + velocity[o, 0] * t, center[o, 1] + velocity[o, 1] * t
                a = max(semi_axes[o, 0] + growth[o, 0] * t, MIN_SEMI_AXIS_M) + buffer
                b = max(semi_axes[o, 1] + growth[o, 1] * t, MIN_SEMI_AXIS_M) + buffer
                r = math.hypot(a, b)
                i_lo, i_hi = max(int((cx - r - x0) / cell), lo), min(int((cx + r - x0) / cell) + 1, hi)
                j_lo, j_hi = max(int((cy - r - y0) / cell), lo), min(int((cy + r - y0) / cell) + 1, hi)
                for j in range(j_lo, j_hi + 1):
                    dy = y0 + j * cell - cy
                    for i in range(i_lo, i_hi + 1):
                        dx = x0 + i * cell - cx
                        u = abs(c * dx + s * dy) / a
                        w = abs(c * dy - s * dx) / b
                        if u <= 1.0 and w <= edge[int(u * TABLE)]:
                            occ[k, j, i] = True
    return occ


@njit(cache=True, nogil=True)
def _survival(occupied, offsets, cone):
    """The dynamic programme of the module doc: (K+1, n, n) steps survivable, −1 where occupied;
    outside each layer's ``cone`` (out of the UAV's reach at t_k) the steps left to the horizon."""
    n_layers, n = occupied.shape[0], occupied.shape[1]
    mid = n // 2
    last = n_layers - 1
    s = np.empty(occupied.shape, dtype=np.int16)
    for k in range(n_layers):
        s[k] = last - k
    for j in range(n):
        for i in range(n):
            s[last, j, i] = -1 if occupied[last, j, i] else 0
    for k in range(last - 1, -1, -1):
        for j in range(mid - cone[k], mid + cone[k] + 1):
            for i in range(mid - cone[k], mid + cone[k] + 1):
                if occupied[k, j, i]:
                    s[k, j, i] = -1
                    continue
                best = -1
                for m in range(offsets.shape[0]):
                    jj, ii = j + offsets[m, 0], i + offsets[m, 1]
                    if s[k + 1, jj, ii] > best:  # inside the grid: cone[k] + the disc <= cone[k + 1]
                        best = s[k + 1, jj, ii]
                s[k, j, i] = best + 1
    return s


class SurvivalMap:
    """S_k on a grid: ``seconds(points, t)`` is how long a vehicle at each point at time t (from now)
    can stay out, up to the horizon; points beyond the grid count as free to its end."""

    def __init__(self, steps: np.ndarray, origin: np.ndarray, cell_m: float, step_s: float) -> None:
        self.steps, self.origin, self.cell_m, self.step_s = steps, origin, cell_m, step_s

    @property
    def horizon_s(self) -> float:
        return (self.steps.shape[0] - 1) * self.step_s

    def seconds(self, points: np.ndarray, t: np.ndarray | float) -> np.ndarray:
        """(...) survival [s] from now of each (..., 2+) point at time(s) t (...), read at the layer at
        or after t, so that it never credits time not yet flown: below t where the point is occupied."""
        k = np.clip(np.ceil(np.asarray(t, dtype=float) / self.step_s - 1e-9).astype(int), 0, self.steps.shape[0] - 1)
        ij = np.floor((np.asarray(points)[..., :2] - self.origin) / self.cell_m + 0.5).astype(int)
        ny, nx = self.steps.shape[1:]
        inside = (ij[..., 0] >= 0) & (ij[..., 0] < nx) & (ij[..., 1] >= 0) & (ij[..., 1] < ny)
        k = np.broadcast_to(k, inside.shape)
        s = self.steps[k, np.clip(ij[..., 1], 0, ny - 1), np.clip(ij[..., 0], 0, nx - 1)]
        left = self.horizon_s - k * self.step_s
        return np.where(inside, s * self.step_s, left) + k * self.step_s

    def after_braking(self, points: np.ndarray, velocities: np.ndarray, t: float, deceleration: float,
                      samples: int = 4) -> np.ndarray:
        """(C,) survival [s] from now of C vehicles at ``points`` with horizontal ``velocities`` at time
        t that brake to a stop at ``deceleration`` and then move as the grid's vehicle: read at the
        stopping point, t + τ with τ = |v|/a, unless a shadow is met on the way (``samples`` points of
        the braking path). The grid turns at once; a real vehicle first stops, so a way out behind it
        counts only from where it can have stopped."""
        v = np.asarray(velocities)[:, :2]
        tau = np.linalg.norm(v, axis=1) / deceleration
        frac = np.linspace(0.0, 1.0, samples + 1)[:, None]  # of τ
        times = t + frac * tau  # (S+1, C)
        flown = tau * (frac - 0.5 * frac**2)  # v·s − a·s²/2 along v, per |v|, at s = frac·τ
        path = np.asarray(points)[None, :, :2] + v[None] * flown[..., None]
        values = self.seconds(path, times)
        met = np.where(values < times - 1e-9, values, np.inf).min(axis=0)
        return np.minimum(values[-1], met)


class Viability:
    """Builds the survival map each cycle around the UAV; the water mask is cached by tiles. Without a
    river (the MPC without its bank constraint) the land is free like the water."""

    def __init__(self, river: River | None, max_speed: float, config: ViabilityConfig | None = None) -> None:
        self.river = river
        self.config = c = config or ViabilityConfig()
        radius = c.speed_fraction * max_speed * c.step_s / c.cell_m
        n = int(math.floor(radius))
        self._offsets = np.array([(dj, di) for dj in range(-n, n + 1) for di in range(-n, n + 1)
                                  if dj * dj + di * di <= radius * radius + 1e-9], dtype=np.int64)
        layers = int(round(c.horizon_s / c.step_s)) + 1
        self._times = c.step_s * np.arange(layers)
        # the square each layer is computed in: where the UAV can be at t_k, plus the planners' reach
        self._cone = np.ceil(c.reach_m / c.cell_m + radius * np.arange(layers)).astype(np.int64)
        self._half = int(self._cone[-1])
        self._tiles: dict[tuple[int, int], np.ndarray] = {}

    def _water_tile(self, ti: int, tj: int) -> np.ndarray:
        if (ti, tj) not in self._tiles:
            cell = self.config.cell_m
            i, j = np.meshgrid(np.arange(TILE) + ti * TILE, np.arange(TILE) + tj * TILE)
            self._tiles[(ti, tj)] = self.river.contains(np.stack((i * cell, j * cell), axis=-1))
        return self._tiles[(ti, tj)]

    def water(self, i0: int, j0: int, nx: int, ny: int) -> np.ndarray:
        """(ny, nx) True over the water for the lattice cells i0 … i0+nx−1, j0 … j0+ny−1 (cell centres at
        multiples of the cell size)."""
        out = np.empty((ny, nx), dtype=bool)
        for tj in range(j0 // TILE, (j0 + ny - 1) // TILE + 1):
            for ti in range(i0 // TILE, (i0 + nx - 1) // TILE + 1):
                tile = self._water_tile(ti, tj)
                a_i, b_i = max(i0, ti * TILE), min(i0 + nx, (ti + 1) * TILE)
                a_j, b_j = max(j0, tj * TILE), min(j0 + ny, (tj + 1) * TILE)
                out[a_j - j0:b_j - j0, a_i - i0:b_i - i0] = tile[a_j - tj * TILE:b_j - tj * TILE,
                                                                 a_i - ti * TILE:b_i - ti * TILE]
        return out

    def survival(self, position: np.ndarray, obs: ObstacleArrays) -> SurvivalMap:
        """The map around ``position`` against the obstacles (their clock at now, λ = 1)."""
        c = self.config
        n = 2 * self._half + 1
        i0 = int(round(position[0] / c.cell_m)) - self._half
        j0 = int(round(position[1] / c.cell_m)) - self._half
        buffer = c.cell_m * math.sqrt(0.5)
        occupied = _occupancy(i0 * c.cell_m, j0 * c.cell_m, c.cell_m, n, self._cone, self._times, obs.center,
                              obs.semi_axes, obs.growth, obs.velocity, obs.exponents, obs.yaw, buffer)
        if self.river is not None:
            land = ~self.water(i0, j0, n, n)
            if not land[self._half, self._half]:
                occupied |= land[None]
        origin = np.array([i0, j0]) * c.cell_m
        return SurvivalMap(_survival(occupied, self._offsets, self._cone), origin, c.cell_m, c.step_s)
