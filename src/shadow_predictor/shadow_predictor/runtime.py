"""The shadow predictor as its node runs it, without ROS: the core on the mission's water grid, the sun at the
site for the node's clock, and what each tick publishes. The node (``shadow_predictor.node``) only converts
messages, so a recorded stream of observed masks can be run through exactly this."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime

import numpy as np

from glintguard_common.geodesy import GeoPoint
from glintguard_common.river import River
from glintguard_common.superellipsoid import ObstacleArrays
from shadow_predictor.core import PredictorNodeConfig, build_predictor_core
from shadow_predictor.drift import Drift
from shadow_predictor.raster import Raster
from shadow_predictor.site import Site, SunPlace


@dataclass(frozen=True)
class PredictorTick:
    obstacles: ObstacleArrays  # the tracked shadows, predicted from this instant
    kinds: list[str]  # each one's source (e.g. "observed_shadow")
    covariance: np.ndarray  # (K, 3, 3): each track's horizontal position covariance (the vertical left 0)
    refusal: str  # why the survey cannot be flown at this instant ("" when it can)
    drift: Drift | None = None  # the clouds' drift from the camera's frames (shadow_predictor.drift)


class PredictorRuntime:
    """The place is a geographic mission's site (its DSM too), else ``latitude``/``longitude``."""

    def __init__(self, config: PredictorNodeConfig, river: River | None = None) -> None:
        self.config = config
        self.core = build_predictor_core(config, river)
        self.site = Site.from_mission(config.mission_file) if config.mission_file else None
        self.place = self.site.place if self.site else SunPlace(
            GeoPoint(config.latitude, config.longitude, config.site_altitude_m))

    def on_mask(self, frame: Raster, stamp: float) -> None:
        """An observed mask (−1 unknown, 0 sunlit, 100 shadow) on the water grid, taken at ``stamp``; a
        mask on another grid is a ValueError."""
        self.core.observe(frame, stamp)

    def tick(self, t: float) -> PredictorTick:
        """The prediction at clock time t (+ ``time_offset_s``: the sun's UTC instant); a ValueError when
        there is nothing to predict with (a naive time, a grid mismatch): the node skips that cycle."""
        when = datetime.fromtimestamp(t + self.config.time_offset_s, tz=UTC)
        out = self.core.step(t, self.place.sun(when))
        cov = np.zeros((len(out.tracks), 3, 3))
        for k, tr in enumerate(out.tracks):
            cov[k, :2, :2] = tr.covariance[:2, :2]
        return PredictorTick(ObstacleArrays.from_obstacles(out.obstacles), [tr.kind for tr in out.tracks], cov,
                             self.place.refusal(when), out.drift)
