"""``pdsim campaign verify FILE``: rerun finished runs and compare them with what was recorded.

Reproducible means checked: a run of the same configuration with the same
code and engine gives the same numbers, bit for bit. Verify picks finished
runs of a campaign (all, or ``--sample N`` at random), reruns each in a scratch
directory with the pdsim and engines installed now, and reports every result
field that differs, with the provenance of both (pdsim version and commit,
engine version). It looks at every run directory whose configuration is a
point of the campaign, including runs recorded under an older engine version
(whose keys the current plan no longer reaches): that is how a user tells
whether a new LIGGGHTS, numba or pdsim changed their study.
"""

from __future__ import annotations

import math
import random
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from pdsim.run import simulate
from pdsim.campaign import provenance
from pdsim.campaign.errors import RecordMismatch
from pdsim.campaign.keys import canonical_json, normalise
from pdsim.campaign.record import RunRecord, check_result, config_of, read_provenance, read_state
from pdsim.campaign.runner import engine_for
from pdsim.campaign.spec import Campaign, Point

IGNORED = ("wall_s", "workdir")
"""Result fields that describe the run, not its numbers."""


@dataclass
class Verdict:
    key: str
    label: str
    differences: dict = field(default_factory=dict)
    """Field -> (recorded, rerun)."""
    recorded: dict = field(default_factory=dict)
    now: dict = field(default_factory=dict)

    @property
    def identical(self) -> bool:
        return not self.differences


def finished_runs(campaign: Campaign, points: list[Point]) -> list[tuple[RunRecord, Point]]:
    """Every complete run directory whose configuration is a point of ``campaign``, in campaign order."""
    wanted = {canonical_json(normalise(p.config.to_dict())): p for p in points}
    found = []
    runs = campaign.runs_dir
    for path in sorted(runs.iterdir()) if runs.is_dir() else []:
        record = RunRecord(path)
        if not (record.state_file.exists() and record.run_dir.result.exists()):
            continue
        try:
            state = read_state(record)
            config = config_of(record, state)
            check_result(record, state, config)
        except RecordMismatch:
            continue  # damaged runs are status's business, not something to reproduce
        point = wanted.get(canonical_json(normalise(config.to_dict())))
        if point is not None:
            found.append((record, point))
    return sorted(found, key=lambda item: item[1].index)


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def compare(recorded: dict, rerun: dict) -> dict:
    """Fields whose values differ (exactly: the same run must give the same doubles)."""
    return {name: (recorded.get(name), rerun.get(name)) for name in sorted(set(recorded) | set(rerun))
            if name not in IGNORED and not _same(recorded.get(name), rerun.get(name))}


def verify(campaign: Campaign, points: list[Point], sample: int | None = None, seed: int = 0,
           scratch: Path | None = None, stream=None) -> list[Verdict]:
    """Rerun the chosen finished runs; one verdict each, printed as it comes."""
    from pdsim.analysis.result import Result
    import json

    stream = stream or sys.stderr
    runs = finished_runs(campaign, points)
    if sample is not None and sample < len(runs):
        runs = sorted(random.Random(seed).sample(runs, sample), key=lambda item: item[1].index)
    verdicts = []
    with tempfile.TemporaryDirectory(prefix="pdsim-verify-", dir=scratch) as tmp:
        for n, (record, point) in enumerate(runs, start=1):
            recorded = Result.from_dict(json.loads(record.run_dir.result.read_text())).to_dict()
            engine = engine_for(campaign, point.config.engine)
            rerun = simulate(point.config, Path(tmp) / record.key, engine=engine).to_dict()
            prov = read_provenance(record) or {}
            verdict = Verdict(
                key=record.key, label=point.label, differences=compare(recorded, rerun),
                recorded={k: prov.get(k) for k in ("pdsim_version", "git_commit", "engine_version", "host")},
                now={**{k: v for k, v in provenance.code_state().items() if k != "git_dirty"},
                     "engine_version": engine.version(), "host": provenance.socket.gethostname()},
            )
            verdicts.append(verdict)
            word = "identical" if verdict.identical else f"DIFFERS in {len(verdict.differences)} fields"
            print(f"[{n}/{len(runs)}] {point.label} [{record.key}]: {word}", file=stream, flush=True)
    return verdicts


def describe(verdicts: list[Verdict]) -> str:
    same = sum(v.identical for v in verdicts)
    lines = [f"{len(verdicts)} runs rerun: {same} identical, {len(verdicts) - same} differ"]
    for v in verdicts:
        if v.identical:
            continue
        lines.append(f"  {v.label} [{v.key}]")
        for name, (old, new) in v.differences.items():
            lines.append(f"    {name}: recorded {old!r}, rerun {new!r}")
        lines.append(f"    recorded with {v.recorded}")
        lines.append(f"    rerun with    {v.now}")
    return "\n".join(lines)
