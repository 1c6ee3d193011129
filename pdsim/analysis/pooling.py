"""The one pooling rule: independent runs (seeds) of one state point combined, for fixed seeds and adaptive
ensembles alike, in ``pdsim run --seeds``, campaign tables, the cross-validation and the report
(docs/statistics.md, "Pooling").

1. Which runs: the steady ones (:func:`steady`: valid, their steady state began within the discarded
   transient), and, unless at least :data:`MIN_SEEDS` are steady, only those whose own error can be
   trusted too (``converged``) (:func:`pooled_runs`). Before 2026-12-24 this was the ensembles' rule, and
   fixed seeds pooled every valid run: one rule replaces both.
2. Each quantity's mean over them, and its error: the larger of the seed spread's standard error, widened
   by Student's t for few seeds (:func:`small_sample_factor`), and the pooled run errors
   (:class:`pdsim.analysis.statistics.Pooled`).

Measured on synthetic seeds whose own errors are 10x too small (tests/analysis/test_ensemble.py): with the factor, a
rule stopping at 0.01 on seeds of spread 0.03 misses the truth by more than 3 quoted errors 4-5 % of the
time (0.3 % for a fixed number of seeds); without it, 6 %.
"""

from __future__ import annotations

import dataclasses
import functools
import math

from pdsim.analysis import statistics

MIN_SEEDS = 4
"""Fewer seeds make the seed spread itself too rough an estimate to stop on (its relative error is
1/sqrt(2(n-1)): 41 % at 4 seeds)."""


def _get(run, name: str):
    return run.get(name) if isinstance(run, dict) else getattr(run, name, None)


def steady(run) -> bool:
    """The run is valid and samples the steady state: it began within the discarded transient (runs from
    before equilibration periods were recorded count as steady)."""
    if not _truthy(_get(run, "valid")):
        return False
    start, transient = _get(run, "equilibration_period"), _get(run, "transient_periods")
    if _missing(start) or _missing(transient) or float(start) < 0:
        converged = _get(run, "converged")
        return _missing(converged) or _truthy(converged)
    return float(start) <= float(transient)


def pooled_runs(runs: list) -> list:
    """Which seeds of a state point are pooled: the steady ones (:func:`steady`), and, unless at least
    :data:`MIN_SEEDS` of them are steady, only those whose own error can be trusted (``converged``: n_eff >=
    20, and no drifting envelope, besides). With :data:`MIN_SEEDS` or more steady seeds the seed spread sets
    the error's floor, so a seed whose own error is rough (few independent periods) still counts: its mean
    is a sample of the steady state. Fewer seeds of rough errors give no number: run more, or longer."""
    kept = [r for r in runs if steady(r)]
    if len(kept) >= MIN_SEEDS:
        return kept
    return [r for r in kept if _missing(_get(r, "converged")) or _truthy(_get(r, "converged"))]


def _missing(value) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _truthy(value) -> bool:
    return value is True or value == 1 or (isinstance(value, str) and value.lower() == "true") or (
        not isinstance(value, (str, float, int)) and bool(value))


@functools.lru_cache(maxsize=None)
def small_sample_factor(n: int) -> float:
    """How much wider than its standard error a mean of ``n`` seeds must be quoted for its ±1 to cover
    what a normal ±1 does (68.3 %): Student's t of n - 1 degrees of freedom (1.20 at 4 seeds, 1.03 at 16)."""
    return statistics.t_ppf(0.8413, n - 1) if n >= 2 else math.nan


def point(runs: list, names) -> dict:
    """The one rule: ``names`` (each with its ``name_err``) of the runs of one state point pooled, name ->
    :class:`~pdsim.analysis.statistics.Pooled` (empty when no run is pooled). ``runs``: results, or rows
    of a table as dicts (with ``valid``, ``converged``, ``equilibration_period``, ``transient_periods``)."""
    used = pooled_runs(runs)
    pooled = statistics.pool_runs(used, names) if used else {}
    factor = small_sample_factor(len(used))
    return {name: dataclasses.replace(p, seed_error=p.seed_error * factor) if len(used) > 1 else p
            for name, p in pooled.items()}
