"""``pdsim campaign run --executor slurm`` on a real one-node Slurm (tests/slurm_cluster.py): a small native
campaign finishes with the local executor's keys and results; a task cancelled mid-run leaves its run
interrupted and a resubmission completes it alone; the runner's end leaves the jobs running and a later
command picks up their results without queueing them twice; sbatch's refusal is shown and nothing is
recorded; a task that never reaches its run is recorded failed with its output; bad options are refused
before anything is submitted. Skipped, with the reason, where the daemons cannot start."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pdsim.cli.main import main

CAMPAIGN = """description = "slurm executor test"
output = "{output}"

[base]
confinement = "q1d"
engine = "native"
particles = 5
frequency_hz = 30
periods = {periods}
transient = 5
samples_per_period = 50
settle_s = 0.002
settle_check = false

[sweep]
accel_g = [2.0, 3.0]
seeds = {seeds}
{slurm}"""
"""Two runs a seed of a 5-sphere column (native): about a second each at 16 periods, 8 s at 400."""

on_the_cluster = [pytest.mark.engine, pytest.mark.slurm, pytest.mark.xdist_group("slurm")]
"""The marks of a test that submits to the test cluster (it launches the native engine, in the tasks)."""


def cluster_test(test):
    for mark in on_the_cluster:
        test = mark(test)
    return test


def write(tmp_path: Path, name: str = "c", periods: int = 16, slurm: str = "", seeds: int = 2) -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(CAMPAIGN.format(output=f"{name}.out", periods=periods, slurm=slurm, seeds=seeds))
    return path


def results(output: Path) -> dict[str, dict]:
    """Each run's result, less what differs between any two runs of one configuration (times, places)."""
    out = {}
    for path in sorted((output / "runs").glob("*/result.json")):
        data = json.loads(path.read_text())
        out[path.parent.name] = {k: v for k, v in data.items() if k not in ("wall_s", "workdir")}
    return out


def stamps(output: Path) -> dict[str, int]:
    return {p.parent.name: p.stat().st_mtime_ns for p in (output / "runs").glob("*/result.json")}


def queue(env=None) -> list[str]:
    done = subprocess.run(["squeue", "--noheader", "--array", "--format=%i %T"], capture_output=True, text=True,
                          env=env, timeout=30)
    return done.stdout.split("\n") if done.stdout.strip() else []


def wait_for(condition, timeout_s: float = 90.0, what: str = "the condition"):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        found = condition()
        if found:
            return found
        time.sleep(0.3)
    raise AssertionError(f"timed out waiting for {what}")


@cluster_test
def test_a_campaign_on_slurm_has_the_local_executors_keys_and_results(slurm_cluster, tmp_path, capsys):
    on_slurm = write(tmp_path, "s", slurm=f'[slurm]\npartition = "{slurm_cluster.partition}"\ntime = "0:05:00"\n',
                     seeds=1)
    here = write(tmp_path, "l", seeds=1)
    assert main(["-q", "campaign", "run", str(on_slurm), "--executor", "slurm"]) == 0, capsys.readouterr().err
    said = capsys.readouterr()
    assert "submitted 2 runs as Slurm job array" in said.err
    assert main(["-q", "campaign", "run", str(here), "--workers", "2"]) == 0
    assert results(tmp_path / "s.out") == results(tmp_path / "l.out") and len(results(tmp_path / "s.out")) == 2
    # the batch script is beside the records, readable and resubmittable; each task said what it did
    (folder,) = [p for p in (tmp_path / "s.out" / "slurm").iterdir() if p.is_dir()]
    script = (folder / "job.sbatch").read_text()
    assert script.startswith("#!/bin/bash") and "set -eu" in script and "#SBATCH --array=0-1" in script
    assert f"#SBATCH --partition={slurm_cluster.partition}" in script and "#SBATCH --time=0:05:00" in script
    assert len((folder / "runs.txt").read_text().split()) == 2
    assert all("run complete" in (folder / f"task-{i}.out").read_text() for i in range(2))
    # a resubmission of the script as it is runs nothing again: each task finds its run complete
    before = stamps(tmp_path / "s.out")
    job = subprocess.run(["sbatch", "--parsable", "--wait", str(folder / "job.sbatch")], capture_output=True,
                         text=True, timeout=120)
    assert job.returncode == 0, job.stderr
    assert stamps(tmp_path / "s.out") == before
    assert "run skipped" in (folder / "task-0.out").read_text()


@cluster_test
def test_a_cancelled_task_is_interrupted_and_a_resubmission_completes_it_alone(slurm_cluster, tmp_path):
    path = write(tmp_path, periods=250, slurm="[slurm]\nmax_running = 1\n", seeds=1)
    output = tmp_path / "c.out"
    argv = [sys.executable, "-m", "pdsim.cli", "-q", "campaign", "run", str(path), "--executor", "slurm"]
    runner = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # the first task running, its run under way (it reports progress): cancel that task only
    progress = wait_for(lambda: list(output.glob("runs/*/progress.json")), what="a run under way")
    running = wait_for(lambda: [line.split()[0] for line in queue() if line.endswith("RUNNING")], what="a task running")
    subprocess.run(["scancel", running[0]], check=True, timeout=30)
    cancelled = progress[0].parent.name
    # the runner waits for the others, and says the cancelled run was stopped
    out, err = runner.communicate(timeout=300)
    assert runner.returncode == 1, err
    assert cancelled in out and "was cancelled" in out, (out, err)
    prov = json.loads((output / "runs" / cancelled / "provenance.json").read_text())
    assert prov["status"] == "interrupted"
    finished = stamps(output)
    assert len(finished) == 1 and cancelled not in finished
    # run again: only the cancelled run is submitted, and the others are not run again
    again = subprocess.run(argv, capture_output=True, text=True, timeout=180)
    assert again.returncode == 0, again.stderr
    assert "submitted 1 runs" in again.stderr
    after = stamps(output)
    assert len(after) == 2 and all(after[k] == v for k, v in finished.items())


@cluster_test
def test_the_runners_end_leaves_the_jobs_running_and_a_later_command_picks_them_up(slurm_cluster, tmp_path):
    path = write(tmp_path, periods=200, slurm="[slurm]\nmax_running = 1\n", seeds=1)
    argv = [sys.executable, "-m", "pdsim.cli", "-q", "campaign", "run", str(path), "--executor", "slurm"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    ledger = tmp_path / "c.out" / "slurm" / "jobs.jsonl"
    wait_for(ledger.exists, what="the submission")
    os.killpg(proc.pid, signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert "the Slurm jobs go on" in err
    assert queue(), "the jobs outlive the runner"
    status = subprocess.run([sys.executable, "-m", "pdsim.cli", "campaign", "status", str(path)],
                            capture_output=True, text=True, timeout=60)
    assert "slurm: job" in status.stdout, status.stdout
    again = subprocess.run(argv, capture_output=True, text=True, timeout=180)
    assert again.returncode == 0, again.stderr
    assert "not submitted again" in again.stderr and "submitted 2 runs" not in again.stderr
    assert len(stamps(tmp_path / "c.out")) == 2
    assert len(ledger.read_text().splitlines()) == 1, "one submission in all"


@cluster_test
def test_sbatchs_refusal_is_shown_and_nothing_is_recorded(slurm_cluster, tmp_path, capsys):
    path = write(tmp_path)
    assert main(["campaign", "run", str(path), "--executor", "slurm", "--partition", "no-such-partition"]) == 4
    err = capsys.readouterr().err
    assert "sbatch refused" in err and "Invalid partition" in err
    folder = tmp_path / "c.out" / "slurm"
    assert not (folder / "jobs.jsonl").exists() and not [p for p in folder.iterdir() if p.is_dir()]
    assert not list((tmp_path / "c.out").glob("runs/*/result.json"))
    assert main(["campaign", "status", str(path)]) == 1
    assert "4 pending" in capsys.readouterr().out


@cluster_test
def test_a_task_that_never_reaches_its_run_is_recorded_failed_with_its_output(slurm_cluster, tmp_path, capsys):
    # a node that does not see the campaign's directory: the task's first command fails, as its cd would
    path = write(tmp_path, slurm='[slurm]\nsetup = "cd /no/such/shared/directory"\n')
    assert main(["-q", "campaign", "run", str(path), "--executor", "slurm"]) == 1
    said = capsys.readouterr().out
    assert said.count("ended without running it") == 4 and "/no/such/shared/directory" in said
    assert main(["campaign", "status", str(path)]) == 1
    assert "4 failed" in capsys.readouterr().out


@pytest.mark.parametrize("argv, named", [
    (["--executor", "slurm", "--time", "1h"], "--time"),
    (["--executor", "slurm", "--cpus-per-task", "0"], "--cpus-per-task"),
    (["--executor", "slurm", "--mem", "2GB"], "--mem"),
    (["--executor", "slurm", "--mem", "2"], "--mem"),  # 2 MB to Slurm, and surely meant as 2 GB
    (["--executor", "slurm", "--max-running", "1000000"], "--max-running"),
    (["--partition", "debug"], "--partition"),
    (["--detach"], "--detach"),
    (["--executor", "slurm", "--workers", "2"], "--max-running"),
])
def test_bad_slurm_options_are_refused_before_anything_is_submitted(tmp_path, capsys, argv, named):
    path = write(tmp_path)
    assert main(["campaign", "run", str(path), *argv]) == 2
    assert named in capsys.readouterr().err
    assert not (tmp_path / "c.out").exists()


def test_a_bad_slurm_table_is_refused_naming_the_key(tmp_path, capsys):
    for table, key in (('[slurm]\nqueue = "x"\n', "slurm.queue"), ("[slurm]\nmax_running = 0\n", "slurm.max_running"),
                       ('[slurm]\noptions = ["--array=0-3"]\n', "slurm.options")):
        path = write(tmp_path, slurm=table)
        assert main(["campaign", "status", str(path)]) == 2
        assert key in capsys.readouterr().err


def test_the_waiting_runner_bears_a_queue_that_does_not_answer_for_a_while(monkeypatch, tmp_path):
    from pdsim.campaign import slurm
    from pdsim.campaign.execute import Outcome
    from pdsim.campaign.record import RunRecord

    answers = [slurm.SlurmError("squeue refused (exit 1): controller restarting")] * 2 + [{}]

    def queued(_output):
        answer = answers.pop(0)
        if isinstance(answer, Exception):
            raise answer
        return answer

    ended = []

    class Events:
        def finished(self, outcome):
            ended.append(outcome)

        def tick(self, running):
            pass

    monkeypatch.setattr(slurm, "queued", queued)
    monkeypatch.setattr(slurm, "_ended", lambda record, task, last, submission: Outcome(record.key, "complete"))
    monkeypatch.setattr(slurm, "POLL_S", 0.0)
    said = []
    slurm._wait([RunRecord(tmp_path / "abc")], Events(), tmp_path, None, said.append)
    assert [o.key for o in ended] == ["abc"], "no run is declared ended while the queue does not answer"
    assert len(said) == 1 and "does not answer" in said[0]
    # past the patience, the runner stops waiting (the jobs go on) with the reason
    answers[:] = [slurm.SlurmError("squeue refused")] * 3
    monkeypatch.setattr(slurm, "QUEUE_PATIENCE_S", -1.0)
    with pytest.raises(slurm.SlurmError, match="has not answered"):
        slurm._wait([RunRecord(tmp_path / "abc")], Events(), tmp_path, None)


def test_a_damaged_ledger_keeps_its_good_lines_and_a_missing_squeue_is_said(tmp_path, monkeypatch, capsys):
    from pdsim.campaign import slurm

    output = tmp_path / "c.out"
    (output / "slurm").mkdir(parents=True)
    (output / "slurm" / "jobs.jsonl").write_text('{"job_id": "7", "folder": "a", "keys": ["k1"]}\n'
                                                   'not json\n{"job_id": "x", "keys": []}\n\x00\x00\n')
    assert [e["job_id"] for e in slurm.submissions(output)] == ["7"]
    monkeypatch.setenv("PATH", str(tmp_path))  # no squeue here
    path = write(tmp_path)
    assert main(["campaign", "status", str(path)]) == 1
    assert "slurm: cannot ask the queue" in capsys.readouterr().out
