"""The simulation's ground truth behind one interface: where the shadows are, where the water is, the sun and
the wind (what the planners never see; they perceive). Two kinds: the super-ellipsoid obstacles of the
generated families (sparse, dense, narrow; ``EllipsoidTruth``) and the raster world of the physical family
and of imported sites (``glintguard_sim.world.physical.PhysicalWorld``). ``truth_of`` gives a scenario's."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Protocol

import numpy as np

from glintguard_common.river import River
from glintguard_common.superellipsoid import ObstacleArrays
from glintguard_sim.world import metrics
from glintguard_sim.world.coverage import shadow_mask
from glintguard_sim.world.scenario import Scenario
from shadow_predictor.core import water_grid
from shadow_predictor.raster import Raster
from shadow_predictor.sun import SunPosition

DEFAULT_SUN = SunPosition(180.0, 60.0)  # for a world without a sun of its own (the ellipsoid families)
DEFAULT_WIND = (3.0, 0.0)  # [m/s], toward [deg from north]: a light breeze for the glint model


class Truth(Protocol):
    @property
    def sun(self) -> SunPosition: ...

    @property
    def wind(self) -> tuple[float, float]: ...  # speed at 10 m [m/s], toward [deg clockwise from north]

    def in_shadow(self, xy: np.ndarray, t: float) -> np.ndarray:
        """(n, 2) points → True where they lie in a shadow obstacle at mission time t."""
        ...

    def shaded(self, xy: np.ndarray, t: float) -> np.ndarray:
        """(n, 2) points → True where the ground or the water there is in shadow (what a camera sees dark)."""
        ...

    def on_water(self, xy: np.ndarray) -> np.ndarray: ...

    def flight(self, positions: np.ndarray, times: np.ndarray) -> tuple[bool, float]:
        """(collided, min distance to a shadow) of a flown track (docs/metrics.md)."""
        ...


@dataclass(frozen=True, eq=False)
class EllipsoidTruth:
    """Moving super-ellipsoid shadows over a river; the water is the river's grid at ``cell_m``."""

    obstacles: ObstacleArrays
    river: River
    cell_m: float = 2.0
    sun: SunPosition = DEFAULT_SUN
    wind: tuple[float, float] = DEFAULT_WIND

    @cached_property
    def water(self) -> Raster:
        return water_grid(self.river, self.cell_m)

    def in_shadow(self, xy: np.ndarray, t: float) -> np.ndarray:
        return shadow_mask(xy[None], np.array([t]), self.obstacles)[0]

    def shaded(self, xy: np.ndarray, t: float) -> np.ndarray:
        return self.in_shadow(xy, t)  # the obstacles are the only shadows, over land too

    def on_water(self, xy: np.ndarray) -> np.ndarray:
        return self.water.sample(xy, False)

    def flight(self, positions: np.ndarray, times: np.ndarray) -> tuple[bool, float]:
        gam = metrics.true_gammas(positions, times, self.obstacles)
        return bool(gam.size and np.any(gam <= 1.0)), metrics.min_obstacle_distance(positions, times,
                                                                                    self.obstacles)


def truth_of(scenario: Scenario, water_cell_m: float = 2.0) -> Truth:
    """The scenario's raster world, or its obstacles over a water grid of ``water_cell_m``."""
    if scenario.world is not None:
        return scenario.world
    return EllipsoidTruth(scenario.obstacle_arrays(), scenario.river, water_cell_m)
