"""The shadow-segmenter node core: camera frames + camera info + UAV pose → observed masks (ROS-free).

``on_image`` segments one frame (``shadow_predictor.segmentation``) with the newest camera info
and the pose at the frame's stamp (``glintguard_common.pose_history``: interpolated between the
odometry around it, so a frame processed late is still projected from where it was taken), when the
odometry reaches within ``pose_timeout_s`` of the frame (else a ValueError says why: the node drops
the frame and warns, it never guesses a pose). The sun for
the glint model is the frame stamp's (+ ``time_offset_s``, as the predictor's), recomputed every
``sun_refresh_s``: it moves 0.04° in 10 s, and pvlib's SPA takes ~40 ms.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import UTC, datetime

import numpy as np

from glintguard_common.pinhole import Pinhole
from glintguard_common.pose_history import PoseHistory
from glintguard_common.river import River
from shadow_predictor.core import water_grid
from shadow_predictor.segmentation import ImageShadowCore, Segmentation, SegmentationConfig
from shadow_predictor.site import SunPlace
from shadow_predictor.sun import SunPosition


@dataclass(frozen=True)
class SegmenterNodeConfig:
    """The shadow segmenter node's parameters (glintguard_bringup/config/shadow_segmenter.yaml)."""

    mission_file: str = ""  # mission JSON with the river (the water grid, as the predictor's)
    grid_cell_m: float = 2.0  # must be the shadow predictor's
    latitude: float = 30.5  # the place of a mission without a site (a geographic mission's is its own) [deg]
    longitude: float = 114.3
    site_altitude_m: float = 20.0
    time_offset_s: float = 0.0  # added to the frame stamps to get the sun's UTC instant
    pose_timeout_s: float = 0.3  # the newest pose's stamp may differ this much from a frame's
    sun_refresh_s: float = 10.0
    segmentation: SegmentationConfig = field(default_factory=SegmentationConfig)

    def __post_init__(self) -> None:
        if not (-90 <= self.latitude <= 90 and -180 <= self.longitude <= 180):
            raise ValueError("latitude/longitude out of range")
        if self.grid_cell_m <= 0 or self.pose_timeout_s <= 0 or self.sun_refresh_s <= 0:
            raise ValueError("grid_cell_m, pose_timeout_s and sun_refresh_s must be positive")


class SegmenterNodeCore:
    def __init__(self, config: SegmenterNodeConfig, river: River | None = None) -> None:
        self.config = config
        self.core = ImageShadowCore(water_grid(river or River.from_mission(config.mission_file), config.grid_cell_m),
                                    config.segmentation)
        self.pinhole: Pinhole | None = None
        self.poses = PoseHistory()
        self.place = SunPlace.of_mission(config.mission_file, config.latitude, config.longitude,
                                         config.site_altitude_m)
        self._sun: tuple[float, SunPosition] | None = None

    def on_camera_info(self, pinhole: Pinhole) -> None:
        self.pinhole = pinhole

    def on_pose(self, t: float, position: np.ndarray, yaw: float) -> None:
        self.poses.add(t, position, yaw)

    def sun(self, t: float) -> SunPosition:
        c = self.config
        if self._sun is None or abs(t - self._sun[0]) > c.sun_refresh_s:
            when = datetime.fromtimestamp(t + c.time_offset_s, tz=UTC)
            self._sun = (t, self.place.sun(when))
        return self._sun[1]

    def on_image(self, t: float, image: np.ndarray) -> Segmentation:
        """The frame stamped t → its segmentation; ValueError without camera info or a recent pose."""
        if self.pinhole is None:
            raise ValueError("no camera info yet")
        pose = self.poses.at(t, self.config.pose_timeout_s)
        if pose is None:
            newest = self.poses.newest_t
            age = "none" if newest is None else f"{t - newest:+.2f} s"
            raise ValueError(f"no pose within {self.config.pose_timeout_s} s of the frame (newest: {age})")
        position, yaw = pose
        return self.core.step(image, self.pinhole, position, yaw, self.sun(t))
