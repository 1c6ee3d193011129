"""The best designs of a study confirmed by direct runs, with seeds the study did not use.

The study scores each design on its own seeds, and picks the best of many noisy scores: the best's score
is the likeliest of all to have come out high by chance. The top ``confirm`` designs are therefore run
again with ``confirm_seeds`` fresh seeds (numbered from ``seeds + 1``):

- a point objective: the design at its operating point, scored as in the study
  (:func:`pdsim.design.objectives.of_point`);
- a response objective: not its surfaces again but the damper on its structure itself, driven at the
  envelope's level at its predicted peak frequency and one step either side
  (:func:`pdsim.design.spec.direct_of`), the largest response measured there scored against the primary
  alone's peak (:func:`pdsim.design.objectives.of_direct`).

Each design's confirmation is a campaign file in the output's ``confirm/`` (one runs folder for all), so
a killed optimiser resumes reusing its finished runs, and a study with a raised budget confirms its new
best designs, reusing those confirmed before.
"""

from __future__ import annotations

import math
from pathlib import Path

from pdsim.analysis import pooling
from pdsim.design import objectives, trials
from pdsim.design.spec import Plan, config_of, direct_of

FOLDER = "confirm"
"""The folder of the output the confirmations' campaign files stand in."""
RUNS = "confirm.out"
"""The one runs folder of every confirmation, beside their files."""
STEP = 0.01
"""The least step, a share of the peak frequency, between a response objective's confirmation frequencies:
within about 1 % of its top a resonance of Q up to 40 gives at least 80 % of its peak, so one of the three
frequencies lands near the top when the predicted frequency is that close."""


def frequencies(plan: Plan, peak_hz: float, peak_hz_err: float) -> list[float]:
    """A response objective's confirmation frequencies: the predicted peak, and a step either side (its
    error, or :data:`STEP` of it if larger), within the band; rounded to 0.01 Hz, so that a campaign
    file reads as what ran."""
    step = max(peak_hz_err if math.isfinite(peak_hz_err) else 0.0, STEP * peak_hz)
    lo, hi = plan.envelope.band_hz
    return sorted({round(min(max(f, lo), hi), 2) for f in (peak_hz - step, peak_hz, peak_hz + step)})


def campaign_file(plan: Plan, design: int, params: dict, at_hz: list[float] | None = None) -> Path:
    """The confirmation campaign of design ``design`` (``params``: its searched fields' values) in the
    output's :data:`FOLDER`: its configuration at the operating point, or (a response objective) its
    direct runs at the frequencies ``at_hz``, with the fresh seeds."""
    folder = plan.output / FOLDER
    folder.mkdir(parents=True, exist_ok=True)
    first = plan.seeds + 1
    sweep = {"seeds": plan.confirm_seeds}
    if plan.envelope is None:
        base = config_of(plan, params, first).to_dict()
    else:
        base = direct_of(plan, params, first, at_hz[0]).to_dict()
        base.pop("frequency_hz")
        sweep = {"frequency_hz": list(at_hz), **sweep}
    seeds = f"seeds {first}-{first + plan.confirm_seeds - 1}"
    return trials.write_campaign(folder / f"design_{design:04d}.toml", {
        "description": f"confirming design {design}: {params}, {seeds}", "output": RUNS, "base": base,
        "sweep": sweep})


def one(plan: Plan, row, workers: int | None) -> dict:
    """Confirm one design (``row``: its row of the ranking, with a response objective's predicted peak):
    its confirmation's campaign run (or reused) and scored; a row of the confirmation's columns."""
    from pdsim.campaign.api import Campaign
    from pdsim.design.optimize import plain

    design = int(row["design"])
    params = {k: plain(row[k], spec) for k, spec in plan.searched.items()}
    at_hz = None if plan.envelope is None else frequencies(plan, float(row["peak_hz"]), float(row["peak_hz_err"]))
    campaign = Campaign.from_file(campaign_file(plan, design, params, at_hz))
    campaign.run(workers=workers)
    if plan.envelope is None:
        value, err, _, details = objectives.of_point(plan.objective, campaign)
    else:
        value, err, _, details = objectives.of_direct(plan.objective, campaign, float(row["alone_peak_z_m"]))
    note = details.get("reason", "")
    if not math.isfinite(value) and plan.confirm_seeds < pooling.MIN_SEEDS:
        note += (f" (of fewer than {pooling.MIN_SEEDS} seeds only runs whose own error converged are pooled: "
                 "more confirm_seeds, or longer runs)")
    return {"design": design, f"{plan.objective}_confirmed": value, f"{plan.objective}_confirmed_err": err,
            **{k: details.get(k, math.nan) for k in (objectives.CONFIRMED if plan.envelope else ())},
            "confirm_note": note}


def run(plan: Plan, table, workers: int | None = None, say=print):
    """Confirm the best ``plan.confirm`` designs of ``table`` (designs.csv's, ranked best first by
    :func:`pdsim.design.ranking.rank`, with the response objective's details where it has them); a table
    of a row per confirmed design, None if none is to be."""
    import pandas as pd

    top = table[table["rank"].notna()].head(plan.confirm)
    if not plan.confirm or not len(top):
        return None
    runs = plan.confirm_seeds * (1 if plan.envelope is None else 3)
    rows = []
    for k, (_, row) in enumerate(top.iterrows()):
        say(f"confirming design {int(row['design'])} ({k + 1} of {len(top)}, about {runs} direct runs, seeds "
            f"{plan.seeds + 1}-{plan.seeds + plan.confirm_seeds})")
        rows.append(one(plan, row, workers))
        confirmed = rows[-1][f"{plan.objective}_confirmed"]
        say(f"  confirmed {plan.objective} = {confirmed:.4g} ± {rows[-1][f'{plan.objective}_confirmed_err']:.2g}"
            if math.isfinite(confirmed) else f"  not confirmed: {rows[-1]['confirm_note']}")
    return pd.DataFrame(rows)
