"""A simulated shadow camera: what a perfect shadow detector on the UAV's camera would report (ROS-free).

A frame at mission time t from the pose (x, y, h, yaw) is an occupancy grid on the shadow
predictor's water grid (``shadow_predictor.core.water_grid``, the same construction from the
same mission file and cell size):
* −1 (unknown) outside the camera footprint (``Camera.footprint_polygon``, nadir or tilted);
* 100 where a cell centre inside it is in a true shadow, 0 elsewhere inside it.
The truth is the mission's own: the super-ellipsoids' horizontal sections at t
(``coverage.shadow_mask``), or the raster world of the ``physical`` family (``in_shadow``).
Optional defects: each observed cell flipped with ``flip_probability`` (false and missed
shadow pixels) and whole frames dropped with ``drop_probability``, from a seeded generator.
With ``output: image`` the node publishes rendered camera frames instead
(``glintguard_sim.perception.render``), for the shadow segmenter to read.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from matplotlib.path import Path

from glintguard_common.camera import CAMERAS, Camera
from glintguard_sim.perception.render import RenderConfig
from glintguard_sim.world.scenario import Scenario
from glintguard_sim.world.truth import Truth, truth_of
from shadow_predictor.core import water_grid
from shadow_predictor.raster import Raster

UNKNOWN, FREE, SHADOW = -1, 0, 100


@dataclass(frozen=True)
class ShadowCameraConfig:
    """The shadow camera node's parameters (glintguard_bringup/config/shadow_camera.yaml)."""

    mission_file: str = ""  # the scenario JSON: river and true shadows
    camera: str = "paper"  # glintguard_common.camera.CAMERAS
    tilt_rad: float = 0.0  # optical axis pitched forward from nadir
    rate_hz: float = 5.0  # frame rate
    grid_cell_m: float = 2.0  # must be the shadow predictor's grid_cell_m
    flip_probability: float = 0.0  # per observed cell
    drop_probability: float = 0.0  # per frame
    seed: int = 0
    pose_timeout_s: float = 0.5  # no frame from an older pose
    clock_start: str = "commanding"  # mission t = 0: the bridge's first "commanding", or "startup"
    output: str = "mask"  # "mask": a perfect detector's grid; "image": rendered multispectral frames
    render: RenderConfig = field(default_factory=RenderConfig)  # the frames of output "image"

    def __post_init__(self) -> None:
        if self.camera not in CAMERAS:
            raise ValueError(f"unknown camera {self.camera!r}; choose from {sorted(CAMERAS)}")
        if not (0.0 <= self.flip_probability <= 1.0 and 0.0 <= self.drop_probability <= 1.0):
            raise ValueError("flip_probability and drop_probability must lie in [0, 1]")
        if not (0.0 <= self.tilt_rad < np.pi / 2):
            raise ValueError(f"tilt_rad must lie in [0, π/2), got {self.tilt_rad}")
        if self.rate_hz <= 0 or self.grid_cell_m <= 0 or self.pose_timeout_s <= 0:
            raise ValueError("rate_hz, grid_cell_m and pose_timeout_s must be positive")
        if self.output not in ("mask", "image"):
            raise ValueError(f"output must be mask or image, got {self.output!r}")
        if self.clock_start not in ("commanding", "startup"):
            raise ValueError(f"clock_start must be commanding or startup, got {self.clock_start!r}")


class ShadowCamera:
    def __init__(self, scenario: Scenario, config: ShadowCameraConfig) -> None:
        self.scenario, self.config = scenario, config
        self.camera: Camera = CAMERAS[config.camera]
        self.grid: Raster = water_grid(scenario.river, config.grid_cell_m)
        self._xs, self._ys = self.grid.centres()
        self.world: Truth = truth_of(scenario, config.grid_cell_m)  # the ellipsoids' water: this grid's cells
        self._rng = np.random.default_rng(config.seed)

    def footprint(self, position: np.ndarray, yaw: float) -> np.ndarray:
        return self.camera.footprint_polygon(position, yaw, self.config.tilt_rad)

    def truth(self, xy: np.ndarray, t: float) -> np.ndarray:
        """(n, 2) points → True where they lie in a true shadow at mission time t."""
        return self.world.in_shadow(xy, t)

    def frame(self, t: float, position: np.ndarray, yaw: float) -> np.ndarray | None:
        """The int8 (rows, cols) frame at mission time t, or None when the frame is dropped.
        A pose below the water or not finite is a ValueError."""
        if not (np.all(np.isfinite(position)) and np.isfinite(yaw)):
            raise ValueError("camera pose is not finite")
        if self._rng.random() < self.config.drop_probability:
            return None
        polygon = self.footprint(np.asarray(position, dtype=float), float(yaw))
        out = np.full(self.grid.shape, UNKNOWN, dtype=np.int8)
        lo, hi = polygon.min(axis=0), polygon.max(axis=0)
        cols = np.nonzero((self._xs >= lo[0]) & (self._xs <= hi[0]))[0]
        rows = np.nonzero((self._ys >= lo[1]) & (self._ys <= hi[1]))[0]
        if len(cols) == 0 or len(rows) == 0:
            return out
        gx, gy = np.meshgrid(self._xs[cols], self._ys[rows])
        pts = np.column_stack((gx.ravel(), gy.ravel()))
        seen = Path(polygon).contains_points(pts)
        shadow = self.truth(pts[seen], t)
        if self.config.flip_probability > 0:
            shadow ^= self._rng.random(len(shadow)) < self.config.flip_probability
        window = np.full(len(pts), UNKNOWN, dtype=np.int8)
        window[seen] = np.where(shadow, SHADOW, FREE)
        out[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1] = window.reshape(len(rows), len(cols))
        return out
