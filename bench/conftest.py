"""The benchmarks' targets: a benchmark whose median misses its target fails ``make bench``."""

import pytest


@pytest.fixture
def target(benchmark):
    """``target(seconds)`` after the benchmark ran: fail when its median is above ``seconds``."""

    def check(seconds: float) -> None:
        if benchmark.disabled:  # run as a plain test (no --benchmark-only): nothing was timed
            return
        median = benchmark.stats.stats.median
        assert median <= seconds, f"median {median * 1e3:.3f} ms, target ≤ {seconds * 1e3:.3f} ms"

    return check
