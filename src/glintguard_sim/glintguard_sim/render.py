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
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from glintguard_common.pinhole import Pinhole, cos4_falloff, water_points
from shadow_predictor.glint import glint_radiance
from shadow_predictor.sun import SunPosition

if TYPE_CHECKING:  # the shadow camera's configuration holds a RenderConfig
    from glintguard_sim.shadow_camera import ShadowCamera

BANDS_NM = (550.0, 660.0, 735.0, 790.0)  # green, red, red edge, near infrared
WATER_R = np.array([0.035, 0.020, 0.010, 0.006])  # turbid river water
LAND_R = np.array([0.08, 0.05, 0.25, 0.40])  # vegetation
DIFFUSE = np.array([0.18, 0.14, 0.12, 0.10])  # skylight fraction of the global irradiance
SKY_REFLECTANCE = 0.02  # of the water surface, near nadir
FULL_SCALE_DN = 4095.0
LIT_WATER_DN = 1500.0
DEFAULT_SUN = SunPosition(180.0, 60.0)  # for scenarios without a sun of their own


@dataclass(frozen=True)
class RenderConfig:
    downsample: int = 4  # of the camera's full resolution
    illumination_drop: float = 0.35  # deepest fraction of the light a thin cloud takes
    illumination_period_s: float = 40.0
    illumination_gradient: float = 0.15  # ± across the image
    texture: float = 0.04
    turbidity: float = 0.2  # ± of the water's reflectance, in smooth patches (sediment plumes)
    read_noise_dn: float = 4.0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.downsample < 1 or self.illumination_period_s <= 0:
            raise ValueError("downsample must be >= 1 and illumination_period_s > 0")
        if not (0 <= self.illumination_drop < 1 and 0 <= self.illumination_gradient < 1):
            raise ValueError("illumination_drop and illumination_gradient must lie in [0, 1)")
        if self.texture < 0 or self.read_noise_dn < 0 or not 0 <= self.turbidity < 1:
            raise ValueError("texture and read_noise_dn must be >= 0 and turbidity in [0, 1)")


class ImageRenderer:
    """Frames of the shadow camera's scenario, through its camera binned by ``render.downsample``,
    mounted at its tilt (``ShadowCameraConfig.render``)."""

    def __init__(self, camera: ShadowCamera) -> None:
        self.camera = camera
        self.config = camera.config.render
        self.pinhole = Pinhole.from_camera(camera.camera, self.config.downsample)
        self.rays = self.pinhole.pixel_rays()
        self.falloff = cos4_falloff(self.rays)
        world = camera.scenario.world
        self.sun = world.sun if world is not None else DEFAULT_SUN
        self.wind = (world.wind_speed, world.wind_toward_deg) if world is not None else (3.0, 0.0)
        self._rng = np.random.default_rng(self.config.seed)
        angle = self._rng.uniform(0.0, 2 * np.pi, 3)
        wavelength = self._rng.uniform(60.0, 200.0, 3)[:, None]
        self._waves = np.column_stack((np.cos(angle), np.sin(angle))) * 2 * np.pi / wavelength
        self._phases = self._rng.uniform(0.0, 2 * np.pi, 3)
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
        world = cam.scenario.world
        water = world.on_water(xy) if world is not None else cam.grid.sample(xy, False)
        shaded = world.shaded(xy, t) if world is not None else cam.truth(xy, t)
        sunlit = (~shaded).astype(float)[:, None]
        e = DIFFUSE + (1 - DIFFUSE) * sunlit
        glint = glint_radiance(xy, position, self.sun, *self.wind)[:, None]
        cos_z = max(np.sin(np.radians(self.sun.elevation_deg)), 1e-3)
        patches = 1.0 + self.config.turbidity * np.mean(np.cos(xy @ self._waves.T + self._phases), axis=1)
        on_water = (WATER_R * patches[:, None] * e / np.pi + SKY_REFLECTANCE * DIFFUSE / np.pi
                    + glint * (1 - DIFFUSE) / cos_z * sunlit)
        return np.where(water[:, None], on_water, LAND_R * e / np.pi), shaded & water

    def frame(self, t: float, position: np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """A uint16 (height, width, 4) image from the pose, and its truth: each pixel in a shadow on
        water (bool (height, width)). Rays that miss the water plane see the sky (full scale)."""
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
        dn = np.minimum(self.gain * radiance * scale * texture, 2 * FULL_SCALE_DN)
        dn = dn + np.sqrt(dn) * self._rng.standard_normal(dn.shape) + c.read_noise_dn * \
            self._rng.standard_normal(dn.shape)
        image = np.clip(np.round(dn), 0, FULL_SCALE_DN).astype(np.uint16)
        return image.reshape(h, w, -1), truth.reshape(h, w)
