"""Honest uncertainties of m and eta: per-period fundamentals, their correlation, equilibration.

m (Eq. 11) and eta (Eq. 8) are functions of the fundamentals A_F and A_gamma
over the analysed periods (Eqs. 9-10). Over whole periods those are the means
of the per-period fundamentals F_k and G_k, so the estimate is a smooth
function of two sample means, and its error follows from the per-period
*influence* series (the first-order change of m or eta that period k
contributes; the delta method):

    h_m,k   = Re(conj(F) dF_k) / (|F| |G|) - |F| Re(conj(G) dG_k) / |G|^3
    h_eta,k = (1 + eta^2) [Im(dG_k / G) - Im(dF_k / F)]

with dF_k = F_k - F, dG_k = G_k - G. Consecutive periods are correlated (the
bed switches between long-lived states; the primary's 15.2 Hz mode rings down
over ~100 periods at 160 Hz), so the standard error is sqrt(g var(h) / n) with
g the statistical inefficiency (1 + 2 x the integrated autocorrelation time)
of h, and n_eff = n / g the number of effectively independent periods. g and
the start of the steady state are estimated as pymbar's ``timeseries`` does
(Chodera, J. Chem. Theory Comput. 12, 1799 (2016)), the field's standard, by
:mod:`pdsim.analysis.autocorrelation`, which is checked against pymbar in the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pdsim.analysis import autocorrelation

N_EFF_MIN = 20.0
"""Fewest effectively independent periods for an error to mean something: the statistical
inefficiency is itself estimated from the series, and with fewer than ~20 independent periods
its relative error (roughly sqrt(2 / n_eff) for the variance alone) exceeds 30 %."""

EQUILIBRATION_CANDIDATES = 100
"""Start points tried by the equilibration detection (its cost grows with each)."""


def statistical_inefficiency(values: np.ndarray) -> float:
    """g >= 1 of a series (1 for independent samples); 1 for a constant or very short series."""
    values = np.asarray(values, dtype=float)
    if values.size < 4 or not np.isfinite(values).all() or np.ptp(values) == 0.0:
        return 1.0
    return autocorrelation.inefficiency(values)


def equilibration_start(values: np.ndarray) -> int:
    """Index where the series is steady: the start that maximises the effective sample size after it."""
    values = np.asarray(values, dtype=float)
    if values.size < 8 or not np.isfinite(values).all() or np.ptp(values) == 0.0:
        return 0
    skip = max(1, values.size // EQUILIBRATION_CANDIDATES)
    t0, _, _ = autocorrelation.steady_start(values, every=skip)
    return t0


@dataclass(frozen=True)
class Estimate:
    """A quantity with its correlation-aware standard error."""

    value: float
    error: float
    inefficiency: float
    """g of its influence series."""
    n_eff: float
    equilibration_period: int
    """First period (counted from the start of the drive) of the steady state detected in it."""
    start_shift: float = math.nan
    """When that start is after the analysed periods' first: the change of the estimate if the analysed
    periods before it were dropped (in the estimate's units; :func:`start_shift`); nan otherwise."""
    start_shift_z: float = math.nan
    """That change in units of its error."""


def influence_m(F: np.ndarray, G: np.ndarray, Fm: complex, Gm: complex) -> np.ndarray:
    """Per-period first-order contributions to m = |F| / |G| - M (kg)."""
    aF, aG = abs(Fm), abs(Gm)
    return (np.real(np.conj(Fm) * (F - Fm)) / (aF * aG)) - aF * np.real(np.conj(Gm) * (G - Gm)) / aG**3


def influence_eta(F: np.ndarray, G: np.ndarray, Fm: complex, Gm: complex, eta: float) -> np.ndarray:
    """Per-period first-order contributions to eta = tan(arg G + pi - arg F)."""
    return (1.0 + eta * eta) * (np.imag((G - Gm) / Gm) - np.imag((F - Fm) / Fm))


BIN_PERIODS = 10
"""Periods averaged before the statistical inefficiency is estimated. The per-period influence of m
and eta is anti-correlated over a few periods (a bed that lands late in one period lands early in
the next), which pymbar's estimator, truncated at the first negative autocorrelation, cannot credit;
averaging over 10 periods removes that, and the inefficiency of the bins then counts the slower,
positive correlations it can see (docs/statistics.md compares the choices against 20 seeds)."""

MIN_BINS = 8
"""Fewer bins than this and the per-period series is used unbinned."""


def mean_error(analysed: np.ndarray) -> float:
    """The correlation-aware standard error of the mean of ``analysed`` periods' influence: over bins of
    :data:`BIN_PERIODS` when there are :data:`MIN_BINS` of them, else period by period; nan for one."""
    n = analysed.size
    binned = n // BIN_PERIODS >= MIN_BINS
    return binned_error(analysed, BIN_PERIODS if binned else 1, True) if n > 1 else math.nan


def estimate(value: float, influence_all: np.ndarray, first: int) -> Estimate:
    """The error of ``value`` from the influence series of every drive period; the analysed ones start
    at ``first``. The equilibration is detected on the whole series, transient included.

    ``n_eff`` is the number of independent periods that would give the same error: var(h) / error^2;
    ``inefficiency`` is n / n_eff.
    """
    analysed = influence_all[first:]
    n = analysed.size
    error = mean_error(analysed)
    variance = float(np.var(analysed, ddof=1)) if n > 1 else math.nan
    n_eff = variance / error**2 if error > 0 else float(n)
    start = equilibration_start(influence_all)
    return Estimate(float(value), error, n / n_eff if n_eff > 0 else math.inf, n_eff, start,
                    *start_shift(influence_all, first, start))


def start_shift(influence_all: np.ndarray, first: int, start: int) -> tuple[float, float]:
    """(move, move / its error): how far the estimate would move if the analysed periods before the
    detected steady ``start`` were dropped; nans when ``start`` is not after ``first`` or fewer than three
    periods follow it.

    To first order (the delta method) the estimate over a subset of periods is the whole one plus the
    mean of their influence, so the move is mean(h[start:]) - mean(h[first:]) = (n1/n)(late - early).
    Its error is taken from the n2 periods kept, the steady ones (a transient in the n1 dropped would
    widen an error of them all and hide itself): with e2 the error of their mean, e2 sqrt(n1/n), what a
    stationary series gives. The detected start maximises the effective sample size after it, and on a
    stationary series of a few tens of periods it often lands late by chance; a late start whose move is
    within its error is that noise, not a transient the estimate still carries (docs/statistics.md,
    "Steady state")."""
    h = np.asarray(influence_all, dtype=float)[first:]
    dropped = start - first
    kept = h.size - dropped
    if dropped <= 0 or kept < 3:
        return math.nan, math.nan
    move = float(h[dropped:].mean() - h.mean())
    error = mean_error(h[dropped:]) * math.sqrt(dropped / h.size)
    return move, (move / error if error > 0 else math.copysign(math.inf, move) if move else 0.0)


def drift(values: np.ndarray) -> tuple[float, float]:
    """(change, its error) of the straight line through ``values`` (one per period) over their span: how much
    a per-period quantity (the envelope of A_gamma) still moves across the analysed periods. The error is
    the least-squares slope's, widened by the residuals' statistical inefficiency (periods are correlated)."""
    y = np.asarray(values, dtype=float)
    n = y.size
    if n < 3:
        return math.nan, math.nan
    x = np.arange(n, dtype=float) - 0.5 * (n - 1)
    sxx = float((x * x).sum())
    slope = float((x * (y - y.mean())).sum()) / sxx
    residual = y - y.mean() - slope * x
    variance = float((residual * residual).sum()) / (n - 2)
    g = statistical_inefficiency(residual) if n > 3 else 1.0
    return slope * (n - 1), math.sqrt(g * variance / sxx) * (n - 1)


ESTIMATORS = {
    "blocks10": (-10, False),
    "periods+g": (1, True),
    "bins5+g": (5, True),
    "bins10+g": (10, True),
    "bins20+g": (20, True),
}
"""Error estimators compared by :mod:`pdsim.studies.calibration`: (bin, use g). A negative bin is a number
of fixed blocks with no correlation correction (pdsim's old error); a positive one averages the
influence series over bins of that many periods, then corrects by the bins' statistical inefficiency."""


def binned_error(influence: np.ndarray, bin_periods: int, use_g: bool) -> float:
    """Standard error of the mean of ``influence`` (analysed periods) by one of :data:`ESTIMATORS`."""
    h = np.asarray(influence, dtype=float)
    if bin_periods < 0:
        means = np.array([b.mean() for b in np.array_split(h, -bin_periods)])
    else:
        n = h.size // bin_periods * bin_periods
        means = h[h.size - n:].reshape(-1, bin_periods).mean(axis=1)  # drop the earliest periods
    if means.size < 2:
        return math.nan
    g = statistical_inefficiency(means) if use_g else 1.0
    return math.sqrt(g * float(np.var(means, ddof=1)) / means.size)


def chi2_sf(x: float, dof: float) -> float:
    """P(chi^2 with ``dof`` degrees of freedom > x): ``scipy.stats.chi2.sf`` to the last bit, without
    importing scipy.stats (0.4-0.5 s of a report's CPU, with scipy.spatial, optimize and interpolate that it
    pulls in); the same special function, and its answers outside the domain (nan, 1 at x <= 0)."""
    from scipy.special import chdtrc

    x, dof = float(x), float(dof)
    if not dof > 0 or math.isnan(x):
        return math.nan
    return 1.0 if x <= 0 else float(chdtrc(dof, x))


def chi2_ppf(q: float, dof: float) -> float:
    """The ``q`` quantile of chi^2 with ``dof`` degrees of freedom: ``scipy.stats.chi2.ppf`` to the last bit."""
    from scipy.special import gammaincinv

    q, dof = float(q), float(dof)
    if not dof > 0 or not 0 <= q <= 1:
        return math.nan
    return 0.0 if q == 0 else math.inf if q == 1 else float(2 * gammaincinv(dof / 2, q))


def t_ppf(q: float, dof: float) -> float:
    """The ``q`` quantile of Student's t with ``dof`` degrees of freedom: ``scipy.stats.t.ppf`` to the last bit."""
    from scipy.special import stdtrit

    q, dof = float(q), float(dof)
    if not dof > 0 or not 0 <= q <= 1:
        return math.nan
    return -math.inf if q == 0 else math.inf if q == 1 else float(stdtrit(dof, q))


@dataclass(frozen=True)
class Pooled:
    """Independent runs (seeds) of one state point, combined."""

    mean: float
    seed_error: float
    """Standard error of the mean from the spread between the runs (nan for one run)."""
    pooled_error: float
    """Standard error of the mean from the runs' own errors: sqrt(sum sigma_i^2) / n."""
    runs: int
    scatter: float = math.nan
    """sqrt(sum z_i^2 / (n - 1)) with z_i = (x_i - mean) / sigma_i: how far the runs scatter in units of
    their own errors. Near 1 when those errors are honest; nan for one run or without errors."""

    @property
    def scatter_limit(self) -> float:
        """The scatter that honest errors exceed only 5 % of the time with this many runs
        (sqrt of the chi-square 95 % quantile over its degrees of freedom)."""
        if self.runs < 2:
            return math.nan
        return math.sqrt(chi2_ppf(SCATTER_CONFIDENCE, self.runs - 1) / (self.runs - 1))

    @property
    def run_errors_honest(self) -> bool | None:
        """False when the runs scatter significantly more than their own errors allow: a single run's
        error is then a lower bound at this state point (the bed keeps a state for longer than a run,
        docs/statistics.md), and only the seed spread is to be quoted. None when it cannot be judged."""
        if math.isnan(self.scatter):
            return None
        return bool(self.scatter <= self.scatter_limit)

    @property
    def error(self) -> float:
        """The error to quote: the larger of the two (the seed spread is the final check)."""
        return self.pooled_error if math.isnan(self.seed_error) else max(self.seed_error, self.pooled_error)


SCATTER_CONFIDENCE = 0.95
"""Runs whose scatter exceeds this quantile of what their errors allow are reported as having
dishonest (too small) run errors."""


def _field(run, name: str):
    return run.get(name) if isinstance(run, dict) else getattr(run, name, None)


def pool_runs(runs, names) -> dict[str, Pooled]:
    """Seed pooling, the one rule: quantity by quantity, independent runs of one state point combined by
    :func:`pool`. ``runs``: results, or rows of a table as dicts; each quantity ``name`` comes with its
    own error ``name_err`` (None, or missing, when unknown)."""
    out = {}
    for name in names:
        errors = [_field(run, f"{name}_err") for run in runs]
        out[name] = pool([_field(run, name) for run in runs], [math.nan if e is None else e for e in errors])
    return out


def pool(values, errors) -> Pooled:
    """Combine one quantity of independent runs of the same state point."""
    values, errors = np.asarray(values, dtype=float), np.asarray(errors, dtype=float)
    n = values.size
    seed = float(values.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
    scatter = math.nan
    if n > 1 and np.all(np.isfinite(errors)) and np.all(errors > 0):
        z = (values - values.mean()) / errors
        scatter = float(math.sqrt(np.sum(z**2) / (n - 1)))
    return Pooled(float(values.mean()), seed, float(np.sqrt(np.sum(errors**2)) / n), n, scatter)
