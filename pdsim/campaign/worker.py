"""``python -m pdsim.campaign.worker``: campaign runs in a worker process of the local executor.

``worker RUN_DIR`` runs one run. ``worker --serve`` runs many, one after another: it reads run
directories from stdin, one per line, and answers each with its exit status on a line of stdout.
The local executor keeps one serving worker per concurrent run, so pdsim, numpy and numba are
imported and the native kernels loaded once per worker rather than once per run (a few seconds,
which would be most of a short run). While a run goes, the worker's stdout and stderr go to that
run's ``worker.log``.

Each worker has its own session (process group). SIGTERM becomes an exception in the main
thread, so the engine's own clean-up runs (LIGGGHTS's process group is stopped by
:func:`pdsim.engines.liggghts.engine.execute`), the run is marked 'interrupted' and the worker exits. The worker
asks the kernel for SIGTERM when its parent dies, so even a SIGKILL of the runner leaves no
engine running.

Exit status of a run: 0 complete, 10 already complete, 11 busy (another process has the run),
12 damaged, 1 failed, 143 interrupted (the worker then exits with it). With ``--batch`` (a batch system's
task, :mod:`pdsim.campaign.slurm`) already complete and busy exit 0: the task had nothing to do, and the
batch system should not call that a failure.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from pathlib import Path

from pdsim.campaign.execute import BUSY, SKIPPED, execute_run
from pdsim.campaign.record import COMPLETE, DAMAGED, FAILED, RunRecord
from pdsim.signals import Terminated, die_with_parent, sigterm_raises

EXIT_CODES = {COMPLETE: 0, SKIPPED: 10, BUSY: 11, DAMAGED: 12, FAILED: 1}
EXIT_INTERRUPTED = 143


def _die_with_parent(parent_pid: int) -> None:
    """SIGTERM this process when the runner dies (Linux); exit now if it is already gone."""
    die_with_parent(signal.SIGTERM)
    if os.getppid() != parent_pid:
        sys.exit(EXIT_INTERRUPTED)


def _one(run_dir: str, command: dict, batch: bool = False) -> int:
    """Exit status of one run (raises Terminated or KeyboardInterrupt when stopped)."""
    outcome = execute_run(run_dir, command)
    if outcome.error:
        print(f"{outcome.status}: {outcome.error}", file=sys.stderr)
    if batch:
        print(f"pdsim: run {outcome.status}" + (f" on {outcome.host}" if outcome.host else ""), flush=True)
        if outcome.status in (SKIPPED, BUSY):
            return 0
    return EXIT_CODES[outcome.status]


def _serve(command: dict) -> int:
    """Run the directories named on stdin; answer each with its status on (the original) stdout."""
    answers = os.fdopen(os.dup(1), "w")
    for line in sys.stdin:
        run_dir = line.strip()
        if not run_dir:
            continue
        sys.stdout.flush()
        sys.stderr.flush()
        log = os.open(RunRecord(Path(run_dir)).worker_log, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        os.dup2(log, 1)
        os.dup2(log, 2)
        os.close(log)
        code = _one(run_dir, command)
        sys.stdout.flush()
        sys.stderr.flush()
        answers.write(f"{code}\n")
        answers.flush()
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pdsim.campaign.worker")
    parser.add_argument("run_dir", nargs="?", help="the run to do (without --serve)")
    parser.add_argument("--serve", action="store_true", help="run the directories named on stdin, one per line")
    parser.add_argument("--parent", type=int, help="runner's pid: stop when it dies")
    parser.add_argument("--command", default="null", help="the campaign command, as JSON, for provenance")
    parser.add_argument("--batch", action="store_true", help="a batch system's task: a run already complete or "
                        "being run elsewhere exits 0")
    args = parser.parse_args(argv)
    if (args.run_dir is None) != args.serve:
        parser.error("give a run directory or --serve")
    command = json.loads(args.command)
    try:
        with sigterm_raises():
            if args.parent:
                _die_with_parent(args.parent)
            return _serve(command) if args.serve else _one(args.run_dir, command, args.batch)
    except (Terminated, KeyboardInterrupt):
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
