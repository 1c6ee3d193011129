"""Killing the runner mid-campaign (Ctrl-C, SIGTERM, SIGKILL) loses no completed run, leaves no
engine running, and a rerun finishes the rest without repeating any run."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from campaign_util import events, output_dir, provenances, statuses, write_campaign
from conftest import needs_liggghts
from pdsim.campaign.record import RunRecord, is_locked

pytestmark = [needs_liggghts, pytest.mark.liggghts]


def processes_in(directory: Path) -> list[int]:
    """Pids of the processes whose working directory is inside ``directory`` (LIGGGHTS runs in its run dir)."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if Path(os.readlink(proc / "cwd")).is_relative_to(directory):
                found.append(int(proc.name))
        except OSError:
            continue
    return found


def wait_for(condition, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.05)


@pytest.mark.parametrize("signum, exit_status", [
    (signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGKILL, -signal.SIGKILL),
])
def test_resume_after_the_runner_is_stopped(tmp_path, signum, exit_status):
    path = write_campaign(tmp_path, (1.5, 2.0, 2.5, 3.0, 3.5), periods=6)
    runs = output_dir(path) / "runs"
    # a shell starts background jobs with SIGINT ignored, and Python then keeps it ignored: give the
    # runner the default a terminal's Ctrl-C meets, whatever started pytest
    runner = subprocess.Popen([sys.executable, "-m", "pdsim.cli", "campaign", "run", str(path), "--workers", "2"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        wait_for(lambda: any(runs.glob("*/result.json")), 120, "the first complete run")
        runner.send_signal(signum)
        runner.communicate(timeout=60)
    finally:
        if runner.poll() is None:
            runner.kill()
    assert runner.returncode == exit_status

    # The workers stop their engines and release their runs (after SIGKILL, via the parent-death signal).
    records = [RunRecord(p) for p in runs.iterdir()]
    wait_for(lambda: not any(is_locked(r) for r in records), 30, "the workers to stop")
    wait_for(lambda: not processes_in(runs), 30, "the engines to stop")

    after_kill = statuses(path)
    assert set(after_kill.values()) <= {"complete", "pending"}
    done = [k for k, s in after_kill.items() if s == "complete"]
    assert 1 <= len(done) < len(after_kill), "the signal must arrive mid-campaign for this test to mean anything"
    first = {k: ((runs / k / "result.json").read_bytes(), provenances(path)[k]["start_utc"]) for k in done}

    rerun = subprocess.run([sys.executable, "-m", "pdsim.cli", "campaign", "run", str(path), "--workers", "2"],
                           capture_output=True, text=True, timeout=180)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert set(statuses(path).values()) == {"complete"}
    final = provenances(path)
    assert {p["status"] for p in final.values()} == {"complete"}
    for key, (result, start) in first.items():  # a run complete before the signal was not run again
        assert (runs / key / "result.json").read_bytes() == result
        assert final[key]["start_utc"] == start
    assert f"({len(after_kill) - len(first)} run now)" in rerun.stdout
    completions = [e["key"] for e in events(path) if e["event"] == "run_end" and e["status"] == "complete"]
    assert len(completions) == len(set(completions))


def test_a_run_stopped_between_its_result_and_its_provenance_is_complete_and_its_record_finished(tmp_path):
    path = write_campaign(tmp_path, (2.0,))
    assert subprocess.run([sys.executable, "-m", "pdsim.cli", "campaign", "run", str(path)],
                          capture_output=True, timeout=120).returncode == 0
    (key, prov), = provenances(path).items()
    run = output_dir(path) / "runs" / key
    # What a worker killed right after result.json leaves: provenance still 'running'.
    started = {k: v for k, v in prov.items() if k not in ("end_utc", "wall_s", "result_valid", "invalid_reason",
                                                          "engine_wall_s")}
    (run / "provenance.json").write_text(json.dumps(dict(started, status="running")))
    result = (run / "result.json").read_bytes()
    assert statuses(path) == {key: "complete"}
    rerun = subprocess.run([sys.executable, "-m", "pdsim.cli", "campaign", "run", str(path)],
                           capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0 and "(0 run now)" in rerun.stdout
    finished = provenances(path)[key]
    assert finished["status"] == "complete" and finished["start_utc"] == prov["start_utc"]
    assert 0 < finished["wall_s"] and "stopped before recording the end" in finished["note"]
    assert (run / "result.json").read_bytes() == result
