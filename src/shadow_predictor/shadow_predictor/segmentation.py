"""Shadow on water in a camera image → an observed mask on the water grid (ROS-free).

Per frame:

0. a real camera's frame is first made whole: its bands co-registered (``registration``: each lens
   sees the scene a few pixels apart), the exposure divided out (from the image's metadata, or,
   without it, measured on the water cells this frame shares with the previous one: their median
   change of brightness; step 2), and the pixels
   that hold a wave facet's flash (brighter than their 5 × 5 neighbourhood's median by
   ``sparkle_log``, e^1 ≈ 2.7×; a shadow's edge is only e^0.75 from the sunlit side, so it never
   looks like one) left out of everything below;
1. brightness b = the mean over bands of log DN, flat-fielded by the lens's calibrated vignetting
   (``flat_field_polynomial``, ``glintguard_common.vignetting``) or, without a calibration, the
   ideal lens's cos⁴ falloff: a global change of the light (haze, thin cloud, exposure) shifts b by
   a constant, which the threshold below does not see;
2. each pixel whose ray reaches mapped water adds its b to its cell of the water grid: a cell's
   b is the mean of its pixels (≥ ``min_cell_pixels``; fewer: unknown). Averaging at the output's
   resolution takes out pixel noise and keeps the 1–2 cell tree shadows along the banks (a 3 × 3
   median filter of the pixels erased them). Without the exposure in the metadata, the frame's is
   the median of its cells' b less the previous frame's (exposure divided out) over the cells both
   saw outside the glint: 5 Hz frames share most of their footprint and a shadow's edge moves a
   metre a frame, so the median sees the camera's change and not the shadows'; a frame that shares
   fewer than ``exposure_overlap_cells`` with the last keeps the last exposure. Cells with a
   saturated or glint pixel (Cox–Munk L_GN above SeaDAS's moderate 0.001 for that pixel's
   sun–water–camera geometry, ``shadow_predictor.glint``; at the high flag, 0.005, the halo still adds ~25 % in the near
   infrared, as much as a faint shadow takes) stay out of the statistics;
3. a least-squares plane in the image coordinates is removed from the cells' b: a slow
   gradient of the light across the image (e.g. a cloud's edge). It is fitted to the brighter
   half of the statistics cells (sunlit), then again to the sunlit class of the split, and clipped
   to the range it takes on the cells it was fitted to, so it is never extrapolated over a large
   glint (fitted to all of them at first, it lost shadows at 40 m: IoU 0.935 against 0.967 on
   seeds 0–9);
4. Otsu's split (scikit-image) of the statistics cells separates shadow from sunlit when the two
   classes' means differ by at least ``min_contrast`` (log units, e^-0.4 ≈ 67 %: a shadow keeps
   only the skylight and the surface's reflection of the sky, about e^-0.75 of the light; a
   glint's halo outside the moderate flag brightens by up to 0.25) and by ``min_separation``
   pooled standard deviations, the shadow class holds at least ``min_shadow_fraction`` of the cells and its
   median lies ``min_contrast`` below the sunlit level of the recent frames (else the two
   classes are sunlit water and a glint's halo), and the sunlit class's does not (else both are
   in shadow: the frame is judged as in step 5, all shadow, without learning a sunlit level from
   it). The threshold is the mid-point of the two classes' means (Otsu's own leans toward a small
   class);
5. a frame with one class only is sunlit, or all shadow when its median lies ``min_contrast``
   below the recent sunlit level (an exponential average); cells darker than the sunlit level by
   ``min_contrast`` are shadow either way;
6. every known cell is classified, glint ones too: glint needs the direct sun, so under a glint a
   shadow is dark as anywhere. A frame the glint model flags (nearly) whole, with fewer than 3
   statistics cells (a high sun over wind-roughened water), is classified against the sunlit level
   of the recent frames alone, as in step 5: left unknown, it hid a 60 m cloud shadow the UAV flew
   into. 100 shadow, 0 sunlit, −1 unknown (outside the image, land).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import median_filter
from skimage.filters import threshold_otsu

from glintguard_common.pinhole import Pinhole, cos4_falloff, water_points
from glintguard_common.vignetting import RadialVignetting
from shadow_predictor.glint import GLINT_MODERATE, glint_radiance
from shadow_predictor.raster import Raster
from shadow_predictor.registration import BandRegistration
from shadow_predictor.sun import SunPosition

UNKNOWN, FREE, SHADOW = -1, 0, 100


@dataclass(frozen=True)
class SegmentationConfig:
    min_contrast: float = 0.4  # log brightness between shadow and sunlit water
    min_separation: float = 3.0  # between the classes' means, in pooled standard deviations
    min_shadow_fraction: float = 0.002  # of the statistics cells, for a two-class frame
    saturation_dn: float = 4095.0  # a band at or above it marks the pixel invalid
    dark_dn: float = 0.0  # the sensor's black level, subtracted
    glint_threshold: float = GLINT_MODERATE  # SeaDAS's moderate flag: its halo brightens dark bands
    wind_speed_mps: float = 3.0  # for the glint model
    wind_toward_deg: float = 0.0
    tilt_rad: float = 0.0  # the camera's mount, pitched forward from nadir
    min_cell_pixels: int = 3
    lit_level_gain: float = 0.3  # of the exponential average of the sunlit level, per frame (≤ 1 s apart)
    coregister: bool = True  # measure and undo the bands' offsets (multi-lens cameras)
    sparkle_log: float = 1.0  # a pixel this far above its neighbourhood's median b is a facet's flash
    flat_field_polynomial: tuple[float, ...] = ()  # the lens's calibrated vignetting, k1 … k6; empty: cos⁴
    flat_field_centre_px: tuple[float, ...] = ()  # its centre (cx, cy); empty: the camera info's principal point
    exposure_overlap_cells: int = 50  # cells shared with the last frame to measure an unknown exposure (step 2)

    def __post_init__(self) -> None:
        if self.min_contrast <= 0 or self.min_separation < 0 or not 0 <= self.min_shadow_fraction < 1 \
                or self.min_cell_pixels < 1 or self.exposure_overlap_cells < 1:
            raise ValueError("min_contrast must be > 0, min_separation >= 0, min_shadow_fraction in [0, 1), "
                             "min_cell_pixels and exposure_overlap_cells >= 1")
        if self.saturation_dn <= self.dark_dn or self.glint_threshold <= 0 or self.wind_speed_mps < 0:
            raise ValueError("saturation_dn must exceed dark_dn; glint_threshold > 0; wind_speed_mps >= 0")
        if not (0 <= self.tilt_rad < np.pi / 2 and 0 < self.lit_level_gain <= 1):
            raise ValueError("tilt_rad must lie in [0, π/2) and lit_level_gain in (0, 1]")
        if self.sparkle_log <= 0 or len(self.flat_field_centre_px) not in (0, 2):
            raise ValueError("sparkle_log must be > 0 and flat_field_centre_px empty or (cx, cy)")


@dataclass(frozen=True)
class Segmentation:
    frame: np.ndarray  # int8 on the water grid: −1 unknown, 0 sunlit, 100 shadow
    glint: np.ndarray  # bool on the water grid: known cells left out of the statistics (glint, saturated)
    threshold: float  # of the flattened log brightness (NaN: one class)


def otsu_split(b: np.ndarray, min_contrast: float, min_separation: float, min_fraction: float) -> float:
    """The threshold between the two classes of Otsu's split of ``b`` (step 4 above), or NaN."""
    if b.size < 2 or np.ptp(b) < min_contrast:
        return np.nan
    dark = b <= float(threshold_otsu(b))
    if dark.mean() < min_fraction or dark.all():
        return np.nan
    low, high = b[dark].mean(), b[~dark].mean()
    spread = np.sqrt(0.5 * (b[dark].var() + b[~dark].var()))
    return 0.5 * (low + high) if high - low >= max(min_contrast, min_separation * spread) else np.nan


def _plane(coords: np.ndarray, b: np.ndarray, fit: np.ndarray) -> np.ndarray:
    """The least-squares plane through the ``fit`` cells' b, clipped to the range it takes on them
    (never extrapolated beyond what it was fitted to)."""
    a, *_ = np.linalg.lstsq(coords[fit], b[fit], rcond=None)
    plane = coords @ a
    return np.clip(plane, plane[fit].min(), plane[fit].max())


class ImageShadowCore:
    """Frames from one camera → observed masks on the ``water`` grid (the shadow predictor's)."""

    def __init__(self, water: Raster, config: SegmentationConfig | None = None) -> None:
        self.water = water
        self.config = config or SegmentationConfig()
        self.lit_level = np.nan
        self.registration = BandRegistration() if self.config.coregister else None
        self._pinhole: Pinhole | None = None
        self._log_exposure = 0.0  # the last frame's, relative to the calibration's
        self._last_cells: tuple[np.ndarray, np.ndarray] = (np.zeros(0, dtype=int), np.zeros(0))  # (cells, b)

    def _camera(self, pinhole: Pinhole) -> None:
        if pinhole != self._pinhole:
            c = self.config
            self._pinhole, self._rays = pinhole, pinhole.pixel_rays()
            centre = c.flat_field_centre_px or (pinhole.cx, pinhole.cy)
            falloff = RadialVignetting(tuple(centre), c.flat_field_polynomial).response(pinhole.width, pinhole.height) \
                if c.flat_field_polynomial else cos4_falloff(self._rays)
            self._log_falloff = np.log(falloff)
            v, u = np.mgrid[0:pinhole.height, 0:pinhole.width]
            self._coords = np.column_stack((np.ones(u.size), u.ravel() / pinhole.width, v.ravel() / pinhole.height))

    def step(self, image: np.ndarray, pinhole: Pinhole, position: np.ndarray, yaw: float,
             sun: SunPosition, exposure: float | None = None) -> Segmentation:
        """``image`` (height, width[, bands]) from the camera at ``position`` (ENU, z above the water), taken
        at ``exposure`` (exposure time × gain, relative to the calibration's; the image's metadata), or
        with None, at an exposure measured from the previous frame (step 2)."""
        c = self.config
        if exposure is not None and not (np.isfinite(exposure) and exposure > 0):
            raise ValueError(f"exposure must be finite and positive, got {exposure}")
        img = np.asarray(image, dtype=float)
        img = img[..., None] if img.ndim == 2 else img
        if not np.all(np.isfinite(img)):
            raise ValueError("image has non-finite values")
        if img.shape[:2] != (pinhole.height, pinhole.width):
            raise ValueError(f"image {img.shape[:2]} does not match the camera info's "
                             f"{pinhole.height} x {pinhole.width}")
        pos = np.asarray(position, dtype=float)
        if not (np.all(np.isfinite(pos)) and np.isfinite(yaw) and pos[2] > 0):
            raise ValueError("camera pose must be finite and above the water")
        self._camera(pinhole)
        xy, down = water_points(self._rays, pos, float(yaw), c.tilt_rad)
        ok, i, j = self.water.cell_index(xy)
        water = (down & ok & self.water.data[i, j].astype(bool)).ravel()
        log_img = np.log(np.maximum(img - c.dark_dn, 1.0))
        if self.registration is not None:
            log_img, seen = self.registration.register(log_img)
            water &= seen.ravel()
        bright = np.any(log_img >= np.log(c.saturation_dn - c.dark_dn) - 1e-6, axis=-1)
        b_img = np.mean(log_img, axis=-1) - self._log_falloff
        flash = b_img > median_filter(b_img, size=5, mode="nearest") + c.sparkle_log
        bright &= ~flash
        if not sun.below_horizon:
            bright |= glint_radiance(xy, pos, sun, c.wind_speed_mps, c.wind_toward_deg) > c.glint_threshold
        b = b_img.ravel()
        water &= ~flash.ravel()
        ny, nx = self.water.shape
        cell = (i * nx + j).ravel()[water]
        n = np.bincount(cell, minlength=ny * nx)
        known = np.flatnonzero(n >= c.min_cell_pixels)

        def mean(values: np.ndarray) -> np.ndarray:
            return np.bincount(cell, weights=values[water], minlength=ny * nx)[known] / n[known]

        cell_b, coords = mean(b), np.column_stack([mean(self._coords[:, k]) for k in range(3)])
        glint = mean(bright.ravel().astype(float)) > 0
        stats = known[~glint]
        self._log_exposure = float(np.log(exposure)) if exposure is not None else \
            self._measured_log_exposure(stats, cell_b[~glint])
        cell_b -= self._log_exposure
        self._last_cells = (stats, cell_b[~glint])
        frame = np.full(ny * nx, UNKNOWN, dtype=np.int8)
        tau = np.nan
        if np.sum(~glint) >= 3:
            tau, shadow = self._classify(cell_b, coords, ~glint)
            frame[known] = np.where(shadow, SHADOW, FREE)
        elif np.isfinite(self.lit_level):  # the glint over (nearly) all of it: against the recent sunlit level
            frame[known] = np.where(cell_b < self.lit_level - c.min_contrast, SHADOW, FREE)
        glint_grid = np.zeros(ny * nx, dtype=bool)
        glint_grid[known] = glint
        return Segmentation(frame.reshape(ny, nx), glint_grid.reshape(ny, nx), tau)

    def _measured_log_exposure(self, cells: np.ndarray, b: np.ndarray) -> float:
        """log exposure of a frame without metadata: the median of ``b`` (cells' log brightness, sorted
        cell indices) less the last frame's over the cells both saw (step 2)."""
        last_cells, last_b = self._last_cells
        _, now, before = np.intersect1d(cells, last_cells, assume_unique=True, return_indices=True)
        if len(now) < self.config.exposure_overlap_cells:
            return self._log_exposure  # too little in common: the last frame's
        return float(np.median(b[now] - last_b[before]))

    def _classify(self, b: np.ndarray, coords: np.ndarray, stats: np.ndarray) -> tuple[float, np.ndarray]:
        """Shadow among the cells' brightness ``b``, the threshold drawn from the ``stats`` ones."""
        c = self.config

        def split(flat: np.ndarray) -> float:
            return otsu_split(flat[stats], c.min_contrast, c.min_separation, c.min_shadow_fraction)

        flat = b - _plane(coords, b, stats & (b >= np.median(b[stats])))  # the brighter half: sunlit
        tau = split(flat)
        if np.isfinite(tau):  # refit the light's gradient to the sunlit class alone
            flat = b - _plane(coords, b, stats & (flat > tau))
            tau = split(flat)
        if np.isfinite(tau):
            shadow = flat <= tau
            lit = float(np.median(b[stats & ~shadow]))
            dark = float(np.median(b[stats & shadow]))
            if np.isfinite(self.lit_level) and dark > self.lit_level - c.min_contrast:  # sunlit and a glint halo
                lit, tau = dark, np.nan
                shadow = b < lit - c.min_contrast
            elif np.isfinite(self.lit_level) and lit < self.lit_level - c.min_contrast:  # both classes in shadow
                lit, tau = np.nan, np.nan
                shadow = b < self.lit_level - c.min_contrast
        else:  # one class: sunlit (glint cells only brighter, shadow far darker) or all shadow
            level = float(np.median(b[stats]))
            shadow_all = np.isfinite(self.lit_level) and level < self.lit_level - c.min_contrast
            lit = np.nan if shadow_all else level
            shadow = b < (self.lit_level if shadow_all else level) - c.min_contrast
        if np.isfinite(lit):
            self.lit_level = lit if np.isnan(self.lit_level) else \
                self.lit_level + c.lit_level_gain * (lit - self.lit_level)
        return tau, shadow
