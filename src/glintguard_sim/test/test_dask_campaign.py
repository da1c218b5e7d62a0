"""Campaigns on a dask.distributed cluster (a LocalCluster of worker processes here): the same rows as a
local run, every seed saved as it finishes, and a worker killed mid-run costs nothing but time."""

import csv
import os
import signal
import time

import pytest
from distributed import Client, LocalCluster

from glintguard_sim.cli import main
from glintguard_sim.experiments.campaign import Job, run_jobs
from glintguard_sim.flight.closed_loop import SimConfig

pytestmark = pytest.mark.campaign


def _without_step_times(rows):
    return [{k: v for k, v in r.items() if not k.endswith("step_ms")} for r in rows]


def _cluster() -> LocalCluster:
    return LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)


def test_a_cluster_campaign_writes_what_a_local_one_writes(tmp_path):
    args = ["campaign", "--scenario", "sparse", "--runs", "3", "--seed", "4", "--algorithms", "pid,ifds", "--quiet"]
    assert main(args + ["--workers", "1", "--out", str(tmp_path / "local")]) == 0
    with _cluster() as cluster:
        assert main(args + ["--scheduler", cluster.scheduler_address, "--out", str(tmp_path / "dask")]) == 0
    rows = {}
    for name in ("local", "dask"):
        with open(tmp_path / name / "runs.csv") as fh:
            rows[name] = _without_step_times(csv.DictReader(fh))
    assert len(rows["local"]) == 6 and rows["local"] == rows["dask"]
    assert sorted(p.name for p in (tmp_path / "dask" / "scenarios").iterdir()) == ["4.json", "5.json", "6.json"]


def test_a_lost_worker_reruns_its_task_and_the_results_stay_the_same():
    jobs = [Job("sparse", seed, ("pid",), SimConfig()) for seed in range(6)]
    local = [r for res in run_jobs(jobs, 1, progress=False) for r in res.rows]
    with _cluster() as cluster, Client(cluster) as watcher:
        killed: list[int] = []

        def kill_a_busy_worker(_result) -> None:
            if killed:
                return
            deadline = time.monotonic() + 10.0
            while time.monotonic() < deadline:  # a worker with a flight in progress, killed with it
                busy = [w for w, keys in watcher.processing().items() if keys]
                if busy:
                    pid = watcher.run(os.getpid, workers=busy[:1])[busy[0]]
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                    return
                time.sleep(0.05)

        seen = []
        results = run_jobs(jobs, progress=False, scheduler=cluster.scheduler_address,
                           on_result=lambda r: (seen.append(r.scenario.seed), kill_a_busy_worker(r)))
    assert killed, "no worker was busy to kill"
    assert sorted(seen) == list(range(6))  # every seed reported once, the rerun one included
    assert _without_step_times(r for res in results for r in res.rows) == _without_step_times(local)
