"""The local executor: up to N concurrent runs on this machine, in N serving worker processes.

Each worker is a ``python -m pdsim.campaign.worker --serve`` process in its own session. It
takes one run at a time from the runner (a run directory on its stdin) and answers with the
run's exit status, so imports and the native kernels are loaded once per worker, not once per
run. A worker that dies takes only its current run with it (recorded as failed with the
worker's last output) and is replaced; a worker is also replaced after
:data:`RUNS_PER_WORKER` runs, so a slow leak cannot build up. A Ctrl-C at the terminal reaches
only the runner, which then stops every worker with SIGTERM (the worker stops its engine's
process group and marks the run interrupted), and SIGKILL after a grace period. A worker also
gets SIGTERM from the kernel when the runner dies, even by SIGKILL.
"""

from __future__ import annotations

import json
import os
import queue as queues
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from pdsim.rundir.layout import tail_of, write_json
from pdsim.campaign import provenance
from pdsim.campaign.execute import BUSY, INTERRUPTED, SKIPPED, Outcome
from pdsim.campaign.record import COMPLETE, DAMAGED, FAILED, RunRecord, locked, read_provenance
from pdsim.campaign.worker import EXIT_CODES, EXIT_INTERRUPTED

POLL_S = 0.2
STOP_GRACE_S = 10.0
"""How long a stopped worker has to stop its engine and mark its run before it is killed."""
RUNS_PER_WORKER = 200
"""Runs a worker serves before it is replaced by a fresh process."""
WORKERS_LOG = "workers.log"
"""In the campaign's output directory: what workers say outside any run (e.g. failing to start)."""

_STATUS_OF_EXIT = {code: status for status, code in EXIT_CODES.items()} | {EXIT_INTERRUPTED: INTERRUPTED}


@dataclass(eq=False)
class _Worker:
    proc: subprocess.Popen
    record: RunRecord | None = None
    served: int = 0
    reader: threading.Thread | None = field(default=None, repr=False)


def run_local(records: list[RunRecord], command: dict, events, workers: int) -> None:
    """Run ``records`` with at most ``workers`` at a time; ``events`` hears of each start, end and tick."""
    waiting = list(records)
    pool: list[_Worker] = []
    answers: queues.Queue = queues.Queue()
    try:
        while waiting or any(w.record for w in pool):
            for worker in pool:
                if worker.record is None and waiting:
                    _assign(worker, waiting.pop(0), events)
            while waiting and len(pool) < workers:
                worker = _start(command, answers, waiting[0].path.parent.parent / WORKERS_LOG,
                                min(workers, len(records)))
                pool.append(worker)
                _assign(worker, waiting.pop(0), events)
            try:
                worker, code = answers.get(timeout=POLL_S)
            except queues.Empty:
                worker = None
            while worker is not None:
                _answered(worker, code, pool, events)
                try:
                    worker, code = answers.get_nowait()
                except queues.Empty:
                    worker = None
            events.tick([w.record for w in pool if w.record])
        for worker in pool:
            _retire(worker)
    except BaseException:
        _stop_all([w.proc for w in pool])
        raise


def worker_environment(workers: int) -> dict[str, str]:
    """A worker's environment: the machine's cores shared among the workers, for the native engine's
    parallel loops of big beds (numba's ``NUMBA_NUM_THREADS``, unless the user set it)."""
    env = dict(os.environ)
    if "NUMBA_NUM_THREADS" not in env:
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
        env["NUMBA_NUM_THREADS"] = str(max(1, cores // max(1, workers)))
    return env


def _start(command: dict, answers: queues.Queue, log_path: Path, workers: int) -> _Worker:
    argv = [sys.executable, "-m", "pdsim.campaign.worker", "--serve",
            "--parent", str(os.getpid()), "--command", json.dumps(command)]
    with open(log_path, "ab") as log:
        proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=log,
                                start_new_session=True, cwd=os.getcwd(), text=True, bufsize=1,
                                env=worker_environment(workers))
    worker = _Worker(proc)
    worker.reader = threading.Thread(target=_read_answers, args=(worker, answers), daemon=True)
    worker.reader.start()
    return worker


def _read_answers(worker: _Worker, answers: queues.Queue) -> None:
    """The worker's answers, one exit status per line; None when its stdout closes (it ended)."""
    for line in worker.proc.stdout:
        try:
            answers.put((worker, int(line)))
        except ValueError:
            continue
    answers.put((worker, None))


def _assign(worker: _Worker, record: RunRecord, events) -> None:
    worker.record = record
    events.started(record)
    try:
        worker.proc.stdin.write(f"{record.path}\n")
        worker.proc.stdin.flush()
    except (BrokenPipeError, OSError):
        pass  # it died: its reader reports the end, and the run is recorded as failed


def _answered(worker: _Worker, code: int | None, pool: list[_Worker], events) -> None:
    if code is None:  # the worker ended
        returncode = worker.proc.wait()
        _close_pipes(worker.proc)
        if worker in pool:
            pool.remove(worker)
        if worker.record is not None:
            events.finished(_outcome(worker.record, returncode if returncode != 0 else 1))
            worker.record = None
        return
    record, worker.record = worker.record, None
    worker.served += 1
    if record is not None:
        events.finished(_outcome(record, code))
    if worker.served >= RUNS_PER_WORKER and worker in pool:
        pool.remove(worker)
        _retire(worker)


def _retire(worker: _Worker) -> None:
    """End an idle worker: end of input, then a wait."""
    try:
        worker.proc.stdin.close()
    except OSError:
        pass
    try:
        worker.proc.wait(timeout=STOP_GRACE_S)
    except subprocess.TimeoutExpired:
        _signal(worker.proc, signal.SIGKILL)
        worker.proc.wait()
    if worker.reader is not None:
        worker.reader.join(timeout=STOP_GRACE_S)
    _close_pipes(worker.proc)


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
    tail = tail_of(record.worker_log) or tail_of(record.path.parent.parent / WORKERS_LOG)
    return Outcome(record.key, FAILED, record_crash(record, error, tail))


def _worker_error(record: RunRecord, prov: dict) -> str:
    if prov.get("status") == FAILED and prov.get("error"):
        return prov["error"]
    return tail_of(record.worker_log, 5) or "see worker.log"


def record_crash(record: RunRecord, error: str, log_tail: str) -> str:
    """Mark a run failed in its provenance on behalf of a dead worker (if nobody else holds it)."""
    with locked(record) as mine:
        if mine:
            start = read_provenance(record) or {"key": record.key, "start_unix_s": time.time(),
                                                "start_utc": provenance.utc_now()}
            if start.get("status") != COMPLETE:
                write_json(record.provenance_file, provenance.ended(start, FAILED, error=error, log_tail=log_tail))
    return error



def _stop_all(procs: list[subprocess.Popen]) -> None:
    for proc in procs:
        _signal(proc, signal.SIGTERM)
    deadline = time.monotonic() + STOP_GRACE_S
    for proc in procs:
        try:
            proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            _signal(proc, signal.SIGKILL)
            proc.wait()
        _close_pipes(proc)


def _close_pipes(proc: subprocess.Popen) -> None:
    for pipe in (proc.stdin, proc.stdout):
        try:
            if pipe is not None and not pipe.closed:
                pipe.close()
        except OSError:
            pass


def _signal(proc: subprocess.Popen, signum: int) -> None:
    try:
        os.killpg(proc.pid, signum)
    except ProcessLookupError:
        pass
