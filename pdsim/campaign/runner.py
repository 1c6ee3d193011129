"""A campaign from plan to summary: which runs exist, which to run, dispatch, what came of it.

:func:`plan` gives every run its key (the same function a worker uses to check
it); :func:`survey` reads each run's status from its files alone, so
``status`` and ``collect`` never run anything; :func:`run` writes the state
points of the runs to do, hands them to an executor and sums up. Resuming is
by postcondition (signac-flow style): a run is done when its result validates,
so a rerun after any interruption repeats only what has no valid result.
"""

from __future__ import annotations

import json
import os
import sys
from collections import Counter
from dataclasses import dataclass, field

from pdsim import engines
from pdsim.rundir.layout import claim_parent
from pdsim.campaign import provenance
from pdsim.campaign.display import CampaignDisplay
from pdsim.campaign.execute import BUSY, INTERRUPTED, SKIPPED, Outcome, finish_record
from pdsim.campaign.keys import run_key, state_point
from pdsim.campaign.record import (COMPLETE, DAMAGED, FAILED, PENDING, RUNNING, Inspection, RunRecord, first_line,
                                   inspect, write_state)
from pdsim.campaign.spec import Campaign, Point
from pdsim.campaign.states import EXECUTORS  # noqa: F401 (named with the states, for the command line)


def available_cores() -> int:
    """Cores this process may run on (its CPU affinity, which containers and batch systems set),
    the local executor's default number of workers."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except (AttributeError, OSError):
        return os.cpu_count() or 1




@dataclass(frozen=True)
class Planned:
    point: Point
    state: dict
    key: str
    record: RunRecord
    version_checked: bool = True
    """False when the engine was not asked its version (an inspecting command) and the run was matched
    to its recorded run directory by everything else (or, with none recorded, is pending)."""

    @property
    def label(self) -> str:
        return self.point.label


def engine_for(campaign: Campaign, name: str) -> engines.Engine:
    """The engine ``name`` with the campaign's profile for it (e.g. its ``[liggghts]`` table)."""
    return engines.get(name, **campaign.profiles.get(name, {}))


def plan(campaign: Campaign, points: list[Point], run_programs: bool = True) -> list[Planned]:
    """Every point's state point, key and record.

    ``run_programs=False`` (status, collect, reanalyse, the report: commands that inspect a campaign,
    perhaps one someone sent): no program the campaign names is executed. An engine whose version
    only its binary can tell is then not asked: the versions recorded in the campaign's run
    directories stand in for it, and its runs are marked unchecked.
    """
    versions = None
    out = []
    for point in points:
        state = state_point(point.config, engine_for(campaign, point.config.engine), run_programs)
        if state["engine_version"] is not None:
            key = run_key(state)
            out.append(Planned(point, state, key, RunRecord.at(campaign.runs_dir, key)))
            continue
        if versions is None:
            versions = _recorded_versions(campaign)
        candidates = [{**state, "engine_version": v} for v in versions.get(state["engine"], [])]
        found = [c for c in candidates if (campaign.runs_dir / run_key(c)).is_dir()]
        if found:
            state = max(found, key=lambda c: (campaign.runs_dir / run_key(c) / "result.json").exists())
            key = run_key(state)
        elif candidates:
            state = candidates[0]
            key = run_key(state)
        else:
            key = "unchecked-" + run_key(state)[:8]
        out.append(Planned(point, state, key, RunRecord.at(campaign.runs_dir, key), version_checked=False))
    return out


def _recorded_versions(campaign: Campaign) -> dict[str, list[str]]:
    """engine -> the engine versions its runs under the campaign's output were recorded with (in their
    ``state.json``), the most frequent first: an inspecting command's stand-in for asking the engine."""
    counts: dict[str, Counter] = {}
    runs = campaign.runs_dir
    for path in sorted(runs.iterdir()) if runs.is_dir() else []:
        try:
            state = json.loads((path / "state.json").read_text())
            engine, version = state["engine"], state["engine_version"]
        except (OSError, ValueError, KeyError, TypeError):
            continue
        if isinstance(engine, str) and isinstance(version, str):
            counts.setdefault(engine, Counter())[version] += 1
    return {engine: [v for v, _ in c.most_common()] for engine, c in counts.items()}


def say_programs(campaign: Campaign, points: list[Point], stream=None) -> None:
    """Before a command that runs the campaign's engines: which programs they will execute."""
    stream = stream or sys.stderr
    for name in sorted({p.config.engine for p in points}):
        program = engines.program(engine_for(campaign, name))
        if program:
            print(f"pdsim: the {name} runs of {campaign.path.name} execute {program}", file=stream, flush=True)


def survey(planned: list[Planned]) -> dict[str, Inspection]:
    return {p.key: inspect(p.record) for p in planned}


def check_engines(campaign: Campaign, planned: list[Planned]) -> None:
    """Fail before anything starts if an engine the campaign needs is missing here; then let each
    prepare once (the native kernels compile here if they must, and the workers load them from
    numba's cache; already compiled, they are not loaded here, which took about a second)."""
    for name in sorted({p.point.config.engine for p in planned}):
        engine = engine_for(campaign, name)
        engine.check()
        engine.warm_up(lambda text: print(f"pdsim: {text}", file=sys.stderr, flush=True), load=False,
                       configs=[p.point.config for p in planned if p.point.config.engine == name])


@dataclass
class Summary:
    total: int
    outcomes: dict[str, Outcome] = field(default_factory=dict)
    """This invocation's outcomes, by key."""
    before: dict[str, Inspection] = field(default_factory=dict)
    interrupted: bool = False

    def status_of(self, key: str) -> str:
        if key in self.outcomes:
            status = self.outcomes[key].status
            return COMPLETE if status == SKIPPED else status
        return self.before[key].status

    def counts(self) -> Counter:
        return Counter(self.status_of(key) for key in self.before)

    @property
    def all_complete(self) -> bool:
        return self.counts()[COMPLETE] == self.total


class _Events:
    """What the executors report to: the display and the campaign's event log."""

    def __init__(self, campaign: Campaign, summary: Summary, display: CampaignDisplay):
        self.campaign, self.summary, self.display = campaign, summary, display

    def started(self, record: RunRecord) -> None:
        self.display.started(record)

    def finished(self, outcome: Outcome) -> None:
        self.summary.outcomes[outcome.key] = outcome
        provenance.append_event(self.campaign.output_dir, "run_end", key=outcome.key, status=outcome.status,
                                error=first_line(outcome.error), worker_host=outcome.host,
                                wall_s=outcome.wall_s if outcome.wall_s == outcome.wall_s else None)
        self.display.finished(outcome)

    def tick(self, running: list[RunRecord]) -> None:
        self.display.tick(running)


def to_do(planned: list[Planned], before: dict[str, Inspection], retry_failed: bool) -> list[Planned]:
    wanted = {PENDING, FAILED} if retry_failed else {PENDING}
    return [p for p in planned if before[p.key].status in wanted]


def run(campaign: Campaign, planned: list[Planned], *, executor: str = "local", workers: int | None = None,
        scheduler: str | None = None, connect_timeout_s: float = 30.0, retry_failed: bool = False,
        stream=None, slurm=None, detach: bool = False) -> Summary:
    """Run what is not complete; returns the summary (also when interrupted, with ``interrupted`` set).
    ``slurm``: the Slurm executor's :class:`~pdsim.campaign.slurm_options.SlurmOptions` (default: the
    campaign's ``[slurm]``); ``detach``: it submits and returns without waiting."""
    before = survey(planned)
    for p in planned:
        if before[p.key].status == COMPLETE and finish_record(p.record, before[p.key].result):
            before[p.key] = inspect(p.record)
    todo = to_do(planned, before, retry_failed)
    claim_parent(campaign.output_dir, f"{campaign.path.name}: output")
    summary = Summary(total=len(planned), before=before)
    if todo and executor == "local":
        # dask workers and Slurm tasks check their own: the runner may be on a login node without engines
        check_engines(campaign, todo)
    for p in todo:
        write_state(p.record, p.state)
    command = {"argv": list(sys.argv), "python": sys.executable, "cwd": os.getcwd(),
               "campaign": str(campaign.path), "profiles": campaign.profiles}
    counts = Counter(i.status for i in before.values())
    display = CampaignDisplay(len(planned), counts[COMPLETE], len(todo), {p.key: p.label for p in planned},
                              stream=stream)
    events = _Events(campaign, summary, display)
    provenance.append_event(campaign.output_dir, "campaign_start", campaign=str(campaign.path), runs=len(planned),
                            to_do=len(todo), executor=executor, command=command["argv"])
    records = [p.record for p in todo]
    # runs a live process holds: with Slurm, perhaps a task of this campaign, which is then waited for
    held = [p.record for p in planned if before[p.key].status == RUNNING] if executor == "slurm" else []
    try:
        if not records and not held:
            pass
        elif executor == "local":
            from pdsim.campaign.local import run_local

            run_local(records, command, events, workers or available_cores())
        elif executor == "dask":
            from pdsim.campaign.cluster import run_dask

            if not scheduler:
                raise ValueError("the dask executor needs --scheduler ADDRESS")
            run_dask(records, command, events, scheduler, connect_timeout_s)
        elif executor == "slurm":
            from pdsim.campaign.slurm import run_slurm
            from pdsim.campaign.slurm_options import SlurmOptions

            run_slurm(records, command, events, slurm or campaign.slurm or SlurmOptions(), campaign.output_dir,
                      campaign.path.name, detach=detach, running=held)
        else:
            raise ValueError(f"unknown executor {executor!r}; choose one of {', '.join(EXECUTORS)}")
    except BaseException:
        summary.interrupted = True
        raise
    finally:
        display.close()
        provenance.append_event(campaign.output_dir, "campaign_end", campaign=str(campaign.path),
                                interrupted=summary.interrupted,
                                # a run's status "interrupted" is not the campaign's: counted apart
                                **{("runs_" + k if k == INTERRUPTED else k): n for k, n in summary.counts().items()})
    return summary


def describe(summary: Summary, planned: list[Planned]) -> str:
    """The end-of-command summary: counts, then every run that is not complete and why."""
    counts = summary.counts()
    ran = sum(1 for o in summary.outcomes.values() if o.status in (COMPLETE, FAILED))
    lines = [f"{summary.total} runs: " + ", ".join(f"{counts[s]} {s}" for s in
                                                   (COMPLETE, FAILED, DAMAGED, RUNNING, BUSY, INTERRUPTED, PENDING)
                                                   if counts[s]) + f" ({ran} run now)"]
    for p in planned:
        status = summary.status_of(p.key)
        if status == COMPLETE:
            continue
        reason = summary.outcomes[p.key].error if p.key in summary.outcomes else summary.before[p.key].reason
        note = {BUSY: "being run by another process", RUNNING: "being run by another process",
                PENDING: "not run", INTERRUPTED: "interrupted; rerun to finish it"}.get(status, "")
        text = first_line(reason) or note
        lines.append(f"  {status:<11} {p.label} [{p.key}]" + (f": {text}" if text else ""))
    if counts[FAILED]:
        lines.append("  failed runs keep their error, log tail and files in runs/<key>/; redo them with --retry-failed")
    if counts[DAMAGED]:
        lines.append("  damaged runs are never reused or overwritten: inspect them, then delete the directory")
    return "\n".join(lines)
