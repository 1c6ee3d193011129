"""One design's runs: its campaign file in the optimiser's output, run (or reused), and its objective.

Each design's runs are campaign runs with their keys, in the output's ``trials/`` directory (one
campaign file a design, one runs folder for all), so a resumed optimiser, or a design proposed twice,
reuses every finished run.
"""

from __future__ import annotations

from pathlib import Path

from pdsim.design import objectives
from pdsim.design.spec import Plan, config_of

FOLDER = "trials"
"""The folder of the output the designs' campaign files stand in."""
RUNS = "designs.out"
"""The one runs folder of every design's campaign, beside their files: a design proposed again finds its
runs there."""


def campaign_file(plan: Plan, number: int, params: dict) -> Path:
    """The campaign file of design ``number`` (``params``: the searched fields' values), for its seeds and,
    for a response objective, its surface's grid, in the output's :data:`FOLDER`; written only if it changed."""
    folder = plan.output / FOLDER
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"trial_{number:04d}.toml"
    base = config_of(plan, params, 1).to_dict()
    base.pop("seed", None)
    sweep = {}
    if plan.envelope is not None:  # a response objective's design is run over its surface's grid
        base.pop("accel_g", None)
        base.pop("frequency_hz", None)
        sweep = {"accel_g": list(plan.envelope.accel_g), "frequency_hz": list(plan.envelope.frequency_hz)}
    return write_campaign(path, {"description": f"design {number}: {params}", "output": RUNS, "base": base,
                                 "sweep": {**sweep, "seeds": plan.seeds}})


def write_campaign(path: Path, data: dict) -> Path:
    """A campaign file of the optimiser's output, written only if it changed: a resumed optimiser finds it,
    and its runs, as they were."""
    from pdsim import files
    from pdsim.rundir.layout import atomic_write_text

    text = files.toml_text(data)
    if not path.exists() or path.read_text() != text:
        atomic_write_text(path, text)
    return path


def evaluate(plan: Plan, number: int, params: dict, workers: int | None, say=print):
    """Run (or reuse) one design's seeds; (objective, its error, m_p, details): the details are
    {"reason": ...} for a design left out, and a response objective's peak (:data:`objectives.DETAILS`)."""
    from pdsim.campaign.api import Campaign

    path = campaign_file(plan, number, params)
    campaign = Campaign.from_file(path)
    if plan.envelope is not None and plan.envelope.adaptive:
        return _adaptive(plan, campaign, path, workers, say)
    campaign.run(workers=workers)
    if plan.envelope is not None:
        say("  fitting its surfaces and finding its peak in the band")
        return objectives.of_response(plan.envelope, plan.objective, campaign, path.with_suffix(".surface.json"))
    return objectives.of_point(plan.objective, campaign)


def _adaptive(plan: Plan, campaign, path: Path, workers: int | None, say):
    """A response objective whose design's surfaces sample themselves near its peak (:mod:`pdsim.design.adaptive`)
    over its grid's accelerations and the band, in ``trial_NNNN.adaptive/`` beside its campaign file (the
    rounds' journal and the runs, by key): a resumed optimiser resumes the design's fit too."""
    from pdsim.design import adaptive
    from pdsim.design.spec import target_of
    from pdsim.errors import ConfigError

    say(f"  sampling its surfaces for the peak (to {plan.envelope.adaptive[0]:g} of it, at most "
        f"{plan.envelope.adaptive[1]} runs)")
    try:
        surface, _ = adaptive.run(campaign, target_of(plan.envelope), path.with_suffix(".adaptive"), workers,
                                  lambda text: say(f"  {text}"), plan.envelope.modes)
    except ConfigError as err:
        mp = campaign.points[0].config.particles_mass_kg
        return float("nan"), float("nan"), mp, {"reason": f"{err.parameter}: {err.reason}"}
    return objectives.of_response(plan.envelope, plan.objective, campaign, path.with_suffix(".surface.json"), surface)
