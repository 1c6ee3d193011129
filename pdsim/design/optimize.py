"""A damper optimiser: the best design in a space of fields, for an objective at an operating point,
within a budget of designs each run with seeds (``pdsim design optimize FILE.toml``).

The design file is :mod:`pdsim.design.spec`'s, a design's runs and objective :mod:`pdsim.design.trials`',
the study the optimiser resumes :mod:`pdsim.design.storage`'s; here is the loop that asks for designs
and the answer it gives.

The proposals come from optuna's tree-structured Parzen estimator, seeded: optuna is the field's
well-kept library for sequential optimisation, keeps its study in a SQLite file (so a killed optimiser
resumes where it stopped), and its sampler takes the noisy seed-mean of each design as it is; the
noise is then handled where it matters, in the answer: the designs are ranked with their errors over
the seeds, each marked whether the runs tell it from the best (:mod:`pdsim.design.ranking`), and the
best few are run again with fresh seeds (:mod:`pdsim.design.confirm`): the best of many noisy scores is
the likeliest to have come out high by chance.
"""

from __future__ import annotations

import math

from pdsim.design import objectives, storage, trials
from pdsim.design.spec import Plan

OUTPUT_FILES = (storage.STUDY, trials.FOLDER)
"""What only an optimiser's output holds: a directory holding one of them is pdsim's."""


def _suggest(trial, space: dict) -> dict:
    out = {}
    for name, spec in space.items():
        if isinstance(spec, dict):
            out[name] = trial.suggest_categorical(name, spec["choices"])
        elif all(isinstance(v, int) for v in spec):
            out[name] = trial.suggest_int(name, spec[0], spec[1])
        else:
            log = spec[0] > 0 and spec[1] / spec[0] > 10
            out[name] = trial.suggest_float(name, float(spec[0]), float(spec[1]), log=log)
    return out


def run(plan: Plan, workers: int | None = None, say=print):
    """Optimise to the budget, resuming the study in the output; returns the table of every design tried
    (a design left out has no objective and says why in ``note``). The caller holds the output
    (:func:`pdsim.rundir.layout.claim_output`): one optimiser writes a study at a time."""
    import optuna
    import pandas as pd

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    plan.output.mkdir(parents=True, exist_ok=True)
    study = storage.open_study(plan)
    complete, fail = optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.FAIL

    def spent():
        # every design whose runs were spent, found good or left out; not a repeat, nor a killed one
        return [t for t in study.trials if not t.user_attrs.get("repeat")
                and (t.user_attrs.get("spent") or t.state == complete)]

    # a trial a kill interrupted is evaluated again with its own parameters: its finished runs are reused
    for stale in [t for t in study.trials if t.state == optuna.trial.TrialState.RUNNING]:
        study.tell(stale.number, state=fail)
        study.enqueue_trial(stale.params, skip_if_exists=False)
    asked = 0
    while len(spent()) < plan.trials and asked < 4 * plan.trials:
        asked += 1
        trial = study.ask()
        params = _suggest(trial, plan.searched)
        seen = next((t for t in spent() if t.params == params), None)
        if seen is not None:
            # the same design again: its seeds would give the same answer; it does not spend the budget
            trial.set_user_attr("repeat", True)
            if seen.state == complete:
                for key in ("error", "mp_kg"):
                    trial.set_user_attr(key, seen.user_attrs[key])
                study.tell(trial, seen.value)
            else:
                study.tell(trial, state=fail)
            continue
        say(f"design {len(spent()) + 1} of {plan.trials} ({plan.runs_per_design} runs): {params}")
        value, err, mp, details = trials.evaluate(plan, trial.number, params, workers, say)
        trial.set_user_attr("spent", True)
        trial.set_user_attr("mp_kg", mp)
        if not math.isfinite(value):
            trial.set_user_attr("note", details["reason"])
            study.tell(trial, state=fail)
            say(f"  left out: {details['reason']}")
            continue
        trial.set_user_attr("error", err)
        for key, value_ in details.items():
            trial.set_user_attr(key, value_)
        study.tell(trial, value)
        say(f"  {plan.objective} = {value:.4g} ± {err:.2g}")
        if not err < abs(value):
            say("  its error is as large as the objective: the runs cannot rank this design (for a response "
                "objective, a finer objective.surface grid or more seeds)")
    extra = objectives.DETAILS if plan.envelope else ()
    rows = [{"design": k + 1, **t.params, plan.objective: t.value if t.state == complete else math.nan,
             f"{plan.objective}_err": t.user_attrs.get("error", math.nan), "mp_kg": t.user_attrs.get("mp_kg", math.nan),
             **{key: t.user_attrs.get(key, math.nan) for key in extra}, "note": t.user_attrs.get("note", "")}
            for k, t in enumerate(spent())]
    return pd.DataFrame(rows)


def plain(value, spec):
    """A table's value of a field as the space names it: a whole number for a count's range."""
    value = value.item() if hasattr(value, "item") else value
    if isinstance(spec, list) and all(isinstance(v, int) for v in spec):
        return int(value)
    return value
