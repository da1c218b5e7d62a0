"""Sun glint on the water for a camera: Cox–Munk (1954) slope statistics in the SeaDAS
``getglint`` form — the normalised glint radiance

    L_GN = ρ(ω) · p(z_c, z_u) / (4 · cos θ_v · cos⁴ β),

with the facet that mirrors the sun into the pixel's line of sight: normal
along s + v (s toward the sun, v toward the camera), tilt β, incidence ω
(cos 2ω = s·v); p the anisotropic Gaussian of the slopes in the wind frame,
σ_u² = 3.16e-3·W (upwind), σ_c² = 0.003 + 1.92e-3·W (crosswind), W the wind
speed at 10 m [m/s]; ρ the unpolarised Fresnel reflectance of water (n = 1.34).
SeaDAS flags pixels above 0.001 (moderate) and 0.005 (high glint).
"""

from __future__ import annotations

import numpy as np

from glintguard_common.camera import Camera
from shadow_predictor.sun import SunPosition

GLINT_MODERATE = 0.001
GLINT_HIGH = 0.005
WATER_INDEX = 1.34


def fresnel_reflectance(cos_i: np.ndarray, n: float = WATER_INDEX) -> np.ndarray:
    """Unpolarised reflectance of a flat air–water interface at incidence cos_i."""
    cos_i = np.clip(cos_i, 0.0, 1.0)
    sin_t = np.sqrt(1.0 - cos_i**2) / n
    cos_t = np.sqrt(np.maximum(1.0 - sin_t**2, 0.0))
    rs = (cos_i - n * cos_t) / (cos_i + n * cos_t)
    rp = (n * cos_i - cos_t) / (n * cos_i + cos_t)
    return 0.5 * (rs**2 + rp**2)


def glint_radiance(points_xy: np.ndarray, camera_position: np.ndarray, sun: SunPosition, wind_speed: float,
                   wind_toward_deg: float = 0.0) -> np.ndarray:
    """L_GN at water points (..., 2) seen from ``camera_position`` (3,), height above the water in z.

    ``wind_toward_deg``: the azimuth (clockwise from north) the wind blows toward.
    Zero at night and for points the camera does not see from above.
    """
    if not np.isfinite(wind_speed) or wind_speed < 0:
        raise ValueError("wind speed must be finite and >= 0")
    cam = np.asarray(camera_position, dtype=float)
    if cam[2] <= 0:
        raise ValueError("the camera must be above the water")
    pts = np.asarray(points_xy, dtype=float)
    if sun.below_horizon:
        return np.zeros(pts.shape[:-1])
    v = np.concatenate((cam[:2] - pts, np.broadcast_to(cam[2], pts.shape[:-1] + (1,))), axis=-1)
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    s = sun.direction_enu
    n = v + s
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    cos_beta = n[..., 2]
    cos_omega = np.sum(v * n, axis=-1)
    zx, zy = -n[..., 0] / cos_beta, -n[..., 1] / cos_beta  # surface slopes ∂z/∂x, ∂z/∂y
    wd = np.radians(wind_toward_deg)
    up = zx * np.sin(wd) + zy * np.cos(wd)
    cross = zx * np.cos(wd) - zy * np.sin(wd)
    su2 = 3.16e-3 * wind_speed
    sc2 = 0.003 + 1.92e-3 * wind_speed
    p = np.exp(-0.5 * (up**2 / su2 + cross**2 / sc2)) / (2.0 * np.pi * np.sqrt(su2 * sc2))
    return fresnel_reflectance(cos_omega) * p / (4.0 * v[..., 2] * cos_beta**4)


def glint_fraction(camera: Camera, position: np.ndarray, yaw: float, sun: SunPosition, wind_speed: float,
                   wind_toward_deg: float = 0.0, threshold: float = GLINT_HIGH) -> float:
    """Fraction of a nadir image's footprint cells with L_GN above ``threshold``."""
    cells, _ = camera.footprint_grid(np.asarray(position, dtype=float)[None], np.array([yaw]), 64, 48)
    return float(np.mean(glint_radiance(cells[0], position, sun, wind_speed, wind_toward_deg) > threshold))
