"""A lens's vignetting as a radial polynomial, and its calibration from frames (ROS-free).

The model is the one multi-lens multispectral cameras write per band into every image's metadata
(MicaSense RedEdge/Altum XMP ``VignettingCenter`` and ``VignettingPolynomial``): with r the distance
in pixels from the vignetting centre (cx, cy), the relative response is

    V(r) = 1 / (1 + k1·r + k2·r² + … + k6·r⁶),

so a pixel's DN is V times the DN the same radiance gives at the centre. The natural cos⁴ falloff of
an ideal lens (``glintguard_common.pinhole.cos4_falloff``) is only its first approximation: real
lenses add mechanical vignetting, and the centre is off the image's by a few pixels.

``fit`` is the flat-field calibration: from frames of a uniform scene (an integrating sphere, or
many frames of open water whose per-pixel median is uniform), the centre and polynomial that best
explain their median.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

ORDER = 6


@dataclass(frozen=True)
class RadialVignetting:
    centre: tuple[float, float]  # (cx, cy) [px], OpenCV's pixel convention
    polynomial: tuple[float, ...]  # k1 … k6 (shorter: trailing zeros) of r in pixels

    def __post_init__(self) -> None:
        if len(self.polynomial) > ORDER or not np.all(np.isfinite(self.polynomial)) \
                or not np.all(np.isfinite(self.centre)) or len(self.centre) != 2:
            raise ValueError(f"vignetting needs a finite (cx, cy) centre and at most {ORDER} finite coefficients")

    def response(self, width: int, height: int) -> np.ndarray:
        """V (height, width): each pixel's response relative to the centre's (> 0 by construction of
        the calibration; a polynomial that is not positive over the image is refused)."""
        v, u = np.mgrid[0:height, 0:width]
        r = np.hypot(u - self.centre[0], v - self.centre[1])
        denominator = 1.0 + sum(k * r ** (n + 1) for n, k in enumerate(self.polynomial))
        if np.any(denominator <= 0):
            raise ValueError("vignetting polynomial is not positive over the image")
        return 1.0 / denominator

    @classmethod
    def fit(cls, frames: np.ndarray, valid: np.ndarray | None = None) -> RadialVignetting:
        """The centre and polynomial from frames (n, height, width[, bands]) of a uniform scene: their
        per-pixel median (bands averaged) over ``valid`` pixels, normalised at its fitted centre."""
        stack = np.asarray(frames, dtype=float)
        flat = np.median(stack.mean(axis=-1) if stack.ndim == 4 else stack, axis=0)
        h, w = flat.shape
        ok = (np.ones((h, w), dtype=bool) if valid is None else np.asarray(valid, dtype=bool)) & (flat > 0)
        v, u = np.mgrid[0:h, 0:w]
        u, v, log_flat = u[ok], v[ok], np.log(flat[ok])
        scale = np.hypot(w, h) / 2  # r is fitted in half-diagonals: the coefficients stay O(1)

        def residual(p: np.ndarray) -> np.ndarray:
            rho = np.hypot(u - p[0], v - p[1]) / scale
            model = 1.0 + np.polyval(np.r_[p[1 + ORDER:1:-1], 0.0], rho)  # p[2:8]: k1 … k6 of the normalised r
            return np.log(np.maximum(model, 1e-6)) + log_flat - p[-1]  # p[-1]: log of the centre's DN

        start = np.r_[(w - 1) / 2, (h - 1) / 2, np.zeros(ORDER), np.log(np.median(flat[ok]))]
        p = least_squares(residual, start, x_scale="jac").x
        return cls((float(p[0]), float(p[1])), tuple(float(k / scale ** (n + 1)) for n, k in enumerate(p[2:2 + ORDER])))
