"""A flight across containers: the suite (``one_process:=true``, the simulated shadow camera on) in one
container of the image, the vehicle in another (the MAVLink vehicle simulator, or with
GLINTGUARD_CONTAINER_AUTOPILOT=ardupilot the real ArduPilot Copter SITL of ../shared/sitl, mounted
read-only), and the listener here on the host: DDS (Cyclone on loopback) across the container boundary
on the host network, as on a UAV whose companion computer runs the image.

Opt-in (not named test_*.py): tools/container-test collects it after ``make image``, with GLINTGUARD_IMAGE
naming the image."""

from __future__ import annotations

import json
import os
import subprocess
import time
import uuid
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy", reason="ROS 2 Jazzy (rclpy) is not sourced: make test-ros runs these")

from glintguard_common import topics  # noqa: E402
from glintguard_sim.live import sitl  # noqa: E402
from glintguard_sim.world import metrics  # noqa: E402
from glintguard_sim.world.scenario import generate  # noqa: E402

from .flight import ENGAGE_S, SUN_UTC, full, listen, rate_hz  # noqa: E402

IMAGE = os.environ.get("GLINTGUARD_IMAGE", "")
AUTOPILOT = os.environ.get("GLINTGUARD_CONTAINER_AUTOPILOT", "vehicle-sim")
PORT = 14591
SEED = 3


def docker(*args: str, check: bool = True, timeout: float = 300.0, stderr: bool = False) -> str:
    """``docker ARGS``' stdout (``stderr``: its stderr, where ``docker logs`` puts a container's)."""
    run = subprocess.run(["docker", *args], capture_output=True, text=True, timeout=timeout)
    if check and run.returncode != 0:
        raise RuntimeError(f"docker {' '.join(args[:3])} ...: {run.stderr[-2000:]}")
    return run.stderr if stderr else run.stdout


def detached(name: str, *args: str) -> str:
    """``docker run -d --name NAME`` on the host network in this ROS domain, with ``args`` (options, the
    image, its command); its name. One that does not start is removed here, not left behind: with the
    vfs driver every container holds two copies of the image."""
    domain = os.environ.get("ROS_DOMAIN_ID", "0")
    try:
        docker("run", "-d", "--name", name, "--network", "host", "-e", f"ROS_DOMAIN_ID={domain}", *args)
    except RuntimeError:
        docker("rm", "-f", name, check=False, timeout=120.0)
        raise
    return name


def container(name: str, data: Path, command: list[str], mounts: tuple[str, ...] = ()) -> str:
    """A detached container of the image, /data = ``data``; its name."""
    return detached(name, *[a for m in (f"{data}:/data", *mounts) for a in ("-v", m)], IMAGE, *command)


def vehicle_command() -> tuple[list[str], tuple[str, ...], str]:
    """(command, mounts, the suite's connection URL) of the vehicle's container (ArduPilot either way:
    the simulator flies ArduPilot's behaviour and calibrated response)."""
    if AUTOPILOT == "ardupilot":
        # run-sitl returns once the SITL listens; the container then lives as long as the SITL does
        cmd = ["bash", "-c", "/sitl/ardupilot/run-sitl /data/sitl > /data/run-sitl.log && "
               "while kill -0 $(cat /data/sitl/sitl.pid) 2> /dev/null; do sleep 1; done"]
        return cmd, (f"{sitl.sitl_dir()}:/sitl:ro",), "tcp:127.0.0.1:5760"
    cmd = ["glintguard", "vehicle-sim", "--listen", f"udpin:127.0.0.1:{PORT}", "--autopilot", "ardupilot",
           "--boot-s", "2", "--target-log", "/data/targets.csv"]
    return cmd, (), f"udpout:127.0.0.1:{PORT}"


def test_the_containerised_suite_flies_a_dense_mission_seen_from_the_host(tmp_path) -> None:
    if not IMAGE:
        pytest.skip("GLINTGUARD_IMAGE is not set: tools/container-test builds the image and sets it")
    if AUTOPILOT == "ardupilot" and sitl.available()["ardupilot"]:
        pytest.skip(f"no ArduPilot SITL here: {sitl.available()['ardupilot']}")
    data = tmp_path / "data"
    data.mkdir()
    data.chmod(0o777)  # the image's user (uid 1000) writes its logs and bag here
    scenario = generate("dense", SEED)
    scenario.save(data / "mission.json")
    tag = uuid.uuid4().hex[:8]
    cmd, mounts, url = vehicle_command()
    names = []
    try:
        started = time.monotonic()
        names.append(container(f"glintguard-vehicle-{tag}", data, cmd, mounts))
        names.append(container(f"glintguard-suite-{tag}", data, [
            "ros2", "launch", "glintguard_bringup", "glintguard.launch.py", "mission_file:=/data/mission.json",
            "autopilot:=ardupilot", f"connection_url:={url}", "allow_arming:=true", "sim_camera:=true",
            f"sun_utc:={SUN_UTC}", "one_process:=true"]))
        heard = listen(scenario, ENGAGE_S + 60.0 + scenario.time_limit,
                       collect=(topics.OBSERVED_MASK, topics.OBSTACLES))
        containers_s = time.monotonic() - started
        logs = {n: docker("logs", n, check=False) + docker("logs", n, check=False, stderr=True) for n in names}
    finally:
        for n in names:
            docker("rm", "-f", n, check=False, timeout=120.0)
    for n, text in logs.items():
        (tmp_path / f"{n}.log").write_text(text)
    assert not np.isnan(heard.mission_start), f"the bridge never reported commanding:\n{logs[names[1]][-3000:]}"
    assert not np.isnan(heard.goal_wall), f"the UAV did not reach the goal:\n{logs[names[1]][-3000:]}"
    traj = heard.trajectory()
    obs = scenario.obstacle_arrays()
    gammas = metrics.true_gammas(traj[:, 1:4], traj[:, 0], obs)
    flying = [r for r, _ in heard.setpoints if heard.start_wall <= r <= heard.goal_wall]
    span = heard.goal_wall - heard.start_wall
    result = {"autopilot": AUTOPILOT, "flight_time_s": float(traj[-1, 0]), "min_gamma": float(gammas.min()),
              "min_obstacle_distance_m": float(metrics.min_obstacle_distance(traj[:, 1:4], traj[:, 0], obs)),
              "setpoint_rate_hz": rate_hz(np.array(flying)),
              "observed_masks": len(heard.collected[topics.OBSERVED_MASK.name]),
              "obstacle_messages": len(heard.collected[topics.OBSTACLES.name]),
              "containers_to_first_setpoint_s": heard.setpoints[0][0] - started if heard.setpoints else None,
              "containers_to_goal_s": containers_s, "mission_span_s": span}
    (tmp_path / "result.json").write_text(json.dumps(result, indent=1))
    print(f"dense seed {SEED}, the suite in a container, {AUTOPILOT} in another, heard from the host "
          f"({full(topics.SETPOINT)}): {result}")
    assert gammas.min() > 1.0, f"a sample inside a true shadow: {result}"
    assert abs(result["setpoint_rate_hz"] - 10.0) < 0.5, result
    assert result["observed_masks"] > 0 and result["obstacle_messages"] > 5 * span, result
