"""The compiled MPC cycle loaded before a flight: numba compiles ``ifds_planner.kernel`` on first use (or
loads it from its on-disk cache), which would otherwise delay the first cycle by seconds."""

from __future__ import annotations

import time

import numpy as np

from glintguard_common.river import River
from glintguard_common.state import AltitudeCommand, FlightEnvelope, UAVState
from glintguard_common.superellipsoid import ObstacleArrays, SuperEllipsoid
from ifds_planner.mpc import IfdsMpcPlanner
from ifds_planner.reference import CenterlineField

_WARM: list[float] = []  # the first warm-up's seconds, once per process


def warm_up() -> float:
    """Compile (or load from numba's cache) the kernel and run two cycles, before a flight's first cycle;
    the seconds it took, the first time in this process (later calls return that at once)."""
    if _WARM:
        return _WARM[0]
    t0 = time.perf_counter()
    x = np.arange(0.0, 201.0, 10.0)
    field = CenterlineField(River(np.stack((x, 0 * x), axis=1), np.full(len(x), 40.0)), goal=(200.0, 0.0))
    planner = IfdsMpcPlanner(field, FlightEnvelope())
    obs = ObstacleArrays.from_obstacles([SuperEllipsoid(center=[60.0, 5.0, 80.0], semi_axes=[8.0, 6.0, 55.0])])
    state = UAVState(0.0, [40.0, 0.0, 100.0], [10.0, 0.0, 0.0])
    planner.plan(state, obs)
    planner.plan(state, obs, AltitudeCommand(0.0, 60.0, True))
    _WARM.append(time.perf_counter() - t0)
    return _WARM[0]
