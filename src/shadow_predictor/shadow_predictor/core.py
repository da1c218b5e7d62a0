"""The shadow-predictor node core: sun, DSM, clouds and observed masks in → tracked obstacles out.

Each cycle: terrain shadows (recast only when the sun has moved more than ``recast_deg``), cloud
shadows at the cycle's time, and what the camera has observed (``observe``: its frames' latest look
at every cell, ``memory``; or a whole-river mask given to ``step``) are united and cut to the water;
the mask becomes super-ellipsoids (PCA), which update the EKF tracks (with a DSM, the tracks of the
shadows seen drifting also measure the clouds' common drift from the camera's frames, ``drift``:
the DSM tells the terrain's shadows, which stay, from them); the confirmed tracks are the
output, inflated for the planner's horizon, each with its kind (the source with most cells inside
it: terrain, cloud or observed shadow) and covariance. At night everything is shadow: the output
says ``night`` and has no obstacles (there is nothing to observe; the survey is refused then, ``site.SunPlace``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.ndimage import binary_dilation

from glintguard_common.river import River
from glintguard_common.superellipsoid import SuperEllipsoid
from shadow_predictor.drift import Drift, DriftConfig, DriftEstimator
from shadow_predictor.ellipsoids import ExtractionConfig, classify, extract_obstacles
from shadow_predictor.memory import ObservationMemory
from shadow_predictor.raster import Raster
from shadow_predictor.shadows import Cloud, ShadowField, cast_shadows, cloud_shadows, shadows_on_water, water_mask
from shadow_predictor.site import PAPER_SITE
from shadow_predictor.sun import SunPosition
from shadow_predictor.tracking import ShadowTracker, TrackedObstacle, TrackerConfig

DRIFTING = ("observed_shadow", "cloud_shadow")  # the kinds of shadow that drift with the clouds


@dataclass(frozen=True)
class PredictorConfig:
    extraction: ExtractionConfig = field(default_factory=ExtractionConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    horizon_s: float = 2.0  # N·ΔT of the planner
    recast_deg: float = 0.05
    observation_memory_s: float = 2.0  # a camera frame's look at a cell counts this long (shadow_predictor.memory)
    drift: DriftConfig = field(default_factory=DriftConfig)  # the clouds' drift from the frames (with a DSM)

    def __post_init__(self) -> None:
        if self.horizon_s < 0 or self.recast_deg <= 0 or self.observation_memory_s <= 0:
            raise ValueError("horizon_s must be >= 0, recast_deg and observation_memory_s > 0")


@dataclass(frozen=True)
class PredictorOutput:
    t: float
    tracks: list[TrackedObstacle]
    night: bool
    shadow: ShadowField
    drift: Drift | None = None  # the clouds' drift measured from the camera's frames, when known

    @property
    def obstacles(self) -> list[SuperEllipsoid]:
        return [t.obstacle for t in self.tracks]


class ShadowPredictorCore:
    def __init__(self, water: Raster, dsm: Raster | None = None, config: PredictorConfig | None = None) -> None:
        if dsm is not None and not dsm.same_grid(water):
            raise ValueError("the DSM and the water mask must share one grid")
        self.water, self.dsm = water, dsm
        self.config = config or PredictorConfig()
        self.tracker = ShadowTracker(self.config.tracker)
        self._terrain: tuple[SunPosition, ShadowField] | None = None
        self._fits: dict[bytes, list[tuple]] = {}  # the last cycle's ellipses by component
        self.memory = ObservationMemory(water, self.config.observation_memory_s)
        self._observed_any = False
        self.drift = DriftEstimator(water, self.config.drift) if dsm is not None and self.config.drift.enabled \
            else None
        self._fixed: tuple[ShadowField, np.ndarray] | None = None  # terrain field → cells that do not drift

    def observe(self, frame: Raster, t: float) -> None:
        """A camera frame on the water grid (−1 unknown, 0 sunlit, 100 shadow) taken at time t."""
        self.memory.observe(frame, t)
        if self.drift is not None:
            self.drift.observe(frame, t)
        self._observed_any = True

    def _measure_drift(self, t: float, terrain: ShadowField) -> Drift | None:
        """The clouds' drift from the frames (``shadow_predictor.drift``), as a velocity measurement of the
        tracks that are not the terrain's. Land and the terrain's shadow, grown by two cells for the DSM's
        error, are left out of the match: they do not drift."""
        if self._fixed is None or self._fixed[0] is not terrain:
            water = np.asarray(self.water.data, dtype=bool)
            self._fixed = (terrain, ~water | binary_dilation(np.asarray(terrain.mask.data, dtype=bool),
                                                              iterations=2))
        self.drift.measure(self._fixed[1])
        drift = self.drift.drift(t)
        if drift is not None:
            self.tracker.observe_drift(drift.velocity, drift.covariance, DRIFTING)
        return drift

    def _terrain_shadow(self, sun: SunPosition) -> ShadowField | None:
        if self.dsm is None:
            return None
        cached = self._terrain
        if cached is None or max(abs(cached[0].azimuth_deg - sun.azimuth_deg),
                                 abs(cached[0].elevation_deg - sun.elevation_deg)) > self.config.recast_deg:
            self._terrain = (sun, cast_shadows(self.dsm, sun))
        return self._terrain[1]

    def step(self, t: float, sun: SunPosition, clouds: list[Cloud] | None = None,
             observed: Raster | None = None) -> PredictorOutput:
        """One cycle at time t; ``observed`` is a whole-river shadow mask (no unknown cells), as an
        alternative to the frames given to ``observe``."""
        sources: dict[str, ShadowField | Raster] = {"cloud_shadow": cloud_shadows(self.water, clouds or [], sun, t)}
        terrain = self._terrain_shadow(sun)
        if terrain is not None:
            sources["terrain_shadow"] = terrain
        if observed is None and self._observed_any:
            observed = self.memory.mask(t)
        if observed is not None:
            sources["observed_shadow"] = observed
        shadow = shadows_on_water(self.water, *sources.values())
        if shadow.night:
            return PredictorOutput(t, [], True, shadow)
        detections = extract_obstacles(shadow.mask, self.config.extraction, cache=self._fits)
        kinds = classify({k: shadows_on_water(self.water, v).mask for k, v in sources.items()}, detections)
        self.tracker.step(detections, kinds)
        drift = self._measure_drift(t, terrain) if self.drift is not None and terrain is not None else None
        return PredictorOutput(t, self.tracker.predicted_tracks(self.config.horizon_s), False, shadow, drift)


@dataclass(frozen=True)
class PredictorNodeConfig:
    """The shadow-predictor node's parameters (glintguard_bringup/config/shadow_predictor.yaml)."""

    mission_file: str = ""  # mission JSON with the river; a geographic one's site gives the place and the DSM
    dsm_file: str = ""  # DSM: a GeoTIFF (with rasterio) or .npz with data, origin, cell; "" = no terrain
    latitude: float = PAPER_SITE.lat  # the place of a mission without a site (the generated families) [deg]
    longitude: float = PAPER_SITE.lon
    site_altitude_m: float = PAPER_SITE.alt_amsl
    grid_cell_m: float = 2.0  # the water grid, when no DSM gives one
    rate_hz: float = 5.0
    time_offset_s: float = 0.0  # added to the node's clock to get the UTC instant of the sun (sim time)
    predictor: PredictorConfig = field(default_factory=lambda: PredictorConfig(tracker=TrackerConfig(dt=0.2)))

    def __post_init__(self) -> None:
        if abs(self.predictor.tracker.dt * self.rate_hz - 1.0) > 1e-6:
            raise ValueError("predictor.tracker.dt must be 1 / rate_hz (the EKF's time step is the node's period)")
        if not (-90 <= self.latitude <= 90 and -180 <= self.longitude <= 180):
            raise ValueError("latitude/longitude out of range")
        if self.grid_cell_m <= 0 or self.rate_hz <= 0:
            raise ValueError("grid_cell_m and rate_hz must be positive")


def load_dsm(path: str) -> Raster:
    if path.endswith((".tif", ".tiff")):
        return Raster.from_geotiff(path)
    with np.load(path) as npz:
        return Raster(np.asarray(npz["data"], dtype=float), tuple(np.asarray(npz["origin"], dtype=float)),
                      float(npz["cell"]))


def water_grid(river: River, cell_m: float, dsm: Raster | None = None) -> Raster:
    """The water mask on the DSM's grid when there is one, else on the river's bounding box plus
    150 m at ``cell_m`` (the grid of every observed mask: the simulated camera builds it here too)."""
    if dsm is None:
        lo = river.centerline.min(axis=0) - 150.0
        n = np.ceil((river.centerline.max(axis=0) + 150.0 - lo) / cell_m).astype(int)
        dsm = Raster(np.zeros((n[1], n[0])), (float(lo[0]), float(lo[1])), cell_m)
    return water_mask(dsm, river)


def mission_dsm(mission_file: str) -> Raster | None:
    """The DSM a geographic mission carries (heights above the water, its own grid), or None."""
    try:
        d = json.loads(Path(mission_file).read_text())
        if "site" not in d or "world" not in d:
            return None
        w = d["world"]
        return Raster(np.array(w["dsm_m"], dtype=float), tuple(w["grid"]["origin"]), float(w["grid"]["cell_m"]))
    except (OSError, KeyError, TypeError, ValueError) as err:
        raise ValueError(f"{mission_file}: not a mission file with a valid world ({err})") from err


def build_predictor_core(cfg: PredictorNodeConfig, river: River | None = None) -> ShadowPredictorCore:
    """On the water grid of ``water_grid``; the terrain from ``dsm_file``, else from a geographic mission's
    own DSM sampled onto that grid (nearest cell: the two grids share the 2 m cell)."""
    river = river or River.from_mission(cfg.mission_file)
    dsm = load_dsm(cfg.dsm_file) if cfg.dsm_file else None
    water = water_grid(river, cfg.grid_cell_m, dsm)
    carried = mission_dsm(cfg.mission_file) if dsm is None and cfg.mission_file else None
    if carried is not None:
        dsm = carried.resampled(water, 0.0)
    return ShadowPredictorCore(water, dsm, cfg.predictor)
