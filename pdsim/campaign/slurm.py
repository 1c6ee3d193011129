"""The Slurm executor: a campaign's pending runs as one job array, one run a task (docs/campaigns.md, "Slurm").

Each submission is a folder ``<output>/slurm/<stamp>/`` holding the batch script (``job.sbatch``, rendered
from ``templates/slurm.sbatch.j2``), the run directories its tasks run (``runs.txt``, task i on line i + 1)
and the tasks' output (``task-<i>.out``); ``<output>/slurm/jobs.jsonl`` lists the submissions with their job
ids. A task is ``python -m pdsim.campaign.worker --batch RUN_DIR``: it records its run in the run's own
directory, as the local executor's workers do, so the keys, records and results are the same, and the
runner (or ``campaign status`` in another session) reads what happened from the files.

Why a job array and not dask-jobqueue: the tasks are Slurm's own jobs, so they go on when the submitting
process ends (a login node's session closed, the runner killed) and a later ``campaign run`` or ``campaign
status`` picks up what they recorded; ``squeue`` shows one line a run; a cancelled or timed-out task stops
its run only. With dask-jobqueue the scheduler lives in the submitting process, and its end takes the
workers and their running runs with it.

A resubmission leaves out the runs a job of this campaign still has in the queue (``squeue``), so a run is
never queued twice; a task that finds its run complete, or locked by another task, exits 0 at once.
"""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from pdsim.errors import PdsimError
from pdsim.rundir.layout import append_line, atomic_write_text, tail_of
from pdsim.campaign.execute import BUSY, INTERRUPTED, Outcome
from pdsim.campaign.record import COMPLETE, DAMAGED, FAILED, RUNNING, RunRecord, inspect
from pdsim.campaign.slurm_options import SlurmOptions

FOLDER = "slurm"
LEDGER = "jobs.jsonl"
SCRIPT, RUNS = "job.sbatch", "runs.txt"
POLL_S = 2.0
"""How often the runner asks squeue and the run directories while it waits."""
COMMAND_TIMEOUT_S = 60.0
ACTIVE = ("PENDING", "CONFIGURING", "RUNNING", "COMPLETING", "REQUEUED", "REQUEUE_HOLD", "REQUEUE_FED",
          "RESIZING", "SUSPENDED", "STOPPED", "SIGNALING", "STAGE_OUT", "RESV_DEL_HOLD", "SPECIAL_EXIT")
"""squeue states of a task that may still run its run (the others have ended it)."""


_STOPPED = re.compile(r"\*\*\* (?:JOB|STEP) [\d.]+ ON \S+ CANCELLED AT \S+( DUE TO [A-Z ]+?)? \*\*\*")
"""What slurmstepd writes into a task's output when it stops the task."""


class SlurmError(PdsimError):
    """sbatch or squeue refused or failed: its message, and nothing recorded as done."""


@dataclass(frozen=True)
class Task:
    """One array task of a job of this campaign, as squeue last showed it."""

    job_id: str
    index: int
    state: str
    reason: str

    @property
    def name(self) -> str:
        return f"{self.job_id}_{self.index}"


@dataclass(frozen=True)
class Submission:
    job_id: str
    folder: Path
    records: tuple[RunRecord, ...]


# -- submitting ---------------------------------------------------------------------------------------------


def render(campaign_name: str, folder: Path, records: list[RunRecord], command: dict,
           options: SlurmOptions) -> str:
    """The batch script of ``records`` (an array of one task a run)."""
    from pdsim import templates

    env = templates.environment()
    env.filters["q"] = lambda value: shlex.quote(str(value))
    return env.get_template("slurm.sbatch.j2").render(
        campaign=campaign_name, count=len(records), written=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
        script=folder / SCRIPT, job_name=f"pdsim-{Path(campaign_name).stem}"[:64], max_running=options.max_running,
        directory=folder, sbatch_lines=options.sbatch_lines(), setup=options.setup.strip(), cwd=command["cwd"],
        runs_file=folder / RUNS, python=options.python or command["python"],
        command=json.dumps(command, sort_keys=True))


def submit(output_dir: Path, campaign_name: str, records: list[RunRecord], command: dict,
           options: SlurmOptions) -> Submission:
    """Write the submission's folder and ``sbatch`` it; SlurmError with sbatch's message when it refuses (the
    folder is then removed: nothing was submitted)."""
    root = Path(output_dir) / FOLDER
    root.mkdir(parents=True, exist_ok=True)
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    folder = root / stamp
    n = 1
    while folder.exists():
        n += 1
        folder = root / f"{stamp}-{n}"
    folder.mkdir()
    atomic_write_text(folder / RUNS, "".join(f"{r.path}\n" for r in records))
    atomic_write_text(folder / SCRIPT, render(campaign_name, folder, records, command, options))
    try:
        done = _call(["sbatch", "--parsable", str(folder / SCRIPT)])
    except SlurmError:
        import shutil

        shutil.rmtree(folder, ignore_errors=True)
        raise
    job_id = done.stdout.strip().split(";")[0]
    if not job_id.isdigit():
        raise SlurmError(f"sbatch answered {done.stdout.strip()!r}, not a job id")
    line = json.dumps({"job_id": job_id, "folder": folder.name, "keys": [r.key for r in records],
                       "submitted_unix_s": time.time()}, sort_keys=True) + "\n"
    append_line(root / LEDGER, line)
    return Submission(job_id, folder, tuple(records))


def _call(argv: list[str]) -> subprocess.CompletedProcess:
    try:
        done = subprocess.run(argv, capture_output=True, text=True, timeout=COMMAND_TIMEOUT_S)
    except FileNotFoundError:
        raise SlurmError(f"{argv[0]} is not on PATH: the Slurm executor needs Slurm's commands (slurm-client) "
                         "on this machine") from None
    except subprocess.TimeoutExpired:
        raise SlurmError(f"{argv[0]} did not answer in {COMMAND_TIMEOUT_S:g} s") from None
    if done.returncode != 0:
        said = (done.stderr.strip() or done.stdout.strip() or "no message").splitlines()
        raise SlurmError(f"{argv[0]} refused (exit {done.returncode}): " + " / ".join(said[-3:]))
    return done


# -- what the queue holds -----------------------------------------------------------------------------------


def submissions(output_dir: Path) -> list[dict]:
    """The campaign's submissions, oldest first (a damaged line is skipped: the ledger only helps to look)."""
    path = Path(output_dir) / FOLDER / LEDGER
    out = []
    try:
        lines = path.read_text().splitlines()
    except OSError:
        return []
    for line in lines:
        try:
            entry = json.loads(line)
            if isinstance(entry, dict) and str(entry.get("job_id", "")).isdigit() and isinstance(entry.get("keys"), list):
                out.append(entry)
        except ValueError:
            continue
    return out


def queued(output_dir: Path) -> dict[str, Task]:
    """Run key -> the task of this campaign that squeue still holds for it (the latest, if several)."""
    entries = submissions(output_dir)
    if not entries:
        return {}
    by_job = {str(e["job_id"]): e["keys"] for e in entries}
    done = _call(["squeue", "--noheader", "--array", "--all", "--format=%F|%K|%T|%R"])
    out: dict[str, Task] = {}
    for line in done.stdout.splitlines():
        parts = line.strip().split("|")
        if len(parts) != 4 or parts[0] not in by_job:
            continue
        job, index, state, reason = parts
        keys = by_job[job]
        # --array: one line a task, pending ones too, so %K is one index
        if state in ACTIVE and index.isdigit() and int(index) < len(keys):
            out[keys[int(index)]] = Task(job, int(index), state, reason)
    return out


# -- running ------------------------------------------------------------------------------------------------


def run_slurm(records: list[RunRecord], command: dict, events, options: SlurmOptions, output_dir: Path,
              campaign_name: str, detach: bool = False, say=None, running: list[RunRecord] = ()) -> Submission | None:
    """Submit the runs of ``records`` not already queued, then (unless ``detach``) wait for them all,
    reporting each end to ``events``; of ``running`` (runs some process holds) those a task of this campaign
    runs are waited for too. Interrupted while waiting, the jobs go on."""
    say = say or (lambda text: print(f"pdsim: {text}", file=sys.stderr, flush=True))
    already = queued(output_dir)
    records = [*records, *(r for r in running if r.key in already)]
    waiting = [r for r in records if r.key in already]
    fresh = [r for r in records if r.key not in already]
    if waiting:
        jobs = sorted({already[r.key].job_id for r in waiting})
        say(f"{len(waiting)} of these runs are still queued in Slurm job {', '.join(jobs)}: not submitted again")
    submission = None
    if fresh:
        submission = submit(output_dir, campaign_name, fresh, command, options)
        say(f"submitted {len(fresh)} runs as Slurm job array {submission.job_id} "
            f"(script {submission.folder / SCRIPT}; `squeue -j {submission.job_id}` or `pdsim campaign status`)")
    for record in records:
        events.started(record)
    if detach:
        return submission
    _wait(records, events, output_dir, submission, say)
    return submission


QUEUE_PATIENCE_S = 300.0
"""How long the waiting runner bears squeue failing (a controller restarting) before it gives up waiting."""


def _wait(records: list[RunRecord], events, output_dir: Path, submission: Submission | None, say=None) -> None:
    left = {r.key: r for r in records}
    seen: dict[str, Task] = {}
    tasks: dict[str, Task] = {}
    failing_since = None
    while left:
        try:
            tasks = queued(output_dir)
            failing_since = None
        except SlurmError as err:
            # the last answer stands meanwhile: a run is not declared ended because the queue did not answer
            now = time.monotonic()
            if failing_since is None:
                failing_since = now
                if say:
                    say(f"the queue does not answer ({err}); waiting for it")
            elif now - failing_since > QUEUE_PATIENCE_S:
                raise SlurmError(f"squeue has not answered for {QUEUE_PATIENCE_S:g} s ({err}); the jobs go on, "
                                 "run the campaign again to wait for them") from None
            time.sleep(POLL_S)
            continue
        seen.update({k: t for k, t in tasks.items() if k in left})
        for key, record in list(left.items()):
            outcome = _ended(record, tasks.get(key), seen.get(key), submission)
            if outcome is not None:
                del left[key]
                events.finished(outcome)
        events.tick([r for k, r in left.items() if k in tasks and tasks[k].state == "RUNNING"])
        if left:
            time.sleep(POLL_S)


def _ended(record: RunRecord, task: Task | None, last: Task | None, submission: Submission | None) -> Outcome | None:
    """The run's outcome once its task has ended it (None while it may still run)."""
    inspection = inspect(record)
    prov = inspection.provenance or {}
    host = prov.get("host", "")
    if inspection.status == COMPLETE:
        return Outcome(record.key, COMPLETE, wall_s=prov.get("wall_s", float("nan")), host=host)
    if task is not None:
        return None  # queued or running: a failure on record may be an earlier attempt's, which it retries
    if inspection.status in (FAILED, DAMAGED):
        return Outcome(record.key, inspection.status, inspection.reason, host=host)
    if inspection.status == RUNNING:
        return Outcome(record.key, BUSY, "being run by another process", host=host)
    where = f"Slurm task {last.name}" if last else "its Slurm task"
    out = _task_output(record, last, submission)
    stopped = _STOPPED.search(out)
    why = f"cancelled{(stopped.group(1) or '').lower()}" if stopped else "stopped (cancelled, or at its time limit)"
    if prov.get("status") == INTERRUPTED:
        return Outcome(record.key, INTERRUPTED, f"{where} was {why}; run the campaign again to finish it", host=host)
    if stopped:
        # cancelled (or timed out, or its node lost) before the worker reached the run: nothing to record
        return Outcome(record.key, INTERRUPTED, f"{where} was {why} before its run started; run the campaign "
                       "again to finish it", host=host)
    # the task left the queue without recording anything here: it never saw this run directory
    from pdsim.campaign.local import record_crash

    error = (f"{where} ended without running it (is the output directory on a file system the nodes share, at "
             f"the same path?)" + (f"; its output says: {out.splitlines()[-1]}" if out.strip() else ""))
    return Outcome(record.key, FAILED, record_crash(record, error, out), host=host)


def _task_output(record: RunRecord, last: Task | None, submission: Submission | None) -> str:
    folder = None
    if submission is not None and record in submission.records:
        folder, index = submission.folder, submission.records.index(record)
    elif last is not None:
        for entry in submissions(record.path.parent.parent):
            if str(entry["job_id"]) == last.job_id:
                folder, index = record.path.parent.parent / FOLDER / entry["folder"], last.index
    return tail_of(folder / f"task-{index}.out", 20) if folder is not None else ""


def states_text(output_dir: Path, labels: dict[str, str]) -> str:
    """For ``campaign status``: the Slurm states of this campaign's queued runs (empty without submissions)."""
    if not submissions(output_dir):
        return ""
    try:
        tasks = queued(output_dir)
    except SlurmError as err:
        return f"slurm: cannot ask the queue ({err})"
    if not tasks:
        return "slurm: no run of this campaign is in the queue"
    jobs: dict[str, Counter] = {}
    for task in tasks.values():
        jobs.setdefault(task.job_id, Counter())[task.state.lower()] += 1
    lines = ["slurm: " + "; ".join(f"job {job}: " + ", ".join(f"{n} {state}" for state, n in sorted(counts.items()))
                                   for job, counts in sorted(jobs.items()))]
    for key, task in sorted(tasks.items(), key=lambda kv: (kv[1].job_id, kv[1].index)):
        reason = task.reason.strip("()")
        where = (f" on {reason}" if task.state == "RUNNING" else f" ({reason})") if reason not in ("", "None") else ""
        lines.append(f"  {task.state.lower():<10} {task.name:<10} {labels.get(key, '')} [{key}]{where}")
    return "\n".join(lines)
