"""Multispectral camera images of a mission's world, the truth known (ROS-free).

Each pixel's ray meets the water plane (``glintguard_common.pinhole``); there, per band k (the
four bands of a Parrot Sequoia), with the global irradiance on a horizontal surface set to 1 of
which a fraction d_k is diffuse skylight:

* irradiance E = d_k + (1 − d_k)·[sunlit]: a shadow keeps only the skylight;
* water: L = R_w,k·E/π + ρ_sky·d_k/π (skylight reflected by the surface, in the shadow too)
  + L_GN·(1 − d_k)/cos θ_z·[sunlit] (sun glint, Cox–Munk ``glint_radiance`` times the direct
  beam's normal irradiance);
* land (drawn on the water plane, no parallax): L = R_land,k·E/π.

The camera: DN = gain_k · g · cos⁴(off-axis) · L + shot noise (1 e⁻/DN) + read noise, clipped at
12 bits. Illumination changes: g drifts between ``1 − illumination_drop`` and 1 over
``illumination_period_s`` (thin cloud, haze), and a linear gradient of ±``illumination_gradient``
crosses the image in a direction that turns with time (a cloud edge). Water texture (wave
facets): multiplicative noise of ``texture`` (1σ); turbidity: the water's reflectance varies by
up to ±``turbidity`` in patches 60–200 m across (three plane waves). Gains put sunlit water at ~1500 DN.
Shadows and glint come from the scenario's truth: the ``physical`` family's raster world (land
shaded too), or the super-ellipsoids on water with a fixed sun.

A real multispectral camera's effects, each off by default (docs/perception.md gives the strengths
the report uses and where they come from):

* ``misregistration_px``: each band but the first is shifted by a fixed offset of up to this many
  pixels, drawn once: four lenses, not co-registered;
* ``blur_px``: a Gaussian point-spread function of this σ, so edge pixels mix shadow and sun;
* ``sparkle``: the fraction of sunlit water pixels that hold a wave facet's specular flash (×4 to
  ×33, often saturated), more of them near the glint (× (1 + L_GN / the moderate flag));
* ``vignetting_polynomial`` / ``vignetting_centre_px``: a measured lens's radial falloff
  (``glintguard_common.vignetting``) instead of cos⁴, its centre offset from the image's;
* ``auto_exposure``: each frame's exposure drives its median DN to the sunlit water's level, within
  ×¼ to ×4; the frame carries the exposure it used, as a camera's metadata does.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from scipy.ndimage import gaussian_filter, shift

from glintguard_common.camera import Camera
from glintguard_common.pinhole import Pinhole, cos4_falloff, water_points
from glintguard_common.vignetting import RadialVignetting
from glintguard_sim.world.truth import Truth
from shadow_predictor.glint import GLINT_MODERATE, glint_radiance

BANDS_NM = (550.0, 660.0, 735.0, 790.0)  # green, red, red edge, near infrared
WATER_R = np.array([0.035, 0.020, 0.010, 0.006])  # turbid river water
LAND_R = np.array([0.08, 0.05, 0.25, 0.40])  # vegetation
DIFFUSE = np.array([0.18, 0.14, 0.12, 0.10])  # skylight fraction of the global irradiance
SKY_REFLECTANCE = 0.02  # of the water surface, near nadir
FULL_SCALE_DN = 4095.0
LIT_WATER_DN = 1500.0


@dataclass(frozen=True)
class RenderConfig:
    downsample: int = 4  # of the camera's full resolution
    illumination_drop: float = 0.35  # deepest fraction of the light a thin cloud takes
    illumination_period_s: float = 40.0
    illumination_gradient: float = 0.15  # ± across the image
    texture: float = 0.04
    turbidity: float = 0.2  # ± of the water's reflectance, in smooth patches (sediment plumes)
    read_noise_dn: float = 4.0
    misregistration_px: float = 0.0  # largest band-to-band offset
    blur_px: float = 0.0  # σ of the point-spread function
    sparkle: float = 0.0  # fraction of sunlit water pixels with a facet's flash, away from the glint
    vignetting_polynomial: tuple[float, ...] = ()  # k1 … k6 (glintguard_common.vignetting); empty: cos⁴
    vignetting_centre_px: tuple[float, ...] = ()  # its centre's offset (du, dv) from the image's
    auto_exposure: bool = False
    seed: int = 0

    def __post_init__(self) -> None:
        if self.downsample < 1 or self.illumination_period_s <= 0:
            raise ValueError("downsample must be >= 1 and illumination_period_s > 0")
        if not (0 <= self.illumination_drop < 1 and 0 <= self.illumination_gradient < 1):
            raise ValueError("illumination_drop and illumination_gradient must lie in [0, 1)")
        if self.texture < 0 or self.read_noise_dn < 0 or not 0 <= self.turbidity < 1:
            raise ValueError("texture and read_noise_dn must be >= 0 and turbidity in [0, 1)")
        if self.misregistration_px < 0 or self.blur_px < 0 or not 0 <= self.sparkle <= 0.5:
            raise ValueError("misregistration_px and blur_px must be >= 0 and sparkle in [0, 0.5]")
        if len(self.vignetting_centre_px) not in (0, 2):
            raise ValueError("vignetting_centre_px is empty or (du, dv)")


@dataclass(frozen=True)
class RenderedFrame:
    image: np.ndarray  # uint16 (height, width, bands)
    truth: np.ndarray  # bool (height, width): the pixel's ray meets a shadow on water (the first band's)
    exposure: float  # relative to the calibration's, as the image's metadata records it


class MountConfig(Protocol):
    """The camera mount's configuration the renderer reads (``ShadowCameraConfig``'s)."""

    @property
    def render(self) -> RenderConfig: ...

    @property
    def tilt_rad(self) -> float: ...


class ShadowCameraRig(Protocol):
    """What the renderer reads of the shadow camera (``glintguard_sim.perception.shadow_camera.ShadowCamera``): the
    camera model and mount, and the world it looks at."""

    @property
    def camera(self) -> Camera: ...

    @property
    def config(self) -> MountConfig: ...

    @property
    def world(self) -> Truth: ...


class ImageRenderer:
    """Frames of the shadow camera's scenario, through its camera binned by ``render.downsample``,
    mounted at its tilt (``ShadowCameraConfig.render``)."""

    def __init__(self, camera: ShadowCameraRig) -> None:
        self.camera = camera
        self.config = camera.config.render
        self.pinhole = Pinhole.from_camera(camera.camera, self.config.downsample)
        self.rays = self.pinhole.pixel_rays()
        c = self.config
        p = self.pinhole
        du, dv = c.vignetting_centre_px or (0.0, 0.0)
        self.falloff = RadialVignetting((p.cx + du, p.cy + dv), c.vignetting_polynomial).response(p.width, p.height) \
            if c.vignetting_polynomial else cos4_falloff(self.rays)
        self.sun, self.wind = camera.world.sun, camera.world.wind
        self._rng = np.random.default_rng(self.config.seed)
        angle = self._rng.uniform(0.0, 2 * np.pi, 3)
        wavelength = self._rng.uniform(60.0, 200.0, 3)[:, None]
        self._waves = np.column_stack((np.cos(angle), np.sin(angle))) * 2 * np.pi / wavelength
        self._phases = self._rng.uniform(0.0, 2 * np.pi, 3)
        rig = np.random.default_rng((c.seed, 1))  # the lenses' offsets, apart from the frames' noise
        angle = rig.uniform(0.0, 2 * np.pi, len(BANDS_NM))
        length = c.misregistration_px * rig.uniform(0.5, 1.0, len(BANDS_NM))
        self.band_offsets = np.column_stack((length * np.sin(angle), length * np.cos(angle)))  # (rows, cols)
        self.band_offsets[0] = 0.0  # the reference band
        lit = WATER_R / np.pi + SKY_REFLECTANCE * DIFFUSE / np.pi
        self.gain = LIT_WATER_DN / lit

    def illumination(self, t: float) -> tuple[float, float]:
        """(g, gradient direction [rad]) at time t."""
        c = self.config
        phase = 2 * np.pi * t / c.illumination_period_s
        return 1.0 - c.illumination_drop * 0.5 * (1 - np.cos(phase)), 0.5 * phase

    def radiance(self, xy: np.ndarray, t: float, position: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n, 4) band radiances at water-plane points (n, 2), and which points lie in shadow."""
        cam = self.camera
        water, shaded = cam.world.on_water(xy), cam.world.shaded(xy, t)
        sunlit = (~shaded).astype(float)[:, None]
        e = DIFFUSE + (1 - DIFFUSE) * sunlit
        glint = glint_radiance(xy, position, self.sun, *self.wind)[:, None]
        cos_z = max(np.sin(np.radians(self.sun.elevation_deg)), 1e-3)
        patches = 1.0 + self.config.turbidity * np.mean(np.cos(xy @ self._waves.T + self._phases), axis=1)
        on_water = (WATER_R * patches[:, None] * e / np.pi + SKY_REFLECTANCE * DIFFUSE / np.pi
                    + glint * (1 - DIFFUSE) / cos_z * sunlit)
        if self.config.sparkle > 0:
            p = np.minimum(self.config.sparkle * (1 + glint[:, 0] / GLINT_MODERATE), 0.5) * sunlit[:, 0]
            flash = self._rng.random(len(xy)) < p
            on_water[flash] *= 1 + 10 ** self._rng.uniform(0.5, 1.5, (int(flash.sum()), 1))
        return np.where(water[:, None], on_water, LAND_R * e / np.pi), shaded & water

    def frame(self, t: float, position: np.ndarray, yaw: float) -> RenderedFrame:
        """The frame from the pose and its truth. Rays that miss the water plane see the sky (full scale)."""
        if not (np.all(np.isfinite(position)) and np.isfinite(yaw) and position[2] > 0):
            raise ValueError("camera pose must be finite and above the water")
        c = self.config
        xy, down = water_points(self.rays, np.asarray(position, dtype=float), float(yaw), self.camera.config.tilt_rad)
        h, w = down.shape
        radiance = np.full((h * w, len(BANDS_NM)), np.inf)
        truth = np.zeros(h * w, dtype=bool)
        seen = down.ravel()
        radiance[seen], truth[seen] = self.radiance(xy.reshape(-1, 2)[seen], t, position)
        g, direction = self.illumination(t)
        u = np.linspace(-1.0, 1.0, w)[None, :] * np.cos(direction) + np.linspace(-1.0, 1.0, h)[:, None] * \
            np.sin(direction)
        scale = (g * (1.0 + c.illumination_gradient * u) * self.falloff).reshape(-1, 1)
        texture = np.exp(c.texture * self._rng.standard_normal((h * w, 1)))
        dn = np.minimum(self.gain * radiance * scale * texture, 2 * FULL_SCALE_DN).reshape(h, w, -1)
        dn = np.maximum(self._optics(dn), 0.0)  # a spline's overshoot at the sky's edge
        exposure = float(np.clip(LIT_WATER_DN / max(np.median(dn), 1.0), 0.25, 4.0)) if c.auto_exposure else 1.0
        dn = exposure * dn
        dn = dn + np.sqrt(dn) * self._rng.standard_normal(dn.shape) + c.read_noise_dn * \
            self._rng.standard_normal(dn.shape)
        image = np.clip(np.round(dn), 0, FULL_SCALE_DN).astype(np.uint16)
        return RenderedFrame(image, truth.reshape(h, w), exposure)

    def flat_frames(self, n: int = 16) -> np.ndarray:
        """n frames (n, height, width, bands) of a uniform source at the sunlit water's level (an
        integrating sphere): the flat-field calibration's input, noise and all."""
        h, w = self.falloff.shape
        dn = np.broadcast_to(LIT_WATER_DN * self.falloff[None, :, :, None], (n, h, w, len(BANDS_NM)))
        dn = dn + np.sqrt(dn) * self._rng.standard_normal(dn.shape) + self.config.read_noise_dn * \
            self._rng.standard_normal(dn.shape)
        return np.clip(np.round(dn), 0, FULL_SCALE_DN)

    def _optics(self, dn: np.ndarray) -> np.ndarray:
        """The point-spread function, then each band's offset: (height, width, bands) DN."""
        c = self.config
        if c.blur_px > 0:
            dn = gaussian_filter(dn, (c.blur_px, c.blur_px, 0.0))
        if c.misregistration_px > 0:
            dn = np.stack([shift(dn[..., k], self.band_offsets[k], order=1, mode="nearest")
                           for k in range(dn.shape[-1])], axis=-1)
        return dn
