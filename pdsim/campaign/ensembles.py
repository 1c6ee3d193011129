"""A campaign of adaptive ensembles (``[sweep] seeds = "auto"``): every state point gets seeds until its
pooled error reaches the target (:mod:`pdsim.analysis.ensemble`).

The loop: plan the seeds each point has so far (the first ``min_seeds`` to begin with), run what is not
complete (in parallel, on the campaign's executor), decide per point from its finished runs, and
plan again with the seeds the decisions add. A run's key does not depend on how many seeds its point
has, and a decision depends only on finished runs, so a campaign stopped mid-ensemble and started
again finds its runs, makes the same decisions and goes on where it stopped. Commands that only
inspect (``status``, ``collect``) grow the plan the same way, as far as finished runs take it.
"""

from __future__ import annotations

import dataclasses

from pdsim.analysis import ensemble
from pdsim.campaign import keys, spec
from pdsim.campaign.record import COMPLETE
from pdsim.campaign.runner import Planned, plan, survey


def decisions(campaign: spec.Campaign, planned: list[Planned], inspections: dict) -> dict[str, ensemble.Decision]:
    """State point (:func:`spec.state_label`) -> the decision its finished runs give."""
    groups: dict[str, list] = {}
    for p in planned:
        inspection = inspections[p.key]
        runs = groups.setdefault(spec.state_label(p.point.params), [])
        if inspection.status == COMPLETE and inspection.result is not None:
            runs.append(inspection.result)
    return {label: ensemble.decide(campaign.ensemble, runs) for label, runs in groups.items()}


def _wanted(planned: list[Planned], found: dict[str, ensemble.Decision]) -> dict[str, int]:
    have: dict[str, int] = {}
    for p in planned:
        label = spec.state_label(p.point.params)
        have[label] = have.get(label, 0) + 1
    return {label: have[label] + d.more for label, d in found.items() if not d.done and d.more}


def grown(campaign: spec.Campaign, run_programs: bool = False) -> list[Planned]:
    """The plan with every seed the finished runs' decisions have asked for (what is on disk decides)."""
    seeds: dict[str, int] = {}
    # nothing runs here: a run planned and inspected in one round is the same in the next
    known_plans: dict[str, Planned] = {}
    known: dict = {}
    while True:
        points = spec.expand(campaign, seeds)
        ids = [keys.canonical_json(keys.normalise(pt.config.to_dict())) for pt in points]
        fresh = {i: pt for pt, i in zip(points, ids) if i not in known_plans}
        known_plans.update(zip(fresh, plan(campaign, list(fresh.values()), run_programs=run_programs)))
        # the point of this round (its index among the runs moves as seeds are added)
        planned = [dataclasses.replace(known_plans[i], point=pt) for pt, i in zip(points, ids)]
        known.update(survey([p for p in planned if p.key not in known]))
        inspections = {p.key: known[p.key] for p in planned}
        pending = [p for p in planned if inspections[p.key].status != COMPLETE]
        wanted = _wanted(planned, decisions(campaign, planned, inspections))
        if pending or not wanted:
            return planned
        seeds.update(wanted)


def run(campaign: spec.Campaign, run_planned, say=None):
    """Run the ensembles to their targets: ``run_planned(planned)`` runs what is not complete of a plan and
    returns the runner's summary. Returns (the last summary, the final plan, the decisions)."""
    planned = grown(campaign, run_programs=True)
    while True:
        summary = run_planned(planned)
        if summary.interrupted or not summary.all_complete:
            return summary, planned, None
        found = decisions(campaign, planned, survey(planned))
        wanted = _wanted(planned, found)
        if not wanted:
            return summary, planned, found
        if say is not None:
            say(f"ensembles: {len(wanted)} state points need more seeds ("
                + ", ".join(f"{label}: {n}" for label, n in list(wanted.items())[:4])
                + (", ..." if len(wanted) > 4 else "") + ")")
        seeds = {spec.state_label(p.point.params): 0 for p in planned}
        for p in planned:
            seeds[spec.state_label(p.point.params)] += 1
        seeds.update(wanted)
        planned = plan(campaign, spec.expand(campaign, seeds), run_programs=True)


def summary_lines(found: dict[str, ensemble.Decision]) -> list[str]:
    """One line per state point: how many seeds, why it stopped."""
    capped = [label for label, d in found.items() if d.reason == ensemble.CAP_REACHED]
    lines = [f"ensembles: {len(found) - len(capped)} of {len(found)} state points reached the target"
             + (f"; {len(capped)} stopped at the seed cap" if capped else "")]
    lines += [f"  {label}: {d.describe()}" for label, d in found.items()]
    return lines
