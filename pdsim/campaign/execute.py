"""One campaign run, end to end: lock, re-check, simulate, record. The same for both executors.

:func:`execute_run` is what a local worker process runs and what a dask task
runs. It takes the run directory (whose state.json the runner wrote) and
never raises for a failed run: the failure is recorded in provenance.json and
returned. Only an interruption (a signal turned into an exception) propagates,
after the run is marked 'interrupted'.
"""

from __future__ import annotations

import gzip
import json
import socket
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from pdsim import engines
from pdsim.rundir.layout import atomic_write_bytes, atomic_write_text, write_json
from pdsim.campaign import provenance
from pdsim.campaign.errors import RecordMismatch
from pdsim.campaign.keys import run_key, state_point
from pdsim.campaign.record import COMPLETE, DAMAGED, FAILED, RunRecord, check_result, config_of, locked, read_provenance, read_state

SKIPPED, BUSY, INTERRUPTED = "skipped", "busy", "interrupted"
"""Outcomes besides complete / failed / damaged: already complete; another process has it; stopped."""


@dataclass(frozen=True)
class Outcome:
    key: str
    status: str
    error: str = ""
    wall_s: float = float("nan")
    host: str = ""


class FileProgress:
    """Engine progress into progress.json, at most once a second, for the campaign display."""

    def __init__(self, path: Path, min_interval_s: float = 1.0):
        self.path = Path(path)
        self.min_interval_s = min_interval_s
        self._last = 0.0

    def __call__(self, done: int, total: int, elapsed_s: float) -> None:
        now = time.monotonic()
        if now - self._last < self.min_interval_s and done < total:
            return
        self._last = now
        atomic_write_text(self.path, json.dumps({"done": done, "total": total, "elapsed_s": elapsed_s}))


def execute_run(path: str | Path, command: dict | None = None) -> Outcome:
    """Run the campaign run in ``path`` unless it is complete or another process is running it."""
    record = RunRecord(Path(path))
    host = socket.gethostname()
    if not record.state_file.exists():
        return Outcome(record.key, FAILED, f"{record.state_file} does not exist (is the output directory "
                       "on a file system this worker shares with the runner, at the same path?)", host=host)
    with locked(record) as mine:
        if not mine:
            return Outcome(record.key, BUSY, host=host)
        try:
            state = read_state(record)
            config = config_of(record, state)
            if record.run_dir.result.exists():
                check_result(record, state, config)
                return Outcome(record.key, SKIPPED, host=host)
        except RecordMismatch as err:
            return Outcome(record.key, DAMAGED, err.reason, host=host)
        profile = ((command or {}).get("profiles") or {}).get(config.engine, {})
        try:
            engine = engines.get(config.engine, **profile)
            record_start = provenance.started(state, record.key, command, engine)
            # The key was computed where the campaign was planned; a worker with another pdsim
            # model or another engine build would produce a different run under this key.
            here = run_key(state_point(config, engine))
        except Exception as err:  # the engine is missing or broken on this worker
            record_start = provenance.started(state, record.key, command, None)
            error = f"{type(err).__name__}: {err}"
            write_json(record.provenance_file, provenance.ended(record_start, FAILED, error=error))
            return Outcome(record.key, FAILED, error, host=host)
        if here != record.key:
            error = (f"this process gives the run another key ({here}): its pdsim model, deck templates "
                     f"or {config.engine} version differ from the runner's; run the same pdsim and engine everywhere")
            write_json(record.provenance_file, provenance.ended(record_start, FAILED, error=error))
            return Outcome(record.key, FAILED, error, host=host)
        write_json(record.provenance_file, record_start)
        record.progress_file.unlink(missing_ok=True)
        record.run_dir.mark()
        # here, not at the top: inspecting a campaign (status, plan) imports this module, not the analysis
        from pdsim.run import simulate

        try:
            result = simulate(config, record.path, progress=FileProgress(record.progress_file), engine=engine)
        except Exception as err:
            tail = getattr(err, "log_tail", "") or record.run_dir.tail()
            error = f"{type(err).__name__}: {err}"
            write_json(record.provenance_file, provenance.ended(
                record_start, FAILED, error=error, log_tail=tail, traceback=traceback.format_exc()))
            return Outcome(record.key, FAILED, error, host=host)
        except BaseException:
            write_json(record.provenance_file, provenance.ended(record_start, INTERRUPTED))
            raise
        _compress_samples(record)
        final = provenance.ended(record_start, COMPLETE, result_valid=result.valid,
                                 invalid_reason=result.invalid_reason, engine_wall_s=result.wall_s)
        write_json(record.provenance_file, final)
        return Outcome(record.key, COMPLETE, wall_s=final["wall_s"], host=host)


def finish_record(record: RunRecord, result) -> bool:
    """Complete the provenance of a run whose result exists but whose worker was stopped before
    recording the end (killed in the moment between the two writes). Returns whether it did.

    The end time is result.json's modification time, the last thing the run wrote.
    """
    prov = read_provenance(record)
    if prov is None or prov.get("status") == COMPLETE or "start_unix_s" not in prov:
        return False
    with locked(record) as mine:
        if not mine:
            return False
        _compress_samples(record)
        write_json(record.provenance_file, provenance.ended(
            prov, COMPLETE, end_unix_s=record.run_dir.result.stat().st_mtime, result_valid=result.valid,
            invalid_reason=result.invalid_reason, engine_wall_s=result.wall_s,
            note="the run finished but its worker was stopped before recording the end; end time is result.json's"))
    return True


def _compress_samples(record: RunRecord) -> None:
    """Keep the raw samples, compressed: at paper length they are tens of MB of text per run."""
    raw = record.run_dir.samples
    if raw.exists():
        atomic_write_bytes(record.samples_gz, gzip.compress(raw.read_bytes(), compresslevel=6))
        raw.unlink()
