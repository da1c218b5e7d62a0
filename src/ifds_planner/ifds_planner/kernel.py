"""The IFDS+MPC cycle compiled with numba: rollout through the modulated field and scoring in one pass.

The same arithmetic as the numpy reference (``IfdsMpcPlanner.rollout`` and the critics of
``ifds_planner.critics``), written as scalar loops over candidates × horizon steps × obstacles, so that no
temporary array is made per step. What differs from the reference, all at rounding level (a test keeps
the two within 1e-9):

* superellipsoid powers |q/s|^{2e} with 2e ∈ {2, 4} (the exponents the scenarios and the predictor use)
  are products, others exp(2e·log|q/s|) as in the reference;
* the obstacle weights ω_k ∝ Π_i d_i/(d_k + d_i) (``ifds.obstacle_weights``) are taken as
  Π_i (d_min + d_i)/(d_k + d_i): the same ratios (a factor common to every k is divided out), each factor
  in (0, 1], so no logarithm is needed to avoid an underflow;
* Γ along the rollout is the one the modulation computed at that point.

The parameter tuples are ``ifds_planner.compiled``'s FieldParams, EnvelopeParams and CriticParams.
Compiled on first use and cached on disk (``cache=True``); ``warm_up`` compiles (or loads) it before a
flight's first cycle. ``nogil``: a bridge thread in the same process keeps streaming during a cycle.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from glintguard_common.river import TIE_M2, WHOLE_SEARCH_VERTICES
from glintguard_common.superellipsoid import MIN_SEMI_AXIS_M
from ifds_planner.critics import exit_floor
from ifds_planner.plan import AT_REST_M2_S2

EPS = 1e-9
SQRT_EPS = math.sqrt(EPS)
TINY = 1e-150  # |q/s| floor of superellipsoid.gamma_and_grad


# -- geometry: superellipsoid Γ (superellipsoid.gamma_and_grad), the obstacles' motion (ObstacleArrays.at),
# the river projection (River.project); in this module, not another: numba's cache would not see its changes

@njit(cache=True, nogil=True)
def _axis_term(q, inv_a, two_e):
    """|q/a|^{2e} and its derivative 2e |q/a|^{2e−1} sign(q)/a, for 1/a = ``inv_a``."""
    u = q * inv_a
    if two_e == 2.0:
        return u * u, 2.0 * u * inv_a
    if two_e == 4.0:
        u2 = u * u
        return u2 * u2, 4.0 * u2 * u * inv_a
    lu = math.log(max(abs(u), TINY))
    return math.exp(two_e * lu), two_e * math.exp((two_e - 1.0) * lu) * np.sign(q) * inv_a


@njit(cache=True, nogil=True)
def gamma_grad(px, py, pz, center, inv_axes, cos_yaw, sin_yaw, two_e, k):
    """Γ_k (eq. 3-4) at a point and its world-frame gradient (superellipsoid.gamma_and_grad)."""
    c, s = cos_yaw[k], sin_yaw[k]
    dx, dy, dz = px - center[k, 0], py - center[k, 1], pz - center[k, 2]
    g0, d0 = _axis_term(c * dx + s * dy, inv_axes[k, 0], two_e[k, 0])
    g1, d1 = _axis_term(c * dy - s * dx, inv_axes[k, 1], two_e[k, 1])
    g2, d2 = _axis_term(dz, inv_axes[k, 2], two_e[k, 2])
    return g0 + g1 + g2, c * d0 - s * d1, s * d0 + c * d1, d2


@njit(cache=True, nogil=True)
def predict(center, semi_axes, expansion, velocity, growth, t, out_center, out_inv_axes):
    """ObstacleArrays.at(t): centres and 1/(expanded semi-axes) (K, 3) into the two outputs."""
    for k in range(center.shape[0]):
        for j in range(3):
            out_center[k, j] = center[k, j] + velocity[k, j] * t
            out_inv_axes[k, j] = 1.0 / (max(semi_axes[k, j] + growth[k, j] * t, MIN_SEMI_AXIS_M) * expansion[k, j])


@njit(cache=True, nogil=True)
def window(arc, s_center, half_length):
    """River.window: the vertex range [lo, hi) within ±half_length of arc length s_center."""
    lo = max(np.searchsorted(arc, s_center - half_length) - 1, 0)
    hi = min(np.searchsorted(arc, s_center + half_length) + 1, arc.shape[0])
    return lo, max(hi, lo + 2)


@njit(cache=True, nogil=True)
def project(px, py, hint, lo, hi, cl, tang, seglen, arc):
    """River.project of one point on the polyline cl[lo:hi]: (segment in [0, hi − lo − 2], s, lateral).

    As the original: with a ``hint`` ≥ 0 the hinted segment and its neighbours, else every segment of a
    polyline up to WHOLE_SEARCH_VERTICES long, else the two segments at the nearest vertex."""
    m = hi - lo
    if hint >= 0:
        first, count = hint - 1, 3
    elif m <= WHOLE_SEARCH_VERTICES:
        first, count = 0, m - 1
    else:
        nearest, best_d2 = 0, np.inf
        for j in range(m):
            d2 = (px - cl[lo + j, 0]) ** 2 + (py - cl[lo + j, 1]) ** 2
            if d2 < best_d2:
                nearest, best_d2 = j, d2
        first, count = nearest - 1, 2
    d2_min = np.inf
    for raw in range(first, first + count):
        d2_min = min(d2_min, _segment_offset(px, py, lo + min(max(raw, 0), m - 2), cl, tang, seglen)[0])
    for raw in range(first, first + count):  # the first within TIE_M2 of the nearest, as River.project
        j = min(max(raw, 0), m - 2)
        d2, along, ex, ey = _segment_offset(px, py, lo + j, cl, tang, seglen)
        if d2 <= d2_min + TIE_M2:
            g = lo + j
            return j, arc[g] + along, tang[g, 0] * ey - tang[g, 1] * ex
    return -1, np.nan, np.nan  # not reached: some segment is the nearest


@njit(cache=True, nogil=True)
def _half_width(s, g, arc, hw):
    """River.half_width_at(s) for s on segment g: linear between its vertices."""
    return hw[g] + (s - arc[g]) / (arc[g + 1] - arc[g]) * (hw[g + 1] - hw[g])


@njit(cache=True, nogil=True)
def _segment_offset(px, py, g, cl, tang, seglen):
    """Squared distance to segment g, the foot point's distance along it, and the offset (x, y)."""
    rx, ry = px - cl[g, 0], py - cl[g, 1]
    along = min(max(rx * tang[g, 0] + ry * tang[g, 1], 0.0), seglen[g])
    ex, ey = rx - along * tang[g, 0], ry - along * tang[g, 1]
    return ex * ex + ey * ey, along, ex, ey


# -- the cycle

@njit(cache=True, nogil=True)
def _root(g, rho):
    """Γ^{1/ρ} (Γ ≥ 1): as powers and roots for the grid's ρ, σ ∈ {0.5, 0.75, 1, 1.5, 2, 3}, else exp(log Γ / ρ)."""
    if rho == 1.0:
        return g
    if rho == 2.0:
        return math.sqrt(g)
    if rho == 0.5:
        return g * g
    if rho == 3.0:
        return np.cbrt(g)
    if rho == 1.5:
        c = np.cbrt(g)
        return c * c
    if rho == 0.75:
        return g * np.cbrt(g)
    return math.exp(math.log(g) / rho)


@njit(cache=True, nogil=True)
def _reference(px, py, pz, s, lat, path_heading, f):
    """CenterlineField's u at a point (before the candidate's speed scale). Its goal blend per point:
    where the weight w is 0 the reference's blend is the unit course (as when no point has w > 0)."""
    course = path_heading - f.approach_angle * (2.0 / np.pi) * math.atan(lat / f.lateral_scale)
    hx, hy = math.cos(course), math.sin(course)
    if f.has_goal:
        w = min(max((s - f.goal_s + f.goal_capture_m) / f.goal_capture_m, 0.0), 1.0)
        if w == 0.0:
            norm = math.sqrt(hx * hx + hy * hy)
            hx, hy = hx / norm, hy / norm
        else:
            gx, gy = f.goal_x - px, f.goal_y - py
            gn = max(math.sqrt(gx * gx + gy * gy), 1e-9)
            bx, by = (1.0 - w) * hx + w * (gx / gn), (1.0 - w) * hy + w * (gy / gn)
            bn = math.sqrt(bx * bx + by * by)
            if bn > 1e-6:
                hx, hy = bx / bn, by / bn
    if f.vertical_mode == 1:  # DFAA's δu_z (eq. 3-23), saturated
        vz = min(max(-f.k_h * pz * (pz * pz - f.target_altitude * f.target_altitude), -f.max_rate), f.max_rate)
    else:
        vz = f.k_z * (f.z_ref - pz)
    vz = min(max(vz, -f.max_climb), f.max_climb)
    vh = math.sqrt(max(f.speed * f.speed - vz * vz, 0.0))
    return hx * vh, hy * vh, vz


@njit(cache=True, nogil=True)
def _steer(vx, vy, vz, psi0, dx, dy, dz, e):
    """plan.steer_velocity for one velocity of heading ``psi0``: the new velocity, its heading (not
    wrapped), flight-path angle and horizontal speed."""
    h0 = vx * vx + vy * vy
    speed0 = math.sqrt(h0 + vz * vz)
    hd = math.sqrt(dx * dx + dy * dy)
    d = math.sqrt(hd * hd + dz * dz)
    dpsi = (math.atan2(dy, dx) - psi0 + np.pi) % (2.0 * np.pi) - np.pi
    step = e.max_heading_step if h0 > AT_REST_M2_S2 else np.pi  # a vehicle (nearly) at rest can take any heading
    psi = psi0 + min(max(dpsi, -step), step)
    th_d = math.atan2(dz, hd)
    th = min(max(th_d, e.min_path_angle), e.max_path_angle)
    speed = min(max(d, speed0 - e.max_speed_step), speed0 + e.max_speed_step)
    # unclipped angles keep the desired direction's cosines: no cos/sin to take
    cos_th, sin_th = (hd / d, dz / d) if th == th_d and d > 0.0 else (math.cos(th), math.sin(th))
    cos_psi, sin_psi = (dx / hd, dy / hd) if abs(dpsi) <= step and hd > 0.0 else (math.cos(psi), math.sin(psi))
    ch = speed * cos_th
    return ch * cos_psi, ch * sin_psi, speed * sin_th, psi, th, ch


@njit(cache=True, nogil=True)
def _modulate(px, py, pz, ux, uy, uz, center, inv_axes, obs, rho, sigma, cos_t, sin_t, speed, work, ratio):
    """ifds.modulate at one point: ū at ``speed``. ``obs`` = (cos yaw, sin yaw, 2e, velocity);
    ``work`` (K, 8) receives per obstacle Γ, the tangent t, the normal term · n and the tangent term;
    ``ratio`` (K,) is scratch."""
    cos_yaw, sin_yaw, two_e, obs_vel = obs
    n_obs = center.shape[0]
    if n_obs == 0:
        norm = max(math.sqrt(ux * ux + uy * uy + uz * uz), EPS)
        return ux / norm * speed, uy / norm * speed, uz / norm * speed
    d_min = np.inf
    for k in range(n_obs):
        g, nx, ny, nz = gamma_grad(px, py, pz, center, inv_axes, cos_yaw, sin_yaw, two_e, k)
        g1 = max(g, 1.0)  # inside (Γ < 1) the terms are taken at the surface
        wx, wy, wz = ux - obs_vel[k, 0], uy - obs_vel[k, 1], uz - obs_vel[k, 2]
        h2 = nx * nx + ny * ny
        r2 = h2 + nz * nz
        r = math.sqrt(r2)
        nn = max(r2, EPS)
        nw = nx * wx + ny * wy + nz * wz
        # inside (Γ < 1): an outward normal component, continuous with 0 at the surface
        normal = (nw - (1.0 - g) * abs(nw)) / nn if g < 1.0 else nw / (_root(g1, rho[k]) * nn)
        hs = math.sqrt(max(h2, EPS * EPS * r2 + EPS * EPS))
        f = cos_t[k] / hs
        nrm = max(r, EPS)
        zr = sin_t[k] * nz / (hs * nrm)
        work[k, 0] = g
        work[k, 1] = f * ny + zr * nx  # t = cos θ t̂₁ + sin θ t̂₂ (ifds.tangent)
        work[k, 2] = -f * nx + zr * ny
        work[k, 3] = -sin_t[k] * hs / nrm
        work[k, 4] = normal * nx
        work[k, 5] = normal * ny
        work[k, 6] = normal * nz
        work[k, 7] = nw / (_root(g1, sigma[k]) * max(r, SQRT_EPS))  # √max(n·n, ε)
        d_min = min(d_min, max(g - 1.0, EPS))
    # ω_k ∝ Π_i d_i/(d_k + d_i) ∝ 1/Π_i (r_k + r_i), r = d/d_min ≥ 1 (see the module doc)
    if n_obs > 1:
        for k in range(n_obs):
            ratio[k] = max(work[k, 0] - 1.0, EPS) / d_min
    total, vx, vy, vz, k_dom, w_dom = 0.0, 0.0, 0.0, 0.0, 0, -1.0
    for k in range(n_obs):
        w = 1.0
        if n_obs > 1:
            prod = 1.0
            for i in range(n_obs):
                prod *= ratio[k] + ratio[i]
            w = 1.0 / prod
        total += w
        if w > w_dom:
            k_dom, w_dom = k, w
        vx += w * (work[k, 7] * work[k, 1] - work[k, 4])
        vy += w * (work[k, 7] * work[k, 2] - work[k, 5])
        vz += w * (work[k, 7] * work[k, 3] - work[k, 6])
    vx, vy, vz = ux + vx / total, uy + vy / total, uz + vz / total
    norm = math.sqrt(vx * vx + vy * vy + vz * vz)
    if norm <= 1e-6:  # a stagnation point: the dominant obstacle's tangent
        vx, vy, vz = work[k_dom, 1], work[k_dom, 2], work[k_dom, 3]
        norm = math.sqrt(vx * vx + vy * vy + vz * vz)
    norm = max(norm, EPS)
    return vx / norm * speed, vy / norm * speed, vz / norm * speed


@njit(cache=True, nogil=True)
def _wrap(a):
    return np.pi - (np.pi - a) % (2.0 * np.pi)


_exit_floor = njit(cache=True, nogil=True)(exit_floor)


@njit(cache=True, nogil=True)
def _obstacle_terms(gam, n_obs, floor, gamma_safe):
    """φ(Γ) summed over the obstacles (critics.ObstacleCritic), whether a constraint is broken, min Γ."""
    shell, bad, low = 0.0, False, np.inf
    for k in range(n_obs):
        g = gam[k]
        if 1.0 < g <= gamma_safe:
            shell += 1.0 / max(g - 1.0, 1e-9) - 1.0 / (gamma_safe - 1.0)
        bad |= g < floor[k] if floor[k] < 1.0 else g <= 1.0
        low = min(low, g)
    return shell, bad, low


@njit(cache=True, nogil=True)
def rollout_score(p0, v0, scale, rho, sigma, theta, switches, obstacles, look_d, river, window_half_length,
                  f, e, cp):
    """Roll every candidate out N steps and score it (IfdsMpcPlanner.rollout + score): (cost (C,), min Γ
    over the window (C,), Γ now (K,), positions (C, N+1, 3), velocities (C, N+1, 3)).

    scale (C,) are the speed scales, rho, sigma, theta (C, K) the candidates' IFDS parameters;
    obstacles = (centre, semi-axes, expansion, velocity, growth, exponents (K, 3), yaw (K,)) at t = 0;
    river = (centreline, unit tangents, segment lengths, arc length, half-width, segment headings) whole."""
    cl, tang, seglen, arc, hw, path_heading = river
    center0, semi_axes, expansion, obs_vel, growth, exponents, yaw = obstacles
    n_cand, n_obs, n = scale.shape[0], center0.shape[0], cp.horizon
    obs = (np.cos(yaw), np.sin(yaw), 2.0 * exponents, obs_vel)
    cos_yaw, sin_yaw, two_e, _ = obs
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    centers, inv_axes = np.empty((n + 1, n_obs, 3)), np.empty((n + 1, n_obs, 3))
    for i in range(n + 1):
        predict(center0, semi_axes, expansion, obs_vel, growth, e.dt * i, centers[i], inv_axes[i])
    look_centers, look_inv_axes = np.empty((look_d.shape[0], n_obs, 3)), np.empty((look_d.shape[0], n_obs, 3))
    for j in range(look_d.shape[0]):
        predict(center0, semi_axes, expansion, obs_vel, growth, n * e.dt + look_d[j] / e.cruise_speed,
                look_centers[j], look_inv_axes[j])
    pos, vel = np.empty((n_cand, n + 1, 3)), np.empty((n_cand, n + 1, 3))
    cost, min_gamma, gamma_now = np.empty(n_cand), np.empty(n_cand), np.empty(n_obs)
    floor_end = np.empty(n_obs)
    for k in range(n_obs):
        gamma_now[k] = gamma_grad(p0[0], p0[1], p0[2], centers[0], inv_axes[0], cos_yaw, sin_yaw, two_e, k)[0]
        floor_end[k] = _exit_floor(gamma_now[k], 1.0 / max(inv_axes[0][k, 0], inv_axes[0][k, 1]),
                                   max(exponents[k, 0], exponents[k, 1]), cp.exit_gain)
    floor = np.minimum(gamma_now, 1.0)
    s0 = project(p0[0], p0[1], -1, 0, cl.shape[0], cl, tang, seglen, arc)[1]
    lo, hi = window(arc, s0, window_half_length)
    seg0, s_0, lat0 = project(p0[0], p0[1], -1, lo, hi, cl, tang, seglen, arc)
    bank = cp.bank_margin >= 0.0  # BankCritic: no further beyond the banks (less the margin) than now
    bank_limit = max(abs(lat0) - _half_width(s_0, lo + seg0, arc, hw) + cp.bank_margin, 0.0) + 1e-9 if bank \
        else np.inf
    work, gam, ratio = np.empty((n_obs, 8)), np.empty(n_obs), np.empty(n_obs)
    for c in range(n_cand):
        px, py, pz = p0[0], p0[1], p0[2]
        vx, vy, vz = v0[0], v0[1], v0[2]
        seg, s, lat = seg0, s_0, lat0
        pos[c, 0], vel[c, 0] = p0, v0
        psi, th = math.atan2(vy, vx), math.atan2(vz, math.hypot(vx, vy))
        track, shell, smooth, low = 0.0, 0.0, 0.0, np.inf
        bad_obs = bad_env = False
        z_low, z_high = min(e.min_altitude, pz) - 1e-9, max(e.max_altitude, pz) + 1e-9
        speed = e.cruise_speed * scale[c]
        for i in range(n):
            ux, uy, uz = _reference(px, py, pz, s, lat, path_heading[lo + seg], f)
            ux, uy, uz = ux * scale[c], uy * scale[c], uz * scale[c]
            mx, my, mz = _modulate(px, py, pz, ux, uy, uz, centers[i], inv_axes[i], obs, rho[c], sigma[c], cos_t[c],
                                   sin_t[c], speed, work, ratio)
            if i > 0:  # Γ at P_i, i = 1 … N−1, the modulation's
                for k in range(n_obs):
                    gam[k] = work[k, 0]
                sh, bad, g_min = _obstacle_terms(gam, n_obs, floor, cp.gamma_safe)
                shell, bad_obs, low = shell + sh, bad_obs | bad, min(low, g_min)
            vx, vy, vz1, psi1, th1, ch = _steer(vx, vy, vz, psi, mx, my, mz, e)
            # the modulation deflects vertically too: never out of the altitude band
            vz = min(max(vz1, min((e.min_altitude - pz) / e.dt, 0.0)), max((e.max_altitude - pz) / e.dt, 0.0))
            if vz != vz1:
                th1 = math.atan2(vz, ch)
            px, py, pz = px + vx * e.dt, py + vy * e.dt, pz + vz * e.dt
            seg, s, lat = project(px, py, seg, lo, hi, cl, tang, seglen, arc)
            if bank:
                bad_env |= abs(lat) - _half_width(s, lo + seg, arc, hw) + cp.bank_margin > bank_limit
            pos[c, i + 1, 0], pos[c, i + 1, 1], pos[c, i + 1, 2] = px, py, pz
            vel[c, i + 1, 0], vel[c, i + 1, 1], vel[c, i + 1, 2] = vx, vy, vz
            norm = math.sqrt(vx * vx + vy * vy + vz * vz) * math.sqrt(ux * ux + uy * uy + uz * uz)
            track += 1.0 - (vx * ux + vy * uy + vz * uz) / max(norm, 1e-9)  # eq. 3-13
            dpsi, dth = _wrap(psi1 - psi), th1 - th
            if cp.squared:  # eq. 3-16
                smooth += cp.mu_heading * dpsi ** 2 + cp.mu_path_angle * dth ** 2
            else:
                smooth += cp.mu_heading * abs(dpsi) + cp.mu_path_angle * abs(dth)
            bad_env |= (abs(dpsi) > e.max_heading_step + 1e-9 or th1 < e.min_path_angle - 1e-9
                        or th1 > e.max_path_angle + 1e-9 or pz < z_low or pz > z_high)  # eq. 3-6
            psi, th = psi1, th1
        for k in range(n_obs):  # Γ at P_N, out by the exit gain from inside a margin
            gam[k] = gamma_grad(px, py, pz, centers[n], inv_axes[n], cos_yaw, sin_yaw, two_e, k)[0]
        sh, bad, g_min = _obstacle_terms(gam, n_obs, floor_end, cp.gamma_safe)
        shell, bad_obs, low = shell + sh, bad_obs | bad, min(low, g_min)
        # terminal: progress, lateral offset, obstacles met beyond the window along the terminal velocity
        vn = max(math.sqrt(vx * vx + vy * vy + vz * vz), 1e-9)
        blocked = 0.0
        for j in range(look_d.shape[0]):
            lx, ly, lz = px + look_d[j] * (vx / vn), py + look_d[j] * (vy / vn), pz + look_d[j] * (vz / vn)
            for k in range(n_obs):
                g = gamma_grad(lx, ly, lz, look_centers[j], look_inv_axes[j], cos_yaw, sin_yaw, two_e, k)[0]
                blocked += 1.0 if g <= 1.0 else 0.0
        shortfall = max(1.0 - (s - s0) / cp.nominal_progress, 0.0)
        lateral = abs(lat) / np.interp(s, arc[lo:hi], hw[lo:hi])
        terminal = (cp.w_progress * shortfall + cp.w_lateral * lateral ** 2 + cp.w_lookahead * blocked
                    + cp.w_switch * switches[c])
        if cp.squared:
            smooth /= e.dt
        total = cp.w_tracking * track + cp.w_obstacle * (np.inf if bad_obs else shell) + cp.w_smooth * smooth
        cost[c] = total + (np.inf if bad_env else 0.0) + cp.w_terminal * terminal
        min_gamma[c] = low
    return cost, min_gamma, gamma_now, pos, vel
