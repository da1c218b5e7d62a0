"""Compiling changed no campaign number (issue 11): the rows of runs.csv from the compiled kernels (the
planner's cycle, DFAA's width, the coverage's shadow mask) equal those of their numpy references,
flight for flight, except the step times. Equal within 1e-9 (relative), not to the bit: the compiled
planner's arithmetic differs from numpy's at rounding level (``test_compiled_planner.py``), and so do
the flown trajectories, by about 1e-15; outcomes (success, collision, goal) are equal exactly."""

from dataclasses import replace

import pytest

from glintguard_sim.experiments.campaign import Job, run_seed
from glintguard_sim.flight.closed_loop import ALGORITHMS, SimConfig

pytestmark = pytest.mark.campaign

STEP_TIMES = ("mean_step_ms", "p95_step_ms")


@pytest.mark.parametrize("family, seed", [("dense", 2), ("narrow", 1)])
def test_the_compiled_kernels_fly_the_reference_flights(family, seed):
    job = Job(family, seed, ALGORITHMS, SimConfig())
    numpy_only = job.config.reference()
    assert not (numpy_only.mpc.compiled or numpy_only.dfaa_config.width.compiled or numpy_only.compiled_coverage)
    fast, reference = run_seed(job), run_seed(replace(job, config=numpy_only))
    for a, b in zip(fast.rows, reference.rows, strict=True):
        exact = [k for k, v in b.items() if not isinstance(v, float)]  # names, seed, outcomes, counts
        assert [a[k] for k in exact] == [b[k] for k in exact]
        numbers = [k for k in b if k not in exact and k not in STEP_TIMES]
        assert [a[k] for k in numbers] == pytest.approx([b[k] for k in numbers], rel=1e-9, abs=1e-12)
