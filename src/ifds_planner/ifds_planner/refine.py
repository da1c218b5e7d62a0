"""Continuous refinement of the best grid candidate: the cross-entropy method (CEM) over ρ_k, σ_k per
obstacle and the speed scale, with the passing sides θ_k held at the grid winner's.

The grid (``MPCConfig.rho_scales`` × ``sigma_values`` × ``speed_scales`` × sides) gives every obstacle
the same ρ and σ; around the winner, ``refine_samples`` candidates are drawn with log-normal ρ_k, σ_k
(each obstacle its own) and a normal speed scale, rolled out and scored like the grid's, and the
distribution moves to the mean of the ``refine_elite`` cheapest (the incumbent included), narrowing by
half each round. The result replaces the grid winner only if it is cheaper. The draws come from a
generator seeded once per planner, so a flight is reproducible.
"""

from __future__ import annotations

import numpy as np

LOG_STD = 0.35  # first round's spread of log ρ and log σ (≈ ×/÷ 1.4)
SPEED_STD = 0.12  # first round's spread of the speed scale
MIN_SPEED_SCALE = 0.4


def draw(rng: np.random.Generator, mean: dict[str, np.ndarray], shrink: float, n: int,
         max_speed_scale: float) -> dict[str, np.ndarray]:
    """n candidates around ``mean`` (rho, sigma (K,), speed scalar, theta (K,)), as candidate arrays."""
    k = len(mean["rho"])
    rho = mean["rho"] * np.exp(rng.normal(0.0, LOG_STD * shrink, (n, k)))
    sigma = mean["sigma"] * np.exp(rng.normal(0.0, LOG_STD * shrink, (n, k)))
    speed = np.clip(mean["speed"] + rng.normal(0.0, SPEED_STD * shrink, n), MIN_SPEED_SCALE, max_speed_scale)
    return {"rho": rho, "sigma": sigma, "speed": speed, "theta": np.tile(mean["theta"], (n, 1))}


def changes(cand: dict[str, np.ndarray], last: dict[str, np.ndarray] | None) -> np.ndarray:
    """A continuous switch count: how far (in halvings of ρ, σ; in 0.4 of the speed scale, slower only)
    each candidate's parameters lie from the last cycle's, so that refined values do not wander per
    cycle; a return to a faster speed is free, or the hysteresis would hold a slow-down for good."""
    if last is None:
        return np.zeros(len(cand["speed"]))
    return (np.sum(np.abs(np.log2(cand["rho"] / last["rho"])) + np.abs(np.log2(cand["sigma"] / last["sigma"])),
                   axis=1) + np.maximum(last["speed"] - cand["speed"], 0.0) / 0.4)


def refine(evaluate, params: dict[str, np.ndarray], best: int, cost: float, rng: np.random.Generator,
           rounds: int, samples: int, elite: int, max_speed_scale: float, last: dict | None = None):
    """CEM from grid candidate ``best`` (cost ``cost``); ``evaluate(candidates) → Evaluation``; ``last``:
    the previous cycle's parameters of the same obstacles (rho, sigma (K,), speed), if known.

    Returns the winning candidate's arrays (one row each) and its Evaluation row, or None when no draw
    beat the grid's winner."""
    mean = {"rho": params["rho"][best], "sigma": params["sigma"][best], "speed": params["speed"][best],
            "theta": params["theta"][best]}
    switches = params["switches"][best]  # the same sides as the winner: the same switch count
    winner, winner_cost = None, cost
    pool = {name: np.array([mean[name]]) for name in ("rho", "sigma", "speed")}  # the incumbent first
    pool_cost = np.array([cost])
    for r in range(rounds):
        cand = draw(rng, mean, 0.5 ** r, samples, max_speed_scale)
        if r == 0 and last is not None:  # the last cycle's values are a candidate too
            for name in ("rho", "sigma", "speed"):
                cand[name][0] = last[name]
        cand["switches"] = switches + changes(cand, last)
        ev = evaluate(cand)
        i = int(np.argmin(ev.cost))
        if ev.cost[i] < winner_cost:
            winner, winner_cost = ({name: cand[name][i:i + 1] for name in cand}, ev, i), float(ev.cost[i])
        pool = {name: np.concatenate((pool[name], cand[name])) for name in pool}
        pool_cost = np.concatenate((pool_cost, ev.cost))
        top = np.argsort(pool_cost, kind="stable")[:elite]
        top = top[np.isfinite(pool_cost[top])]
        if len(top) == 0:
            break
        mean = {"rho": np.exp(np.log(pool["rho"][top]).mean(axis=0)),
                "sigma": np.exp(np.log(pool["sigma"][top]).mean(axis=0)),
                "speed": float(pool["speed"][top].mean()), "theta": mean["theta"]}
    return winner
