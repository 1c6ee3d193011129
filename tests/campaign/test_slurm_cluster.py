"""The tests' own one-node Slurm (tests/slurm_cluster.py, the ``slurm_cluster`` fixture): it runs jobs,
refuses what Slurm refuses, says why when it cannot start, and leaves no process behind."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time
from pathlib import Path

import pytest

from tests import slurm_cluster as slurm
from tests.slurm_cluster import ClusterError, binary, one_node_slurm, unavailable

needs_slurm = pytest.mark.skipif(unavailable() is not None, reason=str(unavailable()))


def _client(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    """A Slurm client (``args[0]``) with ``env`` merged into this process's environment."""
    return subprocess.run([binary(args[0]), *args[1:]], capture_output=True, text=True, timeout=30,
                          env={**os.environ, **(env or {})})


def _states(job: str, env: dict | None = None) -> dict[str, str]:
    """The state of each task of array job ``job``, finished ones too (kept for MinJobAge, 30 s)."""
    out = _client("squeue", "-h", "-r", "-t", "all", "-j", job, "-o", "%i %T", env=env)
    assert out.returncode == 0, out.stderr
    return dict(line.split() for line in out.stdout.splitlines())


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie waiting for its parent to reap it does not)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat[stat.rfind(")") + 2] != "Z"


def _wait(condition, seconds: float = 20.0) -> bool:
    """Poll ``condition()`` every 0.1 s until it holds or ``seconds`` pass; its last value."""
    deadline = time.monotonic() + seconds
    while not (held := condition()) and time.monotonic() < deadline:
        time.sleep(0.1)
    return held


@pytest.mark.slurm
def test_an_array_job_of_two_tasks_runs_and_writes_its_outputs(slurm_cluster, tmp_path):
    script = tmp_path / "job.sh"
    script.write_text('#!/bin/sh\necho "task $SLURM_ARRAY_TASK_ID of $SLURM_ARRAY_JOB_ID" > "task-$SLURM_ARRAY_TASK_ID"\n')
    # the fixture set SLURM_CONF in this process's environment: sbatch reaches the cluster by it alone
    out = _client("sbatch", "--parsable", "--array=0-1", f"--chdir={tmp_path}",
                  f"--output={tmp_path}/slurm-%a.out", str(script))
    assert out.returncode == 0, out.stderr
    job = out.stdout.strip()
    # polled, not sbatch --wait: that polls every 2 s
    assert _wait(lambda: set(_states(job).values()) == {"COMPLETED"}), _states(job)
    assert set(_states(job)) == {f"{job}_0", f"{job}_1"}
    for task in (0, 1):
        assert (tmp_path / f"task-{task}").read_text() == f"task {task} of {job}\n"
        assert (tmp_path / f"slurm-{task}.out").exists()


@pytest.mark.slurm
def test_a_job_for_a_partition_that_does_not_exist_is_refused(slurm_cluster):
    assert slurm_cluster.partition == "debug"
    out = _client("sbatch", "-p", "nope", "--output=/dev/null", "--wrap", "true")
    assert out.returncode == 1
    assert "Invalid partition name specified" in out.stderr


@needs_slurm
@pytest.mark.slurm
@pytest.mark.parametrize("ending", ["the body raises", "slurmctld was killed"])
def test_leaving_the_cluster_stops_every_process_it_started(tmp_path, ending):
    # a running job's processes belong to slurmstepd, not to slurmd: they are cancelled through
    # slurmctld, or, with slurmctld gone, killed by the conf's mark on their slurmstepd
    script = tmp_path / "job.sh"
    script.write_text(f'#!/bin/sh\necho $$ > {tmp_path}/job.pid\nexec sleep 300\n')
    with pytest.raises(RuntimeError, match="the test's own"):
        with one_node_slurm(tmp_path / "slurm") as cluster:
            daemons = cluster.pids
            assert len(daemons) == 3 and all(_alive(pid) for pid in daemons)  # munged, slurmctld, slurmd
            out = _client("sbatch", "--parsable", f"--output={tmp_path}/job.out", str(script), env=cluster.env)
            assert out.returncode == 0, out.stderr
            assert _wait((tmp_path / "job.pid").exists), (tmp_path / "job.out").read_text()
            if ending == "slurmctld was killed":
                controller = next(d.process for d in cluster.daemons if d.name == "slurmctld")
                controller.kill()
                controller.wait()
            raise RuntimeError("the test's own")
    job = int((tmp_path / "job.pid").read_text())
    assert [pid for pid in (*daemons, job) if _alive(pid)] == []


@needs_slurm
@pytest.mark.slurm
def test_a_daemon_that_cannot_start_is_reported_with_its_log(tmp_path, monkeypatch):
    # a port bound by someone else (not listening: a connection to it is refused at once)
    with socket.socket() as taken:
        taken.bind(("", 0))
        free = slurm.free_ports(1)[0]
        monkeypatch.setattr(slurm, "free_ports", lambda count: [taken.getsockname()[1], free])
        started, start = [], slurm._start

        def recorded(*args):
            started.append(start(*args))
            return started[-1]

        monkeypatch.setattr(slurm, "_start", recorded)
        with pytest.raises(ClusterError, match="slurmctld exited with status 1") as error:
            with one_node_slurm(tmp_path / "slurm"):
                pass
    assert "Address already in use" in str(error.value)  # the daemon's own words
    assert [d.name for d in started] == ["munged", "slurmctld"]
    assert [d.process.pid for d in started if _alive(d.process.pid)] == []  # munged stopped too


def test_unavailable_names_the_program_that_is_missing(monkeypatch):
    monkeypatch.setattr(slurm, "binary", lambda name: None if name == "sbatch" else f"/usr/bin/{name}")
    monkeypatch.setattr(os, "geteuid", lambda: 0)
    assert "sbatch missing" in unavailable()
    monkeypatch.setattr(slurm, "binary", lambda name: f"/usr/bin/{name}")
    assert unavailable() is None
