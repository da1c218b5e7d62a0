"""Shadows seen through rendered camera images: the renderer and the image segmentation core in one
loop (ROS-free), and their score against the truth.

``ImagePerception.frame`` renders the scenario from a pose (``glintguard_sim.perception.render``) and
segments it (``shadow_predictor.segmentation``) into an observed mask on the shadow predictor's
water grid, as the shadow_camera node (output ``image``) and the shadow_segmenter node do
through ROS. ``survey_iou`` flies the river's centreline and scores every frame's known water
cells against the truth at their centres: IoU = |seen ∩ true| / |seen ∪ true|.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from glintguard_common.superellipsoid import ObstacleArrays
from glintguard_common.vignetting import RadialVignetting
from glintguard_sim.perception.render import ImageRenderer, RenderConfig
from glintguard_sim.perception.shadow_camera import ShadowCamera, ShadowCameraConfig
from glintguard_sim.world.scenario import Scenario
from shadow_predictor.core import PredictorConfig, ShadowPredictorCore
from shadow_predictor.raster import Raster
from shadow_predictor.segmentation import SHADOW, UNKNOWN, ImageShadowCore, Segmentation, SegmentationConfig
from shadow_predictor.sun import SunPosition
from shadow_predictor.tracking import TrackerConfig

PERCEPTIONS = ("world", "camera", "image")


class ImagePerception:
    """The renderer's frames through the segmenter. A lens with a vignetting of its own
    (``RenderConfig.vignetting_polynomial``) is flat-field calibrated first, from its frames of a
    uniform source, unless ``calibrate`` is False (the segmenter then assumes cos⁴). Each frame's
    exposure goes to the segmenter as its metadata unless ``exposure_known`` is False (as through
    ROS, whose Image carries none)."""

    def __init__(self, scenario: Scenario, render: RenderConfig | None = None, calibrate: bool = True,
                 segmentation: SegmentationConfig | None = None, exposure_known: bool = True) -> None:
        self.exposure_known = exposure_known
        self.camera = ShadowCamera(scenario, ShadowCameraConfig(output="image", render=render or RenderConfig()))
        self.renderer = ImageRenderer(self.camera)
        wind_speed, wind_toward = self.renderer.wind
        config = replace(segmentation or SegmentationConfig(), wind_speed_mps=wind_speed,
                         wind_toward_deg=wind_toward, tilt_rad=self.camera.config.tilt_rad)
        if calibrate and self.renderer.config.vignetting_polynomial:
            flat = RadialVignetting.fit(self.renderer.flat_frames())
            config = replace(config, flat_field_polynomial=flat.polynomial, flat_field_centre_px=flat.centre)
        self.core = ImageShadowCore(self.camera.grid, config)

    def frame(self, t: float, position: np.ndarray, yaw: float) -> Segmentation:
        rendered = self.renderer.frame(t, position, yaw)
        return self.core.step(rendered.image, self.renderer.pinhole, position, yaw, self.renderer.sun,
                              rendered.exposure if self.exposure_known else None)


class PredictedShadows:
    """The shadow predictor's obstacles from what ``ObservedShadows`` sees: ``update`` runs one
    predictor cycle at the pose (the caller keeps its 5 Hz cadence), ``at(t)`` moves the latest
    obstacles on to t by their predicted motion. With a camera (``camera``, ``image``) and a DSM
    (the physical family's), the predictor also casts the terrain's shadows from the DSM and the
    sun, as the shadow-predictor node does with a mission's DSM, unless ``terrain`` is False."""

    def __init__(self, scenario: Scenario, perception: str, cycle_s: float, horizon_s: float, sun: SunPosition,
                 terrain: bool = True) -> None:
        self.observed = ObservedShadows(scenario, perception)
        grid = self.observed.grid
        dsm = scenario.world.dsm.resampled(grid, 0.0) if terrain and perception != "world" and scenario.world \
            else None
        self.core = ShadowPredictorCore(grid, dsm, config=PredictorConfig(
            tracker=TrackerConfig(dt=cycle_s), horizon_s=horizon_s))
        self.sun = sun
        self.seen, self.seen_at = ObstacleArrays.from_obstacles([]), 0.0

    def update(self, t: float, position: np.ndarray, yaw: float) -> None:
        if self.observed.perception == "world":
            out = self.core.step(t, self.sun, observed=self.observed.scenario.world.observed_mask(t))
        else:
            self.core.observe(self.observed.frame(t, position, yaw), t)
            out = self.core.step(t, self.sun)
        self.seen, self.seen_at = ObstacleArrays.from_obstacles(out.obstacles), t

    def at(self, t: float) -> ObstacleArrays:
        return self.seen.advanced(t - self.seen_at)


class ObservedShadows:
    """What the shadow predictor observes each cycle (``SimConfig.perception``):

    * ``world``: the whole river's true shadow raster (``PhysicalWorld.observed_mask``; the physical
      family only: the ellipsoid families' planner is given the truth itself, no predictor);
    * ``camera``: the camera footprint's truth, a perfect detector (``ShadowCamera.frame``), as the
      ROS flights' shadow camera: any family;
    * ``image``: the shadows segmented from the rendered frame (``ImagePerception``; physical only).
    """

    def __init__(self, scenario: Scenario, perception: str) -> None:
        if perception not in PERCEPTIONS:
            raise ValueError(f"unknown perception {perception!r}; choose from {PERCEPTIONS}")
        if scenario.world is None and perception != "camera":
            raise ValueError(f"perception {perception!r} needs the physical family's world")
        self.scenario, self.perception = scenario, perception
        self.images = ImagePerception(scenario) if perception == "image" else None
        self.camera = self.images.camera if self.images else ShadowCamera(scenario, ShadowCameraConfig())
        self.grid = scenario.world.water if perception == "world" else self.camera.grid

    def frame(self, t: float, position: np.ndarray, yaw: float) -> Raster:
        """The camera's frame from the pose (int8: −1 unknown, 0 sunlit, 100 shadow; a dropped frame all
        unknown), on the predictor's water grid; ``world`` perception has no frames."""
        if self.perception == "world":
            raise ValueError("world perception observes the whole river, not camera frames")
        frame = self.images.frame(t, position, yaw).frame if self.images else self.camera.frame(t, position, yaw)
        return self.grid.like(np.full(self.grid.shape, UNKNOWN, np.int8) if frame is None else frame)


@dataclass
class Score:
    intersection: int = 0
    union: int = 0
    known: int = 0  # water cells seen
    true_known: int = 0  # of them truly in shadow

    @property
    def iou(self) -> float:
        return self.intersection / self.union if self.union else 1.0

    def add(self, frame: np.ndarray, truth: np.ndarray) -> None:
        """``frame`` (int8) and ``truth`` (bool) over the same cells."""
        known = frame >= 0
        seen, true = frame[known] == SHADOW, truth[known]
        self.intersection += int(np.sum(seen & true))
        self.union += int(np.sum(seen | true))
        self.known += int(known.sum())
        self.true_known += int(true.sum())


def centreline_poses(scenario: Scenario, altitude: float, step_m: float,
                     speed: float = 10.0) -> list[tuple[float, np.ndarray, float]]:
    """(t, position, yaw) every ``step_m`` along the centreline at ``speed``, heading down the river."""
    river, out = scenario.river, []
    for s in np.arange(0.0, river.length, step_m):
        ahead = river.point_at(min(s + 1.0, river.length)) - river.point_at(max(s - 1.0, 0.0))
        p = river.point_at(s)
        out.append((s / speed, np.array([p[0], p[1], altitude]), float(np.arctan2(ahead[1], ahead[0]))))
    return out


def survey_iou(scenario: Scenario, render: RenderConfig | None = None, altitude: float = 100.0,
               step_m: float = 10.0, **perception_options) -> Score:
    """The score of every frame along the centreline (the water cells each frame knows);
    ``perception_options`` go to ``ImagePerception``."""
    perception = ImagePerception(scenario, render, **perception_options)
    xs, ys = perception.camera.grid.centres()
    gx, gy = np.meshgrid(xs, ys)
    centres = np.column_stack((gx.ravel(), gy.ravel()))
    score = Score()
    for t, position, yaw in centreline_poses(scenario, altitude, step_m):
        frame = perception.frame(t, position, yaw).frame.ravel()
        known = frame >= 0
        score.add(frame[known], perception.camera.truth(centres[known], t))
    return score
