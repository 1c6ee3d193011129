"""The tests behind the report's verdicts: power-law fits, zero crossings, jumps, bounds, the
comparison of confinements and the periodicity of a trajectory.

Every function takes plain arrays (A_gamma/g, values, their errors) and returns a frozen record
with its uncertainty, so that the report types no number in: it prints what these return.
Where the points scatter more than their errors allow (chi^2 per degree of freedom above 1), the
fitted uncertainties are scaled up by sqrt(chi^2/dof), as is usual for a fit whose errors are
too small; they are never scaled down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from pdsim.analysis.statistics import chi2_sf


@dataclass(frozen=True)
class PowerLaw:
    """values = prefactor (A_gamma/g)^exponent, fitted over [lo, hi]."""

    exponent: float
    exponent_err: float
    prefactor: float
    prefactor_err: float
    lo: float
    hi: float
    points: int
    chi2_per_dof: float

    def z(self, exponent: float) -> float:
        """How many errors the fitted exponent lies from ``exponent``."""
        return (self.exponent - exponent) / self.exponent_err if self.exponent_err > 0 else math.inf


def _finite(*arrays):
    arrays = [np.asarray(a, dtype=float) for a in arrays]
    keep = np.logical_and.reduce([np.isfinite(a) for a in arrays])
    return [a[keep] for a in arrays]


def _line(x, y, sigma):
    """Weighted straight line y = c0 + c1 x: (c, covariance, chi^2/dof), covariance scaled up if chi^2/dof > 1."""
    w = 1.0 / sigma**2
    design = np.vstack([np.ones_like(x), x]).T
    cov = np.linalg.inv(design.T @ (design * w[:, None]))
    c = cov @ (design.T @ (w * y))
    dof = x.size - 2
    chi2 = float(np.sum(w * (y - design @ c) ** 2))
    per_dof = chi2 / dof if dof > 0 else math.nan
    if dof > 0 and per_dof > 1.0:
        cov = cov * per_dof
    return c, cov, per_dof


def power_law(accel_g, values, errors, lo: float, hi: float) -> PowerLaw | None:
    """Weighted least squares of log(values) on log(A_gamma/g) over the positive values in [lo, hi].

    The error of log(value) is error/value. None with fewer than three points.
    """
    a, y, e = _finite(accel_g, values, errors)
    keep = (a >= lo) & (a <= hi) & (y > 0) & (e > 0)
    if keep.sum() < 3:
        return None
    a, y, e = a[keep], y[keep], e[keep]
    c, cov, per_dof = _line(np.log(a), np.log(y), e / y)
    prefactor = math.exp(c[0])
    return PowerLaw(float(c[1]), float(math.sqrt(cov[1, 1])), prefactor, prefactor * float(math.sqrt(cov[0, 0])),
                    float(a.min()), float(a.max()), int(a.size), per_dof)


@dataclass(frozen=True)
class Crossing:
    """Where values fall through ``level`` as A_gamma/g increases."""

    state: str
    """'crossing', or 'above' / 'below' (the level is not crossed in the range), or 'too few'."""
    at: float = math.nan
    err: float = math.nan
    lo: float = math.nan
    hi: float = math.nan
    """The range of A_gamma/g searched."""
    stays_below: bool = False
    """At least half of the points above the crossing are below the level: a change of sign, not a dip."""


def crossing(accel_g, values, errors, level: float = 0.0, half_width: int = 2) -> Crossing:
    """Where values fall through ``level`` for good: of the downward sign changes, the one that best
    splits the points into above-before and below-after; a weighted line through the ``half_width``
    points on either side of it, solved for the level; its error by propagating the line's covariance."""
    a, y, e = _finite(accel_g, values, errors)
    order = np.argsort(a)
    a, y, e = a[order], y[order] - level, e[order]
    if a.size < 2:
        return Crossing("too few")
    span = dict(lo=float(a[0]), hi=float(a[-1]))
    below = np.flatnonzero((y[:-1] > 0) & (y[1:] <= 0))
    if below.size == 0:
        return Crossing("above" if np.all(y > 0) or y[-1] > 0 else "below", **span)
    # of several sign changes (noise about the level), the one that best splits the points into
    # above before and below after; the earliest of equals
    score = [np.sum(y[:i + 1] > 0) + np.sum(y[i + 1:] <= 0) for i in below]
    i = int(below[int(np.argmax(score))])
    window = slice(max(0, i - half_width + 1), min(a.size, i + half_width + 1))
    x, yy, ee = a[window], y[window], e[window]
    ee = np.where(ee > 0, ee, np.nan)
    if not np.all(np.isfinite(ee)):
        ee = np.full_like(yy, np.std(yy) if np.std(yy) > 0 else 1.0)
    c, cov, _ = _line(x, yy, ee)
    if c[1] >= 0:
        # the points around the sign change do not fall: take the two bracketing points alone
        pair = e[i:i + 2]
        c, cov, _ = _line(a[i:i + 2], y[i:i + 2], np.where(pair > 0, pair, 1.0))
    at = -c[0] / c[1]
    grad = np.array([-1.0 / c[1], c[0] / c[1] ** 2])
    stays = bool(np.mean(y[i + 1:] <= 0) >= 0.5)
    return Crossing("crossing", float(at), float(math.sqrt(grad @ cov @ grad)), stays_below=stays, **span)


@dataclass(frozen=True)
class Jump:
    """A sharp rise between neighbouring points: at the middle of the interval, err its half width."""

    at: float
    err: float
    size: float
    size_err: float


def jumps(accel_g, values, errors, min_step: float) -> list[Jump]:
    """Rises between consecutive points larger than both ``min_step`` and 3 combined errors.

    Consecutive rising intervals are one jump (a rise spread over two spacings)."""
    a, y, e = _finite(accel_g, values, errors)
    order = np.argsort(a)
    a, y, e = a[order], y[order], e[order]
    step = np.diff(y)
    sigma = np.hypot(e[:-1], e[1:])
    rising = (step > min_step) & (step > 3.0 * sigma)
    out, i = [], 0
    while i < step.size:
        if not rising[i]:
            i += 1
            continue
        j = i
        while j + 1 < step.size and rising[j + 1]:
            j += 1
        lo, hi = a[i], a[j + 1]
        out.append(Jump(float(0.5 * (lo + hi)), float(0.5 * (hi - lo)), float(y[j + 1] - y[i]),
                        float(math.hypot(e[i], e[j + 1]))))
        i = j + 1
    return out


@dataclass(frozen=True)
class Bound:
    """How many points exceed an upper bound by more than two errors."""

    points: int
    above: int
    worst_z: float
    """The largest (value - bound)/error."""
    worst_at: float
    largest_excess: float = math.nan
    """The largest value - bound, its error and where: the effect, where ``worst_z`` is its significance."""
    largest_excess_err: float = math.nan
    largest_excess_at: float = math.nan


def upper_bound(accel_g, values, errors, bound) -> Bound:
    a, y, e = _finite(accel_g, values, errors)
    if a.size == 0:
        return Bound(0, 0, math.nan, math.nan)
    excess = y - bound(a)
    z = excess / np.where(e > 0, e, np.nan)
    worst = int(np.nanargmax(z)) if np.any(np.isfinite(z)) else 0
    widest = int(np.argmax(excess))
    return Bound(int(a.size), int(np.sum(z > 2.0)), float(z[worst]), float(a[worst]), float(excess[widest]),
                 float(e[widest]), float(a[widest]))


@dataclass(frozen=True)
class Significant:
    """The points whose value lies more than two errors below zero."""

    points: int
    accel_g: tuple[float, ...]
    most_negative: float
    most_negative_err: float
    most_negative_at: float


def negative(accel_g, values, errors) -> Significant:
    a, y, e = _finite(accel_g, values, errors)
    if a.size == 0:
        return Significant(0, (), math.nan, math.nan, math.nan)
    low = int(np.argmin(y))
    return Significant(int(a.size), tuple(float(v) for v in a[y + 2.0 * e < 0]), float(y[low]), float(e[low]),
                       float(a[low]))


@dataclass(frozen=True)
class PairTest:
    """Two curves sampled at the same accelerations: chi^2 of their differences."""

    first: str
    second: str
    points: int
    chi2: float
    p_value: float
    largest_z: float
    largest_at: float
    largest_diff: float = math.nan
    """The largest |first - second| over the common points, its error and where."""
    largest_diff_at: float = math.nan
    largest_diff_err: float = math.nan

    @property
    def differ(self) -> bool:
        """At the 1 % level."""
        return self.p_value < 0.01


def same_curve(curves: dict[str, tuple], decimals: int = 3) -> list[PairTest]:
    """Every pair of ``curves`` (name -> (A_gamma/g target, values, errors)) compared at their common
    target accelerations."""
    out = []
    for (n1, c1), (n2, c2) in combinations(curves.items(), 2):
        table1 = {round(float(a), decimals): (y, e) for a, y, e in zip(*c1)}
        table2 = {round(float(a), decimals): (y, e) for a, y, e in zip(*c2)}
        common = sorted(set(table1) & set(table2))
        diff = np.array([table1[a][0] - table2[a][0] for a in common])
        sigma = np.array([math.hypot(table1[a][1], table2[a][1]) for a in common])
        z = diff / sigma
        keep = np.isfinite(z)
        z, at, diff, sigma = z[keep], np.array(common)[keep], diff[keep], sigma[keep]
        if z.size == 0:
            continue
        chi2 = float(np.sum(z**2))
        worst, widest = int(np.argmax(np.abs(z))), int(np.argmax(np.abs(diff)))
        out.append(PairTest(n1, n2, int(z.size), chi2, chi2_sf(chi2, z.size), float(z[worst]),
                            float(at[worst]), float(abs(diff[widest])), float(at[widest]), float(sigma[widest])))
    return out


@dataclass(frozen=True)
class Periodicity:
    """How closely a signal repeats after n drive periods (n = 1..4): the shortest n that repeats (else
    the closest) and the rms difference x(t) - x(t - nT) over the rms of x about its mean."""

    periods: int
    mismatch: float

    @property
    def periodic(self) -> bool:
        return self.mismatch < PERIODIC_MISMATCH


PERIODIC_MISMATCH = 0.05
"""A trajectory that repeats to 5 % of its own spread is periodic: chaotic bouncing differs from
period to period by the order of its spread (mismatch near 1), a locked orbit by rounding."""


def periodicity(signal, samples_per_period: int, max_periods: int = 4) -> Periodicity:
    x = np.asarray(signal, dtype=float)
    spread = float(np.sqrt(np.mean((x - x.mean()) ** 2)))
    best = Periodicity(0, math.inf)
    for n in range(1, max_periods + 1):
        lag = n * samples_per_period
        if x.size <= 2 * lag:
            break
        mismatch = float(np.sqrt(np.mean((x[lag:] - x[:-lag]) ** 2))) / spread if spread > 0 else 0.0
        if mismatch < PERIODIC_MISMATCH:
            # the shortest period that repeats (an orbit of 2 T also repeats after 4 T)
            return Periodicity(n, mismatch)
        if mismatch < best.mismatch:
            best = Periodicity(n, mismatch)
    return best
