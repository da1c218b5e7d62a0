"""The launched suite's onboard footprint: resident memory, CPU share, start-up to the first setpoint.

``glintguard_footprint`` launches the suite (glintguard.launch.py) on a dense mission against the MAVLink
vehicle simulator, with the simulated shadow camera on, and measures the processes of the launch's
session (``ros2 launch`` and the nodes) except the camera, which on a UAV is the camera's driver:

* resident memory: the sum over those processes of VmRSS (what the issue's budget counts; shared
  libraries are counted once per process) and of Pss (each shared page split between its users);
* CPU share: their user + system time over a window of steady flight, divided by its wall time
  (1.0 = one core busy);
* start-up: from the launch's start to the first message on planner/setpoint (heard by
  ``ros2 topic echo --once``, started with the launch so that it is listening before the planner
  is ready).

Linux only (/proc); no rclpy: the suite and the listener are the ROS 2 CLI's processes.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

SUN_UTC = "2024-07-15T04:00:00"  # noon at the predictor's default place: the survey is not refused
TICKS = os.sysconf("SC_CLK_TCK")
CAMERA = "shadow_camera_node"


@dataclass(frozen=True)
class Sample:
    """One process at one instant."""

    pid: int
    name: str
    cpu_s: float
    rss_mb: float
    pss_mb: float


def _read(path: str) -> str:
    try:
        return Path(path).read_text()
    except OSError:  # the process has exited
        return ""


def sample(pid: int) -> Sample | None:
    stat = _read(f"/proc/{pid}/stat")
    if not stat:
        return None
    fields = stat[stat.rindex(")") + 2:].split()  # after "pid (comm) "
    cpu_s = (int(fields[11]) + int(fields[12])) / TICKS  # utime, stime
    cmd = _read(f"/proc/{pid}/cmdline").replace("\0", " ").strip()
    return Sample(pid, cmd[:160], cpu_s, _mb(f"/proc/{pid}/status", "VmRSS"), _mb(f"/proc/{pid}/smaps_rollup", "Pss"))


def _mb(path: str, key: str) -> float:
    """A "key:   123 kB" line of a /proc file, in MB (0 if absent)."""
    fields = {k: v for k, _, v in (line.partition(":") for line in _read(path).splitlines())}
    return float(fields.get(key, "0 kB").split()[0]) / 1024.0


def session_pids(sid: int) -> list[int]:
    """Every live process of session ``sid``."""
    pids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            stat = _read(f"/proc/{entry}/stat")
            if stat and int(stat[stat.rindex(")") + 2:].split()[3]) == sid:
                pids.append(int(entry))
    return pids


def suite_samples(sid: int) -> list[Sample]:
    """The suite's processes (the session without the simulated camera)."""
    samples = [s for s in map(sample, session_pids(sid)) if s is not None]
    return [s for s in samples if CAMERA not in s.name]


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(proc: subprocess.Popen, sig: int, timeout_s: float) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, sig)
            proc.wait(timeout_s)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def measure(one_process: bool, settle_s: float, window_s: float, out: Path, seed: int = 3) -> dict:
    """Launch, wait for the first setpoint and ``settle_s`` more, then measure over ``window_s``."""
    from glintguard_sim.world.scenario import generate

    out.mkdir(parents=True, exist_ok=True)
    mission = out / "mission.json"
    generate("dense", seed).save(mission)
    port = free_udp_port()
    logs = {n: (out / f"{n}.log").open("w") for n in ("vehicle", "launch", "echo")}
    vehicle = subprocess.Popen(["glintguard", "vehicle-sim", "--listen", f"udpin:127.0.0.1:{port}", "--autopilot",
                                "ardupilot", "--boot-s", "2"], stdout=logs["vehicle"], stderr=subprocess.STDOUT,
                               start_new_session=True)
    start = time.monotonic()
    launch = subprocess.Popen(["ros2", "launch", "glintguard_bringup", "glintguard.launch.py",
                               f"mission_file:={mission}", "autopilot:=ardupilot",
                               f"connection_url:=udpout:127.0.0.1:{port}", "allow_arming:=true",
                               "sim_camera:=true", f"sun_utc:={SUN_UTC}",
                               f"one_process:={str(one_process).lower()}"],
                              stdout=logs["launch"], stderr=subprocess.STDOUT, start_new_session=True)
    echo = subprocess.Popen(["ros2", "topic", "echo", "--once", "/uav1/planner/setpoint",
                             "glintguard_msgs/msg/Setpoint"], stdout=subprocess.PIPE, stderr=logs["echo"],
                            text=True, start_new_session=True)
    try:
        echo.stdout.readline()  # the first line of the first setpoint
        first_setpoint_s = time.monotonic() - start
        if launch.poll() is not None or echo.poll() not in (None, 0):
            raise RuntimeError(f"the suite did not start: {out / 'launch.log'}")
        time.sleep(settle_s)
        before = {s.pid: s for s in suite_samples(launch.pid)}
        t0, rss, pss = time.monotonic(), [], []
        while time.monotonic() - t0 < window_s:
            now = suite_samples(launch.pid)
            rss.append(sum(s.rss_mb for s in now))
            pss.append(sum(s.pss_mb for s in now))
            time.sleep(1.0)
        after = {s.pid: s for s in suite_samples(launch.pid)}
        wall = time.monotonic() - t0
        share = {p: (after[p].cpu_s - before[p].cpu_s) / wall for p in before if p in after}
        result = {"one_process": one_process, "first_setpoint_s": first_setpoint_s,
                  "rss_mb": max(rss), "pss_mb": max(pss), "cpu_cores": sum(share.values()), "window_s": wall,
                  "processes": [{**asdict(s), "cpu_cores": share.get(s.pid, 0.0)} for s in after.values()]}
    finally:
        _stop(echo, signal.SIGINT, 10.0)
        _stop(launch, signal.SIGINT, 30.0)
        _stop(vehicle, signal.SIGINT, 10.0)
        for fh in logs.values():
            fh.close()
    (out / "footprint.json").write_text(json.dumps(result, indent=1))
    return result


def table_row(label: str, result: dict) -> str:
    """One row of docs/containers.md's footprint table (where | RSS | PSS | cores | first setpoint)."""
    return (f"| {label} | {result['rss_mb']:.0f} MB | {result['pss_mb']:.0f} MB | {result['cpu_cores']:.2f} | "
            f"{result['first_setpoint_s']:.1f} s |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="glintguard_footprint", description=__doc__.split("\n\n")[0])
    ap.add_argument("--one-process", action="store_true", help="the suite's one_process:=true")
    ap.add_argument("--settle-s", type=float, default=10.0, help="after the first setpoint, before measuring")
    ap.add_argument("--window-s", type=float, default=30.0, help="the measured window of flight")
    ap.add_argument("--out", type=Path, default=None, help="logs and footprint.json (default: a new temp dir)")
    args = ap.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="glintguard_footprint_"))
    result = measure(args.one_process, args.settle_s, args.window_s, out)
    print(json.dumps({k: v for k, v in result.items() if k != "processes"}))
    for p in result["processes"]:
        print(f"  {p['rss_mb']:7.1f} MB RSS {p['pss_mb']:7.1f} MB PSS {p['cpu_cores']:5.2f} cores  {p['name'][:100]}")
    return 0
