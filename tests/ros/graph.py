"""Helpers of the rclpy tests: node processes started with ``ros2 run``, a driver node spun in a
thread, and the QoS table of docs/ros.md (the expectation the live endpoints are checked against)."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import threading
import time
from collections.abc import Callable
from pathlib import Path

import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node

REPO = Path(__file__).resolve().parents[2]
CONFIG = REPO / "src" / "glintguard_bringup" / "config"


class NodeProcess:
    """``ros2 run package executable`` with the node's shipped YAML and overrides; output to a file."""

    def __init__(self, package: str, executable: str, name: str, log: Path, params: dict | None = None,
                 ros_args: tuple[str, ...] = (), argv: list[str] | None = None) -> None:
        if argv is None:
            argv = ["ros2", "run", package, executable, "--ros-args", "--params-file", str(CONFIG / f"{name}.yaml")]
            for k, v in (params or {}).items():
                argv += ["-p", f"{k}:={_param(v)}"]
            argv += ros_args
        self.name, self.log_path = name, log
        self._out = log.open("w")
        self.proc = subprocess.Popen(argv, stdout=self._out, stderr=subprocess.STDOUT,
                                     start_new_session=True,  # a process group of its own, as a terminal's
                                     env={**os.environ, "PYTHONUNBUFFERED": "1", "RCUTILS_COLORIZED_OUTPUT": "0"})

    @classmethod
    def command(cls, argv: list[str], log: Path) -> NodeProcess:
        """Any command (``ros2 bag ...``) run the same way."""
        return cls("", "", argv[0], log, argv=argv)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def log(self) -> str:
        self._out.flush()
        return self.log_path.read_text()

    def interrupt(self, timeout: float = 10.0) -> int | None:
        """SIGINT to the process group (``ros2 run`` and the node), as Ctrl-C sends it; the exit code,
        or None if it did not exit in time."""
        if self.alive():
            os.killpg(self.proc.pid, signal.SIGINT)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def kill(self) -> None:
        if self.alive():
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()
        self._out.close()


def _param(value) -> str:
    """A -p value in ROS's YAML syntax (lists as [a, b])."""
    return "[" + ", ".join(str(float(v)) for v in value) + "]" if isinstance(value, (list, tuple)) else str(value)


class Driver:
    """An rclpy node spun by a background executor: publishes inputs, collects outputs."""

    def __init__(self, name: str = "glintguard_test_driver") -> None:
        rclpy.init()
        self.node = Node(name)
        self.executor = MultiThreadedExecutor()
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()
        self.lock = threading.Lock()

    def collect(self, msgtype, topic: str, qos) -> list:
        """A list that fills with (monotonic receive time, message) as messages arrive."""
        got: list = []

        def on_msg(msg) -> None:
            with self.lock:
                got.append((time.monotonic(), msg))
        self.node.create_subscription(msgtype, topic, on_msg, qos)
        return got

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown()


def wait_for(condition: Callable[[], bool], timeout: float, period: float = 0.05) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(period)
    return condition()


def ros2(*args: str, timeout: float = 30.0) -> str:
    """A ros2 CLI command's stdout + stderr."""
    run = subprocess.run(["ros2", *args], capture_output=True, text=True, timeout=timeout)
    return run.stdout + run.stderr


def docs_qos_table() -> dict[str, tuple[bool, bool, int]]:
    """topic → (reliable, transient local, depth) from docs/ros.md's QoS table."""
    text = (REPO / "docs" / "ros.md").read_text()
    table = text[text.index("## QoS"):].split("\n## ")[0]
    out = {}
    for row in table.splitlines():
        cells = [c.strip() for c in row.strip().strip("|").split("|")]
        if len(cells) < 2 or "`" not in cells[0]:
            continue
        qos = cells[1]
        depth = int(re.search(r"keep last (\d+)", qos).group(1))
        for topic in re.findall(r"`([^`]+)`", cells[0]):
            out[topic] = ("reliable" in qos, "transient local" in qos, depth)
    return out
