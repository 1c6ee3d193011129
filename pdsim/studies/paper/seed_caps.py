"""Where an ensemble campaign's seed cap bound: its points that did not reach their target error.

An ensemble campaign (Figs. 2 and 4) adds seeds at each of its points until the pooled error of
m/m_p is at most its target, or the cap on seeds is reached (:func:`pdsim.analysis.ensemble.decide`).
The report says, per campaign, how many points reached the target and which stopped at the cap,
with the error they stopped at: a point at the cap is quoted with a larger error than the target.
"""

from __future__ import annotations

import math

from pdsim.analysis import ensemble
from pdsim.studies.paper.labels import LABELS
from pdsim.studies.paper.study import OWN_SECTION, RECORD_FIELDS, Study


INTRO = ("The ensemble campaigns add seeds at each point until m/m_p is known to their target from the seeds' "
         "spread, or the cap is reached; the points at the cap are quoted with the larger error they stopped at.")
"""What the report's section says before its lines."""


def lines(study: Study) -> list[str]:
    """One sentence per ensemble campaign of the paper's figures in ``study`` (the factorial's cells
    have their own section, :mod:`.negative_mass`)."""
    out = []
    for source in study.sources:
        if source.name in OWN_SECTION:
            continue
        target = source.ensemble
        runs = study.of_campaign(source.name)
        if target is None or runs.empty or "point" not in runs:
            continue
        capped, short, reached = [], [], 0
        # as records once, of the fields the rule reads (a runs table has about a hundred columns)
        records = runs[[c for c in RECORD_FIELDS if c in runs.columns]].to_dict("records")
        for positions in runs.groupby("point", sort=False).indices.values():
            group = [records[i] for i in positions]
            decision = ensemble.decide(target, group)
            if decision.reason == ensemble.TARGET_REACHED:
                reached += 1
                continue
            first = runs.iloc[positions[0]]
            err = decision.errors.get("m_over_mp", math.inf)
            # a campaign still running (or read without its invalid runs) may ask for more seeds yet
            (capped if decision.reason == ensemble.CAP_REACHED else short).append(
                (first["confinement"], float(first["target_accel_g"]), decision.pooled_seeds, len(group), err))
        total = reached + len(capped) + len(short)
        text = (f"{source.name} (m/m_p to ±{target.error:g} from {target.min_seeds}–{target.max_seeds} seeds): "
                f"{reached} of {total} points reached it")
        if capped:
            text += f"; {len(capped)} stopped at the cap: " + _points(capped)
        if short:
            text += f"; {len(short)} short of it, with more seeds to run: " + _points(short)
        out.append(text + ".")
    return out


def _points(points: list) -> str:
    return ", ".join(
        f"{LABELS.get(conf, conf)} {accel:.3g} g (±{err:.3f}, {used} of {n} seeds pooled)" if math.isfinite(err)
        else f"{LABELS.get(conf, conf)} {accel:.3g} g (no error: {used} of {n} seeds steady)"
        for conf, accel, used, n, err in sorted(points))
