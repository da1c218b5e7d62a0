"""A geographic mission's two legs in one planner core: a transit from wherever the vehicle took off
to the survey's start, then the survey.

The vehicle of a geographic mission takes off on the bank, not at the river's start. The first state
decides: farther than ``radius_m`` from the start, the transit leg is a straight corridor
(``TRANSIT_HALF_WIDTH_M`` either side) from that position to the start, flown by the same IFDS+MPC
planner towards the start at the survey altitude, with the same obstacles (over land no shadow
counts: only shadowed water is an obstacle) and without altitude commands (DFAA's width is the
survey river's); within ``radius_m`` of the start the survey leg takes over for the rest of the
flight. Same interface as ``PlannerCore``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from glintguard_common.river import River
from glintguard_common.state import AltitudeCommand, UAVState
from glintguard_common.superellipsoid import ObstacleArrays
from ifds_planner.mpc import MPCConfig
from ifds_planner.plan import PlanResult


class Leg(Protocol):
    """What a leg's planner offers: ``ifds_planner.core.PlannerCore``'s interface, which LegPlanner offers too."""

    def on_state(self, state: UAVState) -> None: ...

    def on_obstacles(self, obstacles: ObstacleArrays, stamp: float) -> None: ...

    def on_altitude(self, command: AltitudeCommand | None) -> None: ...

    def input_stamps(self) -> tuple[float, float, float]: ...

    def retune(self, mpc: MPCConfig) -> None: ...

    def tick(self, now: float) -> PlanResult | None: ...

TRANSIT_HALF_WIDTH_M = 25.0
TRANSIT_SPACING_M = 2.0
ARRIVAL_M = 10.0  # the transit is over this close to the survey's start


def transit_river(from_xy: np.ndarray, to_xy: np.ndarray) -> River:
    """The straight corridor from ``from_xy`` to ``to_xy``, vertices every 2 m."""
    length = float(np.linalg.norm(np.subtract(to_xy, from_xy)))
    s = np.linspace(0.0, 1.0, max(int(np.ceil(length / TRANSIT_SPACING_M)), 1) + 1)[:, None]
    line = np.asarray(from_xy, float) + s * (np.asarray(to_xy, float) - from_xy)
    return River(line, np.full(len(line), TRANSIT_HALF_WIDTH_M))


class LegPlanner:
    """The transit core (made on the first state when the vehicle is far from the start), then the survey
    core; each call goes to the leg being flown."""

    def __init__(self, make_core: Callable[[River, tuple[float, float]], Leg], survey: River,
                 goal: tuple[float, float], start_xy: np.ndarray, radius_m: float, log=print) -> None:
        self.make_core, self.start, self.radius, self.log = make_core, np.asarray(start_xy, float), radius_m, log
        self.survey = make_core(survey, goal)
        self.core: Leg | None = None
        self.leg = "waiting"  # until the first state: "transit" or "survey"
        self._obstacles: tuple[ObstacleArrays, float] | None = None
        self._mpc: MPCConfig | None = None  # a retune before the transit core exists applies to it too

    def on_state(self, state: UAVState) -> None:
        far = float(np.linalg.norm(state.position[:2] - self.start))
        if self.core is None:
            if far > self.radius:
                self.core, self.leg = self.make_core(transit_river(state.position[:2], self.start),
                                                     (float(self.start[0]), float(self.start[1]))), "transit"
                if self._mpc is not None:
                    self.core.retune(self._mpc)
                self.log(f"transit: {far:.0f} m to the survey's start")
            else:
                self.core, self.leg = self.survey, "survey"
            if self._obstacles is not None:
                self.core.on_obstacles(*self._obstacles)
        elif self.leg == "transit" and far <= self.radius:
            self.core, self.leg = self.survey, "survey"
            self.log("at the survey's start: survey")
            if self._obstacles is not None:
                self.core.on_obstacles(*self._obstacles)
        self.core.on_state(state)

    def on_obstacles(self, obstacles: ObstacleArrays, stamp: float) -> None:
        self._obstacles = (obstacles, stamp)
        if self.core is not None:
            self.core.on_obstacles(obstacles, stamp)

    def on_altitude(self, command: AltitudeCommand | None) -> None:
        if self.leg == "survey":
            self.core.on_altitude(command)

    def input_stamps(self) -> tuple[float, float, float]:
        return (self.core or self.survey).input_stamps()

    def retune(self, mpc: MPCConfig) -> None:
        self._mpc = mpc
        for core in {id(c): c for c in (self.core, self.survey) if c is not None}.values():
            core.retune(mpc)

    def tick(self, now: float) -> PlanResult | None:
        return None if self.core is None else self.core.tick(now)
