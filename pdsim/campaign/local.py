"""The local executor: up to N concurrent runs on this machine, one worker process each.

Each run is a ``python -m pdsim.campaign.worker`` process in its own session,
so a Ctrl-C at the terminal reaches only the runner, which then stops every
worker with SIGTERM (the worker stops its engine's process group and marks
the run interrupted), and SIGKILL after a grace period. A worker also gets
SIGTERM from the kernel when the runner dies, even by SIGKILL. A process per
run, rather than a pool, keeps one run's crash or leak from touching another.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from ..rundir import write_json
from . import provenance
from .execute import BUSY, INTERRUPTED, SKIPPED, Outcome
from .record import COMPLETE, DAMAGED, FAILED, RunRecord, locked, read_provenance
from .worker import EXIT_CODES, EXIT_INTERRUPTED

POLL_S = 0.2
STOP_GRACE_S = 10.0
"""How long a stopped worker has to stop its engine and mark its run before it is killed."""

_STATUS_OF_EXIT = {code: status for status, code in EXIT_CODES.items()} | {EXIT_INTERRUPTED: INTERRUPTED}


@dataclass
class _Job:
    record: RunRecord
    proc: subprocess.Popen
    log: IO


def run_local(records: list[RunRecord], command: dict, events, workers: int) -> None:
    """Run ``records`` with at most ``workers`` at a time; ``events`` hears of each start, end and tick."""
    queue = list(records)
    running: list[_Job] = []
    try:
        while queue or running:
            while queue and len(running) < workers:
                record = queue.pop(0)
                running.append(_start(record, command))
                events.started(record)
            time.sleep(POLL_S)
            for job in [j for j in running if j.proc.poll() is not None]:
                running.remove(job)
                job.log.close()
                events.finished(_outcome(job.record, job.proc.returncode))
            events.tick([j.record for j in running])
    except BaseException:
        _stop_all(running)
        raise


def _start(record: RunRecord, command: dict) -> _Job:
    log = open(record.worker_log, "ab")
    argv = [sys.executable, "-m", "pdsim.campaign.worker", str(record.path),
            "--parent", str(os.getpid()), "--command", json.dumps(command)]
    proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True, cwd=os.getcwd())
    return _Job(record, proc, log)


def _outcome(record: RunRecord, code: int) -> Outcome:
    status = _STATUS_OF_EXIT.get(code)
    prov = read_provenance(record) or {}
    if status in (COMPLETE, SKIPPED, BUSY, INTERRUPTED):
        return Outcome(record.key, status, wall_s=prov.get("wall_s", float("nan")), host=prov.get("host", ""))
    if status in (FAILED, DAMAGED) and (status == DAMAGED or prov.get("status") == FAILED):
        return Outcome(record.key, status, _worker_error(record, prov), host=prov.get("host", ""))
    # The worker died without recording why (a crash, an out-of-memory kill): record it, so the
    # run shows as failed with the worker's last output rather than as silently pending.
    reason = f"signal {-code}" if code < 0 else f"exit status {code}"
    error = f"the worker process died ({reason}) without recording a result"
    return Outcome(record.key, FAILED, record_crash(record, error, _tail(record.worker_log)))


def _worker_error(record: RunRecord, prov: dict) -> str:
    if prov.get("status") == FAILED and prov.get("error"):
        return prov["error"]
    return _tail(record.worker_log, 5) or "see worker.log"


def record_crash(record: RunRecord, error: str, log_tail: str) -> str:
    """Mark a run failed in its provenance on behalf of a dead worker (if nobody else holds it)."""
    with locked(record) as mine:
        if mine:
            start = read_provenance(record) or {"key": record.key, "start_unix_s": time.time(),
                                                "start_utc": provenance.utc_now()}
            if start.get("status") != COMPLETE:
                write_json(record.provenance_file, provenance.ended(start, FAILED, error=error, log_tail=log_tail))
    return error


def _tail(path: Path, lines: int = 25) -> str:
    try:
        return "\n".join(Path(path).read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""


def _stop_all(jobs: list[_Job]) -> None:
    for job in jobs:
        _signal(job.proc, signal.SIGTERM)
    deadline = time.monotonic() + STOP_GRACE_S
    for job in jobs:
        try:
            job.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            _signal(job.proc, signal.SIGKILL)
            job.proc.wait()
        job.log.close()


def _signal(proc: subprocess.Popen, signum: int) -> None:
    try:
        os.killpg(proc.pid, signum)
    except ProcessLookupError:
        pass
