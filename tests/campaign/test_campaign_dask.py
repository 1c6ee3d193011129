"""The dask executor for real: a ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from campaign_util import cli, provenances, statuses, write_campaign
from conftest import needs_liggghts

pytestmark = [needs_liggghts, pytest.mark.liggghts]

DASK = Path(sys.executable).with_name("dask")


def _start(args: list[str], log: Path) -> subprocess.Popen:
    with open(log, "w") as out:  # the process writes to its own copy
        return subprocess.Popen([str(DASK), *args], stdout=out, stderr=subprocess.STDOUT, start_new_session=True)


@pytest.fixture
def cluster(tmp_path):
    """(scheduler address, worker pids); everything is stopped afterwards."""
    if not DASK.exists():
        pytest.skip("the dask command is not installed beside this Python")
    info = tmp_path / "scheduler.json"
    procs = [_start(["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                     "--scheduler-file", str(info)], tmp_path / "scheduler.log")]
    try:
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert info.exists(), (tmp_path / "scheduler.log").read_text()
        workers = [_start(["worker", "--scheduler-file", str(info), "--nthreads", "1", "--no-nanny",
                           "--no-dashboard", "--name", f"w{i}", "--local-directory", str(tmp_path / f"w{i}")],
                          tmp_path / f"worker{i}.log") for i in (1, 2)]
        procs += workers
        from distributed import Client

        with Client(scheduler_file=str(info), timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
        yield json.loads(info.read_text())["address"], {w.pid for w in workers}
    finally:
        for proc in reversed(procs):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


def test_a_campaign_runs_on_two_dask_workers(tmp_path, cluster):
    address, worker_pids = cluster
    path = write_campaign(tmp_path / "c", (2.0, 2.5, 3.0, 3.5))
    out = cli("campaign", "run", str(path), "--executor", "dask", "--scheduler", address, timeout=240)
    assert out.returncode == 0, out.stdout + out.stderr
    assert set(statuses(path).values()) == {"complete"}
    pids = {p["pid"] for p in provenances(path).values()}
    assert pids == worker_pids  # every run ran inside a worker, and both workers took runs

    again = cli("campaign", "run", str(path), "--executor", "dask", "--scheduler", address)
    assert again.returncode == 0 and "(0 run now)" in again.stdout


def test_an_unreachable_scheduler_is_an_error(tmp_path):
    path = write_campaign(tmp_path / "c", (2.0,))
    out = cli("campaign", "run", str(path), "--executor", "dask", "--scheduler", "tcp://127.0.0.1:9",
              "--connect-timeout", "2", timeout=120)
    assert out.returncode != 0
    assert "cannot reach the dask scheduler" in out.stderr


def test_a_lost_dask_task_of_a_run_that_finished_keeps_its_result(tmp_path):
    """A worker (or its nanny) killed after its run finished: the run's own record decides (D14)."""
    from pdsim.campaign import cluster, spec
    from pdsim.campaign.record import COMPLETE, FAILED, RunRecord, inspect
    from pdsim.campaign.runner import plan
    from pdsim.cli import main as cli

    (tmp_path / "c.toml").write_text('description = "d"\noutput = "out"\n[base]\nengine = "native"\n'
                                     'confinement = "q1d"\nfrequency_hz = 160\nperiods = 2\ntransient = 0\n'
                                     'samples_per_period = 20\nsettle_s = 0.002\n[sweep]\naccel_g = [3]\n')
    assert cli.main(["-q", "campaign", "run", str(tmp_path / "c.toml")]) == 0
    campaign, points = spec.load(tmp_path / "c.toml")
    (done,) = plan(campaign, points)

    class Lost:
        status = "lost"

    outcome = cluster._outcome(done.record, Lost())
    assert outcome.status == COMPLETE and inspect(done.record).status == COMPLETE
    never = RunRecord.at(campaign.runs_dir, "0" * 16)
    never.path.mkdir(parents=True)
    assert cluster._outcome(never, Lost()).status == FAILED
