"""DFAA speed (issue target: W_eff + guidance law ≤ 0.5 ms per call) on the narrow family."""

import numpy as np

from dfaa_altitude.core import DfaaCore
from glintguard_common.camera import PAPER_CAMERA
from glintguard_common.state import UAVState
from glintguard_sim.scenario import generate


def test_dfaa_cycle_narrow_channel(benchmark):
    """One DfaaCore tick (W_eff over 200 m ahead, 21 cross-sections, 22 bank shadows + the law)."""
    scenario = generate("narrow", 0)
    core = DfaaCore(scenario.river, PAPER_CAMERA)
    core.on_obstacles(scenario.obstacle_arrays(), 0.0)
    core.on_state(UAVState(0.0, np.append(scenario.river.point_at(250.0), 100.0)))
    cmd = benchmark(core.tick, 0.0)
    assert cmd.active and 20.0 <= cmd.effective_width_m <= 28.0
