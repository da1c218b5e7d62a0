import numpy as np
import pytest

from glintguard_common.river import River
from glintguard_sim.world.scenario import Scenario


@pytest.fixture
def straight_scenario():
    """A factory: a 600 m straight river along +x, 120 m wide, from x = 0 to 600 at 100 m, with the
    given obstacles."""
    def make(obstacles=()) -> Scenario:
        x = np.linspace(0.0, 600.0, 61)
        river = River(np.column_stack((x, np.zeros_like(x))), np.full_like(x, 60.0))
        return Scenario("sparse", 0, river, tuple(obstacles), np.array([0.0, 0.0, 100.0]),
                        np.array([600.0, 0.0, 100.0]), 15.0, 100.0, 100.0)
    return make
