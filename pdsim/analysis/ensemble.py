"""Adaptive ensembles: a target error met by adding seeds, not only periods.

In q1d, q2d and 3d a bed keeps its packing for longer than any run (docs/statistics.md), so a single
run's own error is right only for its own packing, and the honest error of "m of this damper" is the
spread between seeds. The rule, per state point:

1. run at least :data:`MIN_SEEDS` seeds, each for at least the configured length;
2. pool the seeds that sample the steady state (:func:`pooled_runs`: valid, their steady state began
   within the discarded transient; with fewer than :data:`MIN_SEEDS` of them, also n_eff >= 20): the error is the larger of the seed spread's standard error (widened for few seeds,
   :func:`small_sample_factor`) and the pooled run errors (:class:`pdsim.analysis.statistics.Pooled.error`);
3. stop when that error is at most the target on m/m_p (and on eta/(m_p/M), if given), else add the
   seeds the error's 1/sqrt(n) decay says are missing, up to the cap ``max_seeds`` (seeds that did not
   converge count against the cap: they cost as much).

Whether a point needs more seeds depends only on the runs already made, so a campaign that is
stopped and started again makes the same decisions, and no run's key depends on the seed count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from pdsim.analysis import pooling
from pdsim.analysis.pooling import MIN_SEEDS, pooled_runs, small_sample_factor, steady  # noqa: F401

MAX_SEEDS = 16
"""The default cap on the seeds of one state point."""

TARGET_REACHED = "target error reached"
CAP_REACHED = "seed cap reached"
MORE = "needs more seeds"


@dataclass(frozen=True)
class Target:
    """What an ensemble must reach: ``error`` on m/m_p, optionally ``eta_error`` on eta/(m_p/M)."""

    error: float
    eta_error: float | None = None
    min_seeds: int = MIN_SEEDS
    max_seeds: int = MAX_SEEDS

    def __post_init__(self):
        from pdsim.errors import ConfigError

        if not (isinstance(self.error, (int, float)) and math.isfinite(self.error) and self.error > 0):
            raise ConfigError("target_error", f"must be a positive number for an ensemble, got {self.error!r}")
        if self.eta_error is not None and not (math.isfinite(self.eta_error) and self.eta_error > 0):
            raise ConfigError("target_error_eta", f"must be a positive number, got {self.eta_error!r}")
        if not isinstance(self.min_seeds, int) or self.min_seeds < 2:
            raise ConfigError("min_seeds", f"must be a whole number of at least 2, got {self.min_seeds!r}")
        if not isinstance(self.max_seeds, int) or self.max_seeds < self.min_seeds:
            raise ConfigError("max_seeds", f"must be a whole number of at least min_seeds ({self.min_seeds}), "
                              f"got {self.max_seeds!r}")


@dataclass(frozen=True)
class Decision:
    """What an ensemble's runs so far say."""

    done: bool
    reason: str
    """:data:`TARGET_REACHED`, :data:`CAP_REACHED` or :data:`MORE`."""
    seeds: int
    """Seeds run."""
    pooled_seeds: int
    """Of those, the ones pooled (:func:`pooled_runs`)."""
    more: int = 0
    """Seeds to add now (0 when done)."""
    errors: dict = field(default_factory=dict)
    """Quantity -> the pooled error it is judged on."""

    def describe(self) -> str:
        pooled = f"{self.pooled_seeds} of {self.seeds} seeds pooled"
        errs = ", ".join(f"{name} ± {err:.4f}" for name, err in self.errors.items())
        tail = f"; {self.more} more" if self.more else ""
        return f"{self.reason} ({pooled}; {errs}){tail}"


QUANTITIES = {"m_over_mp": "error", "eta_over_mass_ratio": "eta_error"}


def pool(runs: list) -> dict:
    """The pooled m/m_p and eta/(m_p/M) of an ensemble's runs, by the one pooling rule
    (:func:`pdsim.analysis.pooling.point`): the errors the stop rule judges, and the errors quoted."""
    return pooling.point(runs, QUANTITIES)


def decide(target: Target, runs: list) -> Decision:
    """The decision for one state point from its runs so far (results or table rows, any order)."""
    n, total = len(pooled_runs(runs)), len(runs)
    pooled = pool(runs)
    errors, worst = {}, 0.0
    for name, which in QUANTITIES.items():
        goal = getattr(target, which)
        if goal is None:
            continue
        err = pooled[name].error if n >= 2 else math.inf
        errors[name] = err
        worst = max(worst, (err / goal) ** 2 if math.isfinite(err) else math.inf)
    if n >= target.min_seeds and worst <= 1.0:
        return Decision(True, TARGET_REACHED, total, n, 0, errors)
    if total >= target.max_seeds:
        return Decision(True, CAP_REACHED, total, n, 0, errors)
    if n < target.min_seeds:
        wanted = target.min_seeds - n
    else:
        # error ~ 1/sqrt(n): n (err/target)^2 seeds reach it; add what is missing, at least one
        wanted = max(1, math.ceil(n * worst) - n) if math.isfinite(worst) else 1
    return Decision(False, MORE, total, n, min(wanted, target.max_seeds - total), errors)
