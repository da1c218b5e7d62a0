"""Interfered Fluid Dynamical System modulation, canonical form (Yao, Wang & Su 2015).

For obstacle k with boundary function Γ_k, normal n = ∇Γ_k and a unit tangent t,

    M_k = I − n nᵀ / (|Γ_k|^{1/ρ_k} nᵀn) + t nᵀ / (|Γ_k|^{1/σ_k} ‖t‖ ‖n‖),

ρ_k the repulsive and σ_k the tangential reaction coefficient. The tangent is
t = cos θ_k t̂₁ + sin θ_k t̂₂ in the tangent plane, with t₁ = [Γ_y, −Γ_x, 0]
(horizontal; flying into the obstacle, θ = 0 deflects along −t₁ and passes
it counter-clockwise seen from above, θ = π clockwise) and t₂ = [Γ_xΓ_z, Γ_yΓ_z, −(Γ_x²+Γ_y²)] (over/under).

Several obstacles combine with the weights
ω_k = Π_{i≠k} (Γ_i − 1)/((Γ_k − 1) + (Γ_i − 1)), normalised to sum to 1
(the full product over i ≠ k), and moving obstacles with velocity v_k enter
as ū = Σ_k ω_k [M_k (u − v_k) + v_k] (eq. 3-8), then ū is scaled to speed V0
(the paper's β).

Why not the paper's eq. 3-9 (M = I − ω n nᵀ + Γ t nᵀ/ρ): its tangential term
grows with Γ, so the disturbance does not vanish far from the obstacle, and
its normal term does not cancel the inward flow at the surface (nᵀū ≠ 0 at
Γ = 1), so the flow can enter the obstacle. The canonical form has both
properties, which our tests check.
"""

from __future__ import annotations

import numpy as np

from glintguard_common.superellipsoid import gamma_and_grad

EPS = 1e-9


def tangent(n: np.ndarray, cos_t: np.ndarray, sin_t: np.ndarray) -> np.ndarray:
    """Unit t = cos θ t̂₁ + sin θ t̂₂ (..., K, 3) in the plane normal to n (..., K, 3).

    ‖t₁‖ = h = ‖(n_x, n_y)‖ and ‖t₂‖ = h‖n‖, so no norm is taken. At a pole
    (n vertical) t₁ is undefined and t reduces to its vertical part, 0 for θ ∈ {0, π}.
    """
    nx, ny, nz = n[..., 0], n[..., 1], n[..., 2]
    h2 = nx * nx + ny * ny
    hs = np.sqrt(np.maximum(h2, EPS * EPS * (h2 + nz * nz) + EPS * EPS))
    f = cos_t / hs
    t = np.empty_like(n)
    t[..., 0] = f * ny  # cos θ · t₁/‖t₁‖
    t[..., 1] = -f * nx
    t[..., 2] = 0.0
    if np.any(sin_t):
        nrm = np.maximum(np.sqrt(h2 + nz * nz), EPS)
        zr = sin_t * nz / (hs * nrm)
        t[..., 0] += zr * nx
        t[..., 1] += zr * ny
        t[..., 2] = -sin_t * hs / nrm
    return t


def obstacle_weights(g: np.ndarray) -> np.ndarray:
    """ω_k (..., K) from Γ (..., K): ω_k ∝ Π_{i≠k} (Γ_i−1)/((Γ_k−1)+(Γ_i−1)), normalised.

    The i = k factor of the product over all i is 1/2 for every k, so the
    product over all i, normalised, is the same weight.
    """
    if g.shape[-1] == 1:
        return np.ones_like(g)
    d = np.maximum(g - 1.0, EPS)
    # in logs: a product of K factors can underflow when one obstacle is very near
    logw = -np.sum(np.log1p(d[..., :, None] / d[..., None, :]), axis=-1)
    w = np.exp(logw - logw.max(axis=-1, keepdims=True))
    return w / np.sum(w, axis=-1, keepdims=True)


def modulate(points: np.ndarray, u: np.ndarray, obs, center: np.ndarray, axes: np.ndarray,
             rho: np.ndarray, sigma: np.ndarray, theta: np.ndarray, speed: float | np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
    """Modulated velocity ū (..., 3) at points (..., 3) for reference u (..., 3), at ``speed``.

    ``obs`` gives the K obstacles' yaw, exponents and velocity; ``center`` and
    ``axes`` (K, 3) their (predicted) geometry now; ``rho``, ``sigma``, ``theta``
    broadcast to (..., K). Returns (ū, Γ) with Γ (..., K). With K = 0, ū = u scaled.
    """
    speed = np.asarray(speed, dtype=float)
    if len(obs) == 0:
        norm = np.sqrt(np.sum(u * u, axis=-1, keepdims=True))
        scaled = u / np.maximum(norm, EPS) * (speed[..., None] if speed.ndim else speed)
        return scaled, np.zeros(points.shape[:-1] + (0,))
    ubar, g, t, weights = modulated_flow(points, u, obs, center, axes, rho, sigma, theta)
    return _normalise(ubar, t, weights, speed), g


def modulated_flow(points: np.ndarray, u: np.ndarray, obs, center: np.ndarray, axes: np.ndarray,
                   rho: np.ndarray, sigma: np.ndarray, theta: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """ū = Σ_k ω_k [M_k (u − v_k) + v_k] before the speed normalisation, with Γ, the
    tangents t (..., K, 3) and the weights ω (..., K)."""
    g, n = gamma_and_grad(points, obs, center=center, axes=axes)
    w = u[..., None, :] - obs.velocity  # (..., K, 3) flow relative to each obstacle
    nx, ny, nz = n[..., 0], n[..., 1], n[..., 2]
    nn = np.maximum(nx * nx + ny * ny + nz * nz, EPS)
    nw = nx * w[..., 0] + ny * w[..., 1] + nz * w[..., 2]
    lg = np.log(np.maximum(g, 1.0))  # inside (Γ < 1) the terms are taken at the surface, Γ = 1
    normal_term = nw / (np.exp(lg / rho) * nn)
    # inside, |Γ|^{1/ρ} < 1 would turn an outward flow back in and trap the vehicle in the safety margin:
    # the normal component becomes outward instead, (1 − Γ)·|nᵀw|, continuous with 0 at the surface
    normal_term = np.where(g < 1.0, (nw - (1.0 - g) * np.abs(nw)) / nn, normal_term)
    tangent_term = nw / (np.exp(lg / sigma) * np.sqrt(nn))
    t = tangent(n, np.cos(theta), np.sin(theta))
    weights = obstacle_weights(g)
    # Σ_k ω_k [M_k (u − v_k) + v_k] = u + Σ_k ω_k [(tangent term) t − (normal term) n]
    ubar = u + np.matmul(weights[..., None, :], tangent_term[..., None] * t - normal_term[..., None] * n)[..., 0, :]
    return ubar, g, t, weights


def _normalise(v: np.ndarray, t: np.ndarray, weights: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """v scaled to ``speed`` (the paper's β); at a stagnation point (v ≈ 0) the
    dominant obstacle's tangent t instead."""
    norm = np.sqrt(v[..., 0] ** 2 + v[..., 1] ** 2 + v[..., 2] ** 2)[..., None]
    if np.any(norm <= 1e-6):
        k_dom = np.argmax(weights, axis=-1)
        t_dom = np.take_along_axis(t, k_dom[..., None, None], axis=-2)[..., 0, :]
        v = np.where(norm > 1e-6, v, t_dom)
        norm = np.sqrt(v[..., 0] ** 2 + v[..., 1] ** 2 + v[..., 2] ** 2)[..., None]
    return v / np.maximum(norm, EPS) * (speed[..., None] if speed.ndim else speed)
