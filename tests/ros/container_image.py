"""The image, checked from the host: every node listed by ``ros2 pkg executables`` and started by
``ros2 run ... --ros-args --params-file`` (each seen from the host by ``ros2 node list`` and one of its
topics by ``ros2 topic echo``, so DDS crosses the container boundary), the ``glintguard`` CLI, a
non-root user, no signing key inside.

Opt-in (not named test_*.py): tools/container-test collects it after ``make image``, with GLINTGUARD_IMAGE
naming the image."""

from __future__ import annotations

import ast
import shutil
import subprocess
import time
import uuid
from pathlib import Path

import pytest

pytest.importorskip("rclpy", reason="ROS 2 Jazzy (rclpy) is not sourced: make test-ros runs these")

from .container_flight import IMAGE, detached, docker  # noqa: E402
from .graph import REPO, ros2  # noqa: E402

NAMESPACE = "/smoke"


def entry_points() -> list[tuple[str, str]]:
    """(package, executable) of every console script of the workspace's setup.py files."""
    found = []
    for setup in sorted((REPO / "src").glob("*/setup.py")):
        for node in ast.walk(ast.parse(setup.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and " = " in node.value \
                    and ":" in node.value:
                found.append((setup.parent.name, node.value.split(" = ")[0]))
    return found


NODES = [(pkg, exe) for pkg, exe in entry_points() if exe.endswith("_node")]


def in_image(script: str, timeout: float = 300.0) -> str:
    return docker("run", "--rm", "--network", "host", IMAGE, "bash", "-c", script, timeout=timeout)


def test_the_image_lists_every_node_has_the_cli_and_runs_as_a_user_without_a_key() -> None:
    if not IMAGE:
        pytest.skip("GLINTGUARD_IMAGE is not set: tools/container-test builds the image and sets it")
    packages = sorted({p for p, _ in entry_points()})
    out = in_image("id -u; " + "; ".join(f"ros2 pkg executables {p}" for p in packages)
                   + "; glintguard scenario --scenario dense --seed 3 --out /tmp/m.json && echo scenario-ok"
                   + "; find / -xdev \\( -name '*signing*' -o -name '*.key' \\) -not -path '/proc/*' 2> /dev/null"
                   + " | grep -v -e dist-packages -e site-packages -e /usr/share || true")
    lines = out.splitlines()
    assert lines[0].strip() != "0", "the image runs as root"
    listed = {tuple(line.split()) for line in lines if len(line.split()) == 2}
    assert set(entry_points()) <= listed, set(entry_points()) - listed
    assert "scenario-ok" in out
    assert not [w for w in out.split() if w.endswith(".key") or "signing" in w], out


def test_the_compose_file_is_valid_for_docker_compose() -> None:
    compose = shutil.which("docker-compose")
    if not compose:
        pytest.skip("no docker-compose here (tools/container-test installs Debian's where it is root)")
    run = subprocess.run([compose, "-f", str(REPO / "docker" / "compose.yaml"), "config", "--services"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert set(run.stdout.split()) == {"vehicle", "suite", "record"}, run.stdout


def test_each_node_runs_in_the_image_and_is_seen_from_the_host(tmp_path: Path) -> None:
    if not IMAGE:
        pytest.skip("GLINTGUARD_IMAGE is not set: tools/container-test builds the image and sets it")
    config = "/ws/install/glintguard_bringup/share/glintguard_bringup/config"
    yaml = {"shadow_predictor_node": "shadow_predictor", "shadow_segmenter_node": "shadow_segmenter",
            "shadow_camera_node": "shadow_camera"}
    runs = [f"ros2 run {pkg} {exe} --ros-args -r __ns:={NAMESPACE} --params-file "
            f"{config}/{yaml.get(exe, pkg)}.yaml -p mission_file:=/tmp/m.json &" for pkg, exe in NODES
            if exe != "sim_bridge_node"]
    runs.append(f"ros2 run sim_bridge sim_bridge_node --ros-args -r __ns:={NAMESPACE} --params-file "
                f"{config}/sim_bridge.yaml &")
    name = detached(f"glintguard-smoke-{uuid.uuid4().hex[:8]}", IMAGE, "bash", "-c",
                    "glintguard scenario --scenario dense --seed 3 --out /tmp/m.json || exit 1; " + " ".join(runs)
                    + " wait")
    expected = {f"{NAMESPACE}/{yaml.get(exe, pkg)}" for pkg, exe in NODES}
    try:
        seen: set[str] = set()
        end = time.monotonic() + 180.0
        while time.monotonic() < end and not expected <= seen:
            seen = set(ros2("node", "list", "--no-daemon").split())
            time.sleep(2.0)
        try:
            echoed = subprocess.run(["ros2", "topic", "echo", "--once", f"{NAMESPACE}/shadows/obstacles",
                                     "glintguard_msgs/msg/ShadowObstacleArray", "--qos-durability",
                                     "transient_local", "--qos-reliability", "reliable"],
                                    capture_output=True, text=True, timeout=60).stdout
        except subprocess.TimeoutExpired:
            echoed = ""
    finally:
        logs = docker("logs", name, check=False) + docker("logs", name, check=False, stderr=True)
        docker("rm", "-f", name, check=False, timeout=120.0)
    (tmp_path / "smoke.log").write_text(logs)
    assert expected <= seen, f"not seen from the host: {expected - seen}\n{logs[-3000:]}"
    assert "header" in echoed, f"no obstacles heard from the host in 60 s\n{logs[-3000:]}"
