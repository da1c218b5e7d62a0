"""DFAA speed (issue target: W_eff + guidance law ≤ 0.5 ms per call) on the narrow family, with the
compiled cross-sections (the default) and their numpy reference."""

from dataclasses import replace

import numpy as np
import pytest

from dfaa_altitude.core import DfaaCore, DfaaCoreConfig
from dfaa_altitude.kernel import warm_up
from glintguard_common.camera import PAPER_CAMERA
from glintguard_common.state import UAVState
from glintguard_sim.world.scenario import generate


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_dfaa_cycle_narrow_channel(benchmark, target, compiled):
    """One DfaaCore tick (W_eff over 200 m ahead, 21 cross-sections, 22 bank shadows + the law)."""
    warm_up()
    scenario = generate("narrow", 0)
    config = DfaaCoreConfig()
    core = DfaaCore(scenario.river, PAPER_CAMERA, replace(config, width=replace(config.width, compiled=compiled)))
    core.on_obstacles(scenario.obstacle_arrays(), 0.0)
    core.on_state(UAVState(0.0, np.append(scenario.river.point_at(250.0), 100.0)))
    cmd = benchmark(core.tick, 0.0)
    assert cmd.active and 20.0 <= cmd.effective_width_m <= 28.0
    if compiled:
        target(0.5e-3)
