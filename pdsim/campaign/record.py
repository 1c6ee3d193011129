"""One run of a campaign on disk, ``<output>/runs/<key>/``, and what state it is in.

Besides the files of :mod:`pdsim.rundir.layout` (config.json, the rendered deck,
log.liggghts, stdout.txt, timeseries.npz, result.json) a campaign run holds:

    state.json        the normalised state point; its hash is the directory name
    provenance.json   versions, commit, host, times, command; error and log tail if it failed
    progress.json     steps done, updated about once a second while it runs
    worker.log        the output of the worker process (local executor)
    samples.txt.gz    the engine's raw samples, compressed once the run is complete
    .lock             held (flock) by the process running it

A run is *complete* when result.json exists and validates: it parses, its
directory still hashes to its name, config.json agrees with state.json, and
the result has the steps and time step this code derives from the
configuration. A run whose files disagree is *damaged* and never reused or
overwritten; a run that failed is *failed* (redone with --retry-failed); one
locked by a live process is *running*; anything else, including a run whose
runner was killed, is *pending*.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from pdsim.analysis.result import Result
from pdsim.model.config import RunConfig
from pdsim.errors import ConfigError
from pdsim.rundir.layout import LOCK, RunDir, damaged_archive, hold, is_held, write_json
from pdsim.campaign.errors import RecordMismatch
from pdsim.campaign.keys import normalise, run_key
from pdsim.model import timestep
from pdsim.campaign.states import COMPLETE, DAMAGED, FAILED, PENDING, RUNNING, STATUSES  # noqa: F401 (the states, here too)


@dataclass(frozen=True)
class RunRecord:
    path: Path

    def __post_init__(self):
        object.__setattr__(self, "path", Path(self.path).resolve())

    @classmethod
    def at(cls, runs_dir: Path, key: str) -> "RunRecord":
        return cls(Path(runs_dir) / key)

    @property
    def key(self) -> str:
        return self.path.name

    @property
    def run_dir(self) -> RunDir:
        return RunDir(self.path)

    @property
    def state_file(self) -> Path:
        return self.path / "state.json"

    @property
    def provenance_file(self) -> Path:
        return self.path / "provenance.json"

    @property
    def progress_file(self) -> Path:
        return self.path / "progress.json"

    @property
    def worker_log(self) -> Path:
        return self.path / "worker.log"

    @property
    def samples_gz(self) -> Path:
        return self.path / "samples.txt.gz"

    @property
    def lock_file(self) -> Path:
        return self.path / LOCK


@dataclass(frozen=True)
class Inspection:
    status: str
    reason: str = ""
    """Why it is damaged, or the first line of the error it failed with."""
    result: Result | None = None
    provenance: dict | None = None


def first_line(text: str | None) -> str:
    return (text or "").strip().splitlines()[0] if (text or "").strip() else ""


def _read_json(path: Path):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise RecordMismatch(path.parent, f"{path.name} is unreadable ({err})") from err


def write_state(record: RunRecord, state: dict) -> None:
    """Create the run directory with its state point, or check the one already there."""
    if run_key(state) != record.key:
        raise ValueError(f"state point hashes to {run_key(state)}, not to {record.key}")
    if record.state_file.exists():
        read_state(record)
        return
    record.path.mkdir(parents=True, exist_ok=True)
    record.run_dir.mark()  # a campaign's run directory is pdsim's: the run may use it
    write_json(record.state_file, normalise(state))


def read_state(record: RunRecord) -> dict:
    """The state point, after checking that it still hashes to the directory's name."""
    state = _read_json(record.state_file)
    if not isinstance(state, dict) or not isinstance(state.get("config"), dict):
        raise RecordMismatch(record.path, "state.json is not a state point (not an object with a config)")
    try:
        key = run_key(state)
    except (TypeError, ValueError) as err:
        raise RecordMismatch(record.path, f"state.json is not a state point ({err})") from err
    if key != record.key:
        raise RecordMismatch(
            record.path, f"state.json hashes to {key}, not to the directory name {record.key} (edited or corrupted)"
        )
    return state


def config_of(record: RunRecord, state: dict) -> RunConfig:
    try:
        return RunConfig.from_dict(state["config"])
    except (KeyError, TypeError, ConfigError) as err:
        raise RecordMismatch(record.path, f"state.json's config is not a valid RunConfig ({err})") from err


def measured_settle_steps(result: Result, config: RunConfig) -> int | None:
    """The settling an automatic run measured (``settle_s = "auto"`` ends where the bed settled), if it is
    one the time grid allows: whole samples, at most the cap and one sample more (a lid's last step); else
    None (the planned settling, which then will not match)."""
    if not config.settle_auto or not math.isfinite(result.settle_time_s):
        return None
    grid = timestep.time_grid(config)
    steps = round(result.settle_time_s / grid.dt_s)
    if steps % grid.steps_per_sample or not 0 <= steps <= grid.settle_steps + grid.steps_per_sample:
        return None
    return steps


def check_result(record: RunRecord, state: dict, config: RunConfig) -> Result:
    """The run's result if it is complete and consistent; RecordMismatch otherwise."""
    run_dir = record.run_dir
    stored = _read_json(run_dir.config)
    try:
        same = normalise(RunConfig.from_dict(stored).to_dict()) == state["config"]
    except (TypeError, ValueError, ConfigError) as err:
        raise RecordMismatch(record.path, f"config.json is not a valid RunConfig ({err})") from err
    if not same:
        raise RecordMismatch(record.path, "config.json differs from state.json (edited?)")
    try:
        result = Result.from_dict(_read_json(run_dir.result))
    except (TypeError, ValueError) as err:
        raise RecordMismatch(record.path, f"result.json is not a pdsim result ({err})") from err
    periods = result.n_periods if config.adaptive and config.periods <= result.n_periods <= config.planned_periods \
        else config.periods
    settle_steps = measured_settle_steps(result, config)
    expected = (config.confinement, timestep.total_steps_for(config, periods, settle_steps), periods, config.transient)
    found = (result.confinement, result.steps, result.n_periods, result.transient_periods)
    if found != expected or not math.isclose(result.dt_s, timestep.time_grid(config).dt_s, rel_tol=1e-9):
        raise RecordMismatch(
            record.path,
            f"result.json was made with (confinement, steps, periods, transient, dt) = {found + (result.dt_s,)}, "
            f"but this code derives {expected + (timestep.time_grid(config).dt_s,)} from the same parameters",
        )
    # periods.npz came later than the first finished runs: missing, it is written by a reanalysis
    for archive in (run_dir.timeseries, *([run_dir.periods] if run_dir.periods.exists() else [])):
        why = damaged_archive(archive)
        if why:
            raise RecordMismatch(record.path, f"result.json exists but {why}")
    return result


def read_provenance(record: RunRecord) -> dict | None:
    if not record.provenance_file.exists():
        return None
    try:
        data = json.loads(record.provenance_file.read_text())
    except (OSError, ValueError):
        return None  # written atomically, so only a hand edit gets here; it only informs
    return data if isinstance(data, dict) else None


def locked(record: RunRecord):
    """Hold the run directory's lock for the body (:func:`pdsim.rundir.layout.hold`); yields False
    (and holds nothing) if another process has it."""
    return hold(record.path)


def is_locked(record: RunRecord) -> bool:
    return is_held(record.path)


def inspect(record: RunRecord) -> Inspection:
    """The run's status, from its files alone."""
    if not record.state_file.exists():
        if record.run_dir.result.exists():
            return Inspection(DAMAGED, reason="result.json exists but state.json is missing: the run's identity "
                                              "cannot be checked")
        return Inspection(PENDING)
    try:
        state = read_state(record)
        config = config_of(record, state)
        if record.run_dir.result.exists():
            return Inspection(COMPLETE, result=check_result(record, state, config),
                              provenance=read_provenance(record))
    except RecordMismatch as err:
        return Inspection(DAMAGED, reason=err.reason)
    provenance = read_provenance(record)
    if is_locked(record):
        return Inspection(RUNNING, provenance=provenance)
    if provenance and provenance.get("status") == FAILED:
        return Inspection(FAILED, reason=first_line(provenance.get("error")), provenance=provenance)
    return Inspection(PENDING, provenance=provenance)
