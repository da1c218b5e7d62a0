"""Ctrl-C at arbitrary instants of the compiled nodes' busy cycles (the MPC's and the DFAA's numba
kernels): exit code 0 and no traceback every time. With Python's KeyboardInterrupt, a SIGINT landed
wherever the main thread was: inside a compiled call it came out of numba as a SystemError, inside
rclpy's take_message as pybind11's RuntimeError("Unable to convert call argument") (CI failed so in
the 2nd and 3rd restarts), inside rclpy's Task constructor as a traceback at exit.
``node_params.SigintFlag`` only records the signal, and rclpy's own handler ends the spin."""

from __future__ import annotations

import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 Jazzy (rclpy) is not sourced: make test-ros runs these")

from .graph import NodeProcess, wait_for  # noqa: E402
from .test_nodes import CASES, T, _name, _qos, driver, feed, mission  # noqa: E402, F401 (fixtures)

COMPILED = [c for c in CASES if c.name in ("ifds_planner", "dfaa_altitude")]
RESTARTS = 8


@pytest.mark.parametrize("case", COMPILED, ids=[c.name for c in COMPILED])
def test_sigint_at_any_instant_of_a_compiled_cycle_exits_cleanly(case, driver, mission, feed, tmp_path) -> None:  # noqa: F811
    feed.with_obstacles = True
    rng = np.random.default_rng(7)
    output = case.publishes[0]  # published every cycle: the node is busy
    for k in range(RESTARTS):
        got = driver.collect(T(output.msgtype), _name(output), _qos(output))
        proc = NodeProcess(case.package, case.executable, case.name, tmp_path / f"run{k}.log",
                           {"use_sim_time": "true", "mission_file": str(mission[0])})
        try:
            assert wait_for(lambda got=got: len(got) >= 3, 60.0), f"{case.name} never cycled:\n{proc.log()[-2000:]}"
            time.sleep(float(rng.uniform(0.0, 1.0)))  # a random instant of a cycle
            code, log = proc.interrupt(10.0), proc.log()
        finally:
            proc.kill()
        assert code == 0 and "Traceback" not in log, f"restart {k}: exit code {code}\n{log[-3000:]}"
