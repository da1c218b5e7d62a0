"""The simulated shadow camera as its node runs it, without ROS: the mission clock, the newest pose and each
tick's frame (``glintguard_sim.node`` only converts messages). The mission clock starts at the bridge's first
"commanding" status from the camera's namespace (``clock_start: commanding``), or at start-up; until then
the shadows stay where they are at t = 0."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from glintguard_common.pinhole import Pinhole
from glintguard_common.state import UAVState
from glintguard_sim.perception.render import ImageRenderer
from glintguard_sim.perception.shadow_camera import ShadowCamera, ShadowCameraConfig
from glintguard_sim.world.scenario import Scenario


@dataclass(frozen=True)
class Shot:
    """One tick's output: the observed mask (output "mask"; None when the frame was dropped) or the
    rendered frame and the pinhole it was taken through (output "image")."""

    mask: np.ndarray | None = None
    image: np.ndarray | None = None
    pinhole: Pinhole | None = None


class CameraRuntime:
    def __init__(self, scenario: Scenario, config: ShadowCameraConfig, now: float, namespace: str = "/") -> None:
        self.config = config
        self.camera = ShadowCamera(scenario, config)
        self.renderer = ImageRenderer(self.camera) if config.output == "image" else None
        self.state: UAVState | None = None
        self.mission_start = now if config.clock_start == "startup" else math.nan
        self.bridge_prefix = namespace.rstrip("/") + "/"  # e.g. /uav1/: this UAV's bridge only

    def on_pose(self, state: UAVState) -> None:
        self.state = state

    def on_bridge_status(self, name: str, phase: str, stamp: float) -> bool:
        """A bridge's /diagnostics status; True when it starts the mission clock."""
        if not math.isnan(self.mission_start) or not name.startswith(self.bridge_prefix) or phase != "commanding":
            return False
        self.mission_start = stamp
        return True

    def mission_time(self, now: float) -> float:
        return 0.0 if math.isnan(self.mission_start) else max(now - self.mission_start, 0.0)

    def tick(self, now: float) -> Shot | None:
        """The frame from the newest pose; None without a pose younger than ``pose_timeout_s``. A pose that
        is not finite or below the water is a ValueError."""
        s = self.state
        if s is None or now - s.t > self.config.pose_timeout_s:
            return None
        t = self.mission_time(now)
        if self.renderer is not None:
            return Shot(image=self.renderer.frame(t, s.position, s.yaw).image, pinhole=self.renderer.pinhole)
        return Shot(mask=self.camera.frame(t, s.position, s.yaw))
