"""Main effects and two-factor interactions of a full factorial design, fitted with their errors.

The response (m/m_p at one acceleration) of every cell of a full factorial is modelled as a grand
mean, one effect per factor level and one per pair of levels of two factors (sum-to-zero coding, so
in a balanced design every effect is the average over all the other factors), fitted by weighted
least squares with each cell's own error (its seed-pooled error). The design matrix of a full
factorial is small (tens of columns), so numpy's least squares is all it takes; statsmodels would
bring a formula language and its own dependencies for this one solve.

Effects are reported against a *reference* level per factor (the paper's choice), so a main effect
reads "changing this choice from the paper's, averaged over every other choice": a difference of two
fitted marginal means, whose error follows from the fit's covariance. When the cells scatter about
the fit by more than their errors (chi^2/dof > 1: three-factor and higher interactions are not
negligible), the covariance is scaled by chi^2/dof (the Birge ratio), so the quoted errors cover the
part of the response the model leaves out.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Factor:
    """A factor of the design: its ``name`` (a column of the cells), its ``levels`` and the level the
    effects are measured from (``reference``, one of ``levels``)."""

    name: str
    levels: tuple
    reference: object

    def __post_init__(self):
        if len(self.levels) < 2:
            raise ValueError(f"factor {self.name!r} needs at least two levels, got {self.levels!r}")
        if self.reference not in self.levels:
            raise ValueError(f"factor {self.name!r}: reference {self.reference!r} is not one of {self.levels!r}")

    def code(self, level) -> np.ndarray:
        """Sum-to-zero coding of ``level`` (None: averaged over the levels, i.e. zeros)."""
        out = np.zeros(len(self.levels) - 1)
        if level is None:
            return out
        i = self.levels.index(level)
        if i == len(self.levels) - 1:
            out[:] = -1.0
        else:
            out[i] = 1.0
        return out


@dataclass(frozen=True)
class Effect:
    """A fitted difference in the response, with its standard error."""

    factors: tuple[str, ...]
    """One factor (a main effect) or two (an interaction)."""
    levels: tuple
    """The non-reference level(s) the effect is of."""
    value: float
    error: float

    def label(self) -> str:
        return " × ".join(f"{f} = {level}" for f, level in zip(self.factors, self.levels))


@dataclass(frozen=True)
class PairTest:
    """Whether two factors interact at all: a Wald test of every interaction coefficient of the pair."""

    factors: tuple[str, str]
    chi2: float
    dof: int
    p: float
    largest: Effect
    """The interaction contrast of largest magnitude."""


@dataclass(frozen=True)
class Fit:
    factors: tuple[Factor, ...]
    coefficients: np.ndarray
    covariance: np.ndarray
    """Already scaled by :attr:`scale`."""
    chi2: float
    dof: int
    scale: float
    """max(1, chi^2/dof): the factor the raw covariance was multiplied by."""
    cells: int

    def _row(self, assignment: dict) -> np.ndarray:
        """Design row of the marginal mean at ``assignment`` (factor name -> level; others averaged)."""
        return design_row(self.factors, assignment)

    def mean(self, **assignment) -> tuple[float, float]:
        """Fitted marginal mean (value, error) at the given levels, the other factors averaged."""
        row = self._row(assignment)
        return float(row @ self.coefficients), float(math.sqrt(row @ self.covariance @ row))

    def _contrast(self, row: np.ndarray) -> tuple[float, float]:
        return float(row @ self.coefficients), float(math.sqrt(max(0.0, row @ self.covariance @ row)))

    def main_effects(self) -> list[Effect]:
        """Per factor and non-reference level: mean at that level minus mean at the reference."""
        out = []
        for f in self.factors:
            ref = self._row({f.name: f.reference})
            for level in f.levels:
                if level != f.reference:
                    value, error = self._contrast(self._row({f.name: level}) - ref)
                    out.append(Effect((f.name,), (level,), value, error))
        return out

    def interactions(self) -> list[Effect]:
        """Per pair of factors and pair of non-reference levels: how much the effect of the first
        changes when the second moves from its reference (a difference of differences)."""
        out = []
        for a, b in itertools.combinations(self.factors, 2):
            for la in a.levels:
                for lb in b.levels:
                    if la == a.reference or lb == b.reference:
                        continue
                    row = (self._row({a.name: la, b.name: lb}) - self._row({a.name: a.reference, b.name: lb})
                           - self._row({a.name: la, b.name: b.reference})
                           + self._row({a.name: a.reference, b.name: b.reference}))
                    value, error = self._contrast(row)
                    out.append(Effect((a.name, b.name), (la, lb), value, error))
        return out

    def pair_tests(self) -> list[PairTest]:
        """A Wald chi^2 per pair of factors over its interaction coefficients (scaled covariance)."""
        from pdsim.analysis.statistics import chi2_sf

        effects = self.interactions()
        out = []
        for (a, b), cols in zip(itertools.combinations(self.factors, 2), _interaction_columns(self.factors)):
            beta = self.coefficients[cols]
            cov = self.covariance[np.ix_(cols, cols)]
            stat = float(beta @ np.linalg.solve(cov, beta))
            mine = [e for e in effects if e.factors == (a.name, b.name)]
            largest = max(mine, key=lambda e: abs(e.value))
            out.append(PairTest((a.name, b.name), stat, len(cols), chi2_sf(stat, len(cols)), largest))
        return out


def design_row(factors: tuple[Factor, ...], assignment: dict) -> np.ndarray:
    """Intercept, main-effect columns, then the two-factor products, for one (partial) assignment."""
    codes = [f.code(assignment.get(f.name)) for f in factors]
    parts = [np.ones(1), *codes]
    for i, j in itertools.combinations(range(len(factors)), 2):
        parts.append(np.outer(codes[i], codes[j]).ravel())
    return np.concatenate(parts)


def _interaction_columns(factors: tuple[Factor, ...]) -> list[list[int]]:
    start = 1 + sum(len(f.levels) - 1 for f in factors)
    out = []
    for i, j in itertools.combinations(range(len(factors)), 2):
        width = (len(factors[i].levels) - 1) * (len(factors[j].levels) - 1)
        out.append(list(range(start, start + width)))
        start += width
    return out


def fit(factors: tuple[Factor, ...], cells: list[dict], response: str, error: str) -> Fit:
    """Fit main effects and two-factor interactions to ``cells`` (dicts with every factor's level, the
    ``response`` and its ``error``). Every cell of the full design must be present exactly once: a
    missing cell would silently unbalance what an effect averages over."""
    factors = tuple(factors)
    expected = set(itertools.product(*(f.levels for f in factors)))
    seen = [tuple(c[f.name] for f in factors) for c in cells]
    if len(seen) != len(set(seen)):
        raise ValueError("a cell of the design appears twice")
    if set(seen) != expected:
        missing = sorted(map(str, expected - set(seen)))[:3]
        raise ValueError(f"the design is not complete: {len(expected - set(seen))} cell(s) missing, e.g. "
                         + ", ".join(missing))
    y = np.array([float(c[response]) for c in cells])
    sigma = np.array([float(c[error]) for c in cells])
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(sigma)) and np.all(sigma > 0)):
        raise ValueError(f"every cell needs a finite {response} and a positive, finite {error}")
    X = np.array([design_row(factors, dict(zip((f.name for f in factors), s))) for s in seen])
    w = 1.0 / sigma
    beta, *_ = np.linalg.lstsq(X * w[:, None], y * w, rcond=None)
    raw = np.linalg.inv((X * w[:, None] ** 2).T @ X)
    residual = (y - X @ beta) / sigma
    dof = len(y) - X.shape[1]
    chi2 = float(residual @ residual)
    scale = max(1.0, chi2 / dof) if dof > 0 else 1.0
    return Fit(factors, beta, raw * scale, chi2, dof, scale, len(y))
