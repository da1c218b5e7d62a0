import numpy as np
import pytest

from glintguard_common.river import River


@pytest.fixture
def straight_river() -> River:
    """A 600 m straight river along +x, 100 m wide."""
    x = np.arange(0.0, 601.0, 2.0)
    return River(np.stack((x, np.zeros_like(x)), axis=1), np.full(len(x), 50.0))
