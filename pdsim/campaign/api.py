"""A campaign from Python: the same file, plan, runs and table as ``pdsim campaign``.

    campaign = Campaign.from_file("campaigns/demo.toml")
    campaign.plan()                # one row per run: its swept values, key, status and directory
    campaign.run(workers=2)        # what is not complete; resumable, as the command is
    campaign.status()              # {"complete": 10, "pending": 0, ...}
    campaign.table(pooled=True)    # a pandas DataFrame: one row per state point, seeds pooled
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from pdsim.campaign import spec
from pdsim.campaign.states import STATUSES


class Campaign:
    """One campaign file, read and checked; its runs are planned afresh at each call (the files decide
    what is complete, so another process running the campaign meanwhile is seen)."""

    def __init__(self, parsed: spec.Campaign, points: list[spec.Point]):
        self.spec = parsed
        self.points = points

    @classmethod
    def from_file(cls, path: Path | str) -> "Campaign":
        """Read ``path``; bad input raises :class:`~pdsim.campaign.errors.CampaignError` naming the key."""
        return cls(*spec.load(Path(path)))

    @property
    def output_dir(self) -> Path:
        return self.spec.output_dir

    def _planned(self, run_programs: bool = False):
        # inspecting (plan, status, table) runs no program the file names; only run() does
        from pdsim.campaign.runner import plan

        if self.spec.ensemble is not None:
            from pdsim.campaign import ensembles

            return ensembles.grown(self.spec, run_programs=run_programs)
        return plan(self.spec, self.points, run_programs=run_programs)

    def plan(self):
        """A DataFrame, one row per run in the file's order: swept values, ``label``, ``key``, ``status``
        (complete, failed, running, pending, damaged) and ``run_dir``."""
        import pandas as pd

        from pdsim.campaign.runner import survey

        planned = self._planned()
        inspections = survey(planned)
        return pd.DataFrame([{**p.point.params, "label": p.label, "key": p.key,
                              "status": inspections[p.key].status, "run_dir": str(p.record.path)}
                             for p in planned])

    def status(self) -> dict[str, int]:
        """How many runs are in each state."""
        from pdsim.campaign.runner import survey

        counts = Counter(i.status for i in survey(self._planned()).values())
        return {state: counts[state] for state in STATUSES}

    def run(self, workers: int | None = None, executor: str = "local", scheduler: str | None = None,
            retry_failed: bool = False):
        """Run what is not complete (``workers`` processes here, or a dask ``scheduler``); returns the
        runner's summary. Progress goes to stderr; an interrupt keeps every finished run."""
        from pdsim.campaign.runner import run, say_programs

        say_programs(self.spec, self.points)

        def run_planned(planned):
            return run(self.spec, planned, executor=executor, workers=workers, scheduler=scheduler,
                       retry_failed=retry_failed)

        if self.spec.ensemble is not None:
            from pdsim.campaign import ensembles

            return ensembles.run(self.spec, run_planned)[0]
        return run_planned(self._planned(run_programs=True))

    def table(self, pooled: bool = False):
        """The collected table (what ``pdsim campaign collect`` writes) as a pandas DataFrame: one row per
        run, or with ``pooled`` one row per state point with its seeds combined (``*_err`` is the larger
        of the seed spread's standard error and the pooled run errors). A campaign without a seed axis
        has no pooled rows: ``pooled=True`` then gives its runs."""
        runs, seeds = self.tables()
        return seeds if pooled else runs

    def tables(self):
        """:meth:`table` of the runs and of the pooled points, from one survey of the run directories."""
        from pdsim.campaign.runner import survey
        from pdsim.campaign.table import table

        planned = self._planned()
        frame = table(planned, survey(planned), self.spec.ensemble)
        runs = frame[frame["row"] == "run"].reset_index(drop=True)
        if not (frame["row"] == "pooled").any():
            return runs, runs
        return runs, frame[frame["row"] == "pooled"].reset_index(drop=True)

    def __repr__(self) -> str:
        return f"Campaign({str(self.spec.path)!r}, {len(self.points)} runs)"
