"""The suite's onboard footprint (issue targets): resident memory ≤ 400 MB (VmRSS summed over the launch's
processes, the simulated camera left out) and ≤ 0.15 of a core, in one process (``one_process:=true``),
here and inside the image; start-up to the first setpoint reported. The multi-process suite is measured
too, for the comparison (no target). Run by ``make bench`` under ROS 2 (tools/ros-test), not named
test_*.py: the core benchmarks' collection has no rclpy. Results: out/footprint/<where>_<layout>.json, which
docs/data/footprint keeps (docs/containers.md's table, checked by tests/test_docs_containers.py)."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros
RSS_MB = 400.0
CPU_CORES = 0.15
RESULTS = Path(os.environ.get("GLINTGUARD_FOOTPRINT_OUT", "out/footprint"))


def footprint(where: str, one_process: bool, out: Path) -> dict:
    args = ["--one-process"] if one_process else []
    if where == "host":
        cmd = ["ros2", "run", "glintguard_bringup", "glintguard_footprint", *args, "--out", str(out)]
    else:
        image = os.environ.get("GLINTGUARD_IMAGE", "")
        if not image:
            pytest.skip("GLINTGUARD_IMAGE is not set (make bench sets it when the image glintguard:jazzy exists)")
        domain = os.environ.get("ROS_DOMAIN_ID", "0")
        cmd = ["docker", "run", "--rm", "--network", "host", "-e", f"ROS_DOMAIN_ID={domain}", image,
               "ros2", "run", "glintguard_bringup", "glintguard_footprint", *args, "--out", "/tmp/footprint"]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    result = json.loads(run.stdout.splitlines()[0])
    out.mkdir(parents=True, exist_ok=True)
    (out.parent / f"{out.name}.json").write_text(json.dumps(result, indent=1))  # docs/data/footprint's form
    print(f"{where}, one process {one_process}: {result}\n" + "\n".join(run.stdout.splitlines()[1:]))
    return result


@pytest.mark.parametrize("where", ["host", "image"])
def test_the_one_process_suite_fits_a_companion_computer(where: str) -> None:
    result = footprint(where, True, RESULTS / f"{where}_one_process")
    assert result["rss_mb"] <= RSS_MB, result
    assert result["cpu_cores"] <= CPU_CORES, result


def test_the_suite_in_a_process_per_node_for_comparison() -> None:
    result = footprint("host", False, RESULTS / "host_process_per_node")
    assert result["first_setpoint_s"] > 0
