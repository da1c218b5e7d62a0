"""Which tests may run side by side (pytest-xdist, ``--dist loadgroup``; tools/test-all runs them so).

The real-time (``live``) tests mostly wait on sockets and autopilots: they run beside each other and beside
the CPU-bound tests. What cannot be shared stays in one group, run in order on one worker: each real SITL
(one ArduPilot instance 0 and one PX4 per machine: their ports are fixed) and each live module (its
module-scoped flights). Without pytest-xdist the marks are inert.

Hypothesis's per-example deadline is off: the CPU-bound tests run niced beside the real-time ones, and a
slow example is not a failure (speed targets are ``make bench``'s).
"""

from __future__ import annotations

import pytest
from hypothesis import settings

settings.register_profile("glintguard", deadline=None)
settings.load_profile("glintguard")

AUTOPILOTS = ("ardupilot", "px4")


def live_group(item: pytest.Item) -> str:
    """The autopilot a SITL test flies (its ``autopilot``/``vehicle`` parameter), else the test's module."""
    if item.get_closest_marker("sitl"):
        params = getattr(item, "callspec", None)
        flown = [v for v in (params.params.values() if params else ()) if v in AUTOPILOTS]
        if len(flown) != 1:
            raise pytest.UsageError(f"{item.nodeid}: a sitl test names exactly one autopilot among its parameters")
        return f"sitl-{flown[0]}"
    return item.nodeid.split("::", 1)[0]


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if item.get_closest_marker("live"):
            item.add_marker(pytest.mark.xdist_group(live_group(item)))
