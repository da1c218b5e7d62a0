"""The compiled step of ``vehicle_model.ModelVehicle``: the response cascade of that module's docstring
(position loop, saturated velocity loop, acceleration and jerk limits), integrated in fixed steps."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def clip_norm(x: float, y: float, limit: float) -> tuple[float, float]:
    n = math.hypot(x, y)
    return (x * limit / n, y * limit / n) if n > limit else (x, y)


@njit(cache=True, nogil=True)
def integrate(x: np.ndarray, t: float, t_end: float, stop_at: float, target: np.ndarray,
               m: np.ndarray) -> float:
    """The cascade of vehicle_model's docstring, from ``t`` in steps of m[9] up to ``t_end``, stopping before a
    step that would start at or after ``stop_at`` (the next target takes effect then). ``x`` holds
    p, v, a (9,) and is updated in place; ``target`` is (stamp, p_t, v_t, a_t), stamp NaN for none; ``m`` the
    model's parameters in ``ResponseModel`` order. Returns the time reached."""
    delay, k_pos, k_vel, v_xy, climb, descent, a_xy, a_z, jerk, h = m
    vc, ff, ac = np.empty(3), np.empty(3), np.empty(3)
    while t < t_end - 1e-9 and stop_at > t + 1e-9:
        dt = min(h, t_end - t)
        for i in range(3):
            if math.isnan(target[0]):  # no target yet: hold where it is
                vc[i], ff[i] = 0.0, 0.0
            else:  # the target has moved on along v_t since it was stamped
                vc[i] = target[4 + i] + k_pos * (target[1 + i] + target[4 + i] * (t - (target[0] + delay)) - x[i])
                ff[i] = target[7 + i]
        if math.hypot(vc[0], vc[1]) > v_xy:  # a saturated velocity command drops the feed-forward
            vc[0], vc[1] = clip_norm(vc[0], vc[1], v_xy)
            ff[0] = ff[1] = 0.0
        if not -descent <= vc[2] <= climb:
            vc[2], ff[2] = min(max(vc[2], -descent), climb), 0.0
        ex, ey, ez = vc[0] - x[3], vc[1] - x[4], vc[2] - x[5]
        fx, fy = clip_norm(k_vel * ex, k_vel * ey, math.sqrt(2.0 * jerk * math.hypot(ex, ey)))
        fz = math.copysign(min(k_vel * abs(ez), math.sqrt(2.0 * jerk * abs(ez))), ez)
        ac[0], ac[1] = clip_norm(ff[0] + fx, ff[1] + fy, a_xy)
        ac[2] = min(max(ff[2] + fz, -a_z), a_z)
        dn = math.sqrt((ac[0] - x[6]) ** 2 + (ac[1] - x[7]) ** 2 + (ac[2] - x[8]) ** 2)
        scale = min(1.0, jerk * dt / dn) if dn > 0 else 1.0
        for i in range(3):
            x[6 + i] += (ac[i] - x[6 + i]) * scale
            x[3 + i] += x[6 + i] * dt
            x[i] += x[3 + i] * dt
        t += dt
    return t
