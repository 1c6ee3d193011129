"""The factorial fit (pdsim/analysis/factorial.py) on synthetic cells of known effects."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from pdsim.analysis import factorial

FACTORS = (factorial.Factor("n", (5, 15, 100), 15), factorial.Factor("damping", (1, 3, 10), 10),
           factorial.Factor("drive", ("coupled", "kinematic"), "coupled"))


def truth(n, damping, drive):
    """A response with two main effects and one interaction (drive matters only at n = 100)."""
    value = 0.5 + {5: 0.1, 15: 0.0, 100: -0.3}[n] + {1: 0.05, 3: 0.02, 10: 0.0}[damping]
    return value + (-0.2 if (drive == "kinematic" and n == 100) else 0.0)


def cells(noise: float, rng, error_scale: float = 1.0):
    out = []
    for n, damping, drive in itertools.product(*(f.levels for f in FACTORS)):
        out.append({"n": n, "damping": damping, "drive": drive,
                    "m": truth(n, damping, drive) + rng.normal(0, noise), "m_err": noise * error_scale})
    return out


def test_known_effects_come_back_within_their_errors():
    rng = np.random.default_rng(3)
    fit = factorial.fit(FACTORS, cells(0.01, rng), "m", "m_err")
    assert fit.dof == 18 - (1 + 2 + 2 + 1 + 4 + 2 + 2)
    mains = {e.label(): e for e in fit.main_effects()}
    # averaged over drive, n = 100 moves the response by -0.3 plus half the interaction
    expected = {"n = 5": 0.1, "n = 100": -0.3 - 0.1, "damping = 1": 0.05, "damping = 3": 0.02,
                "drive = kinematic": -0.2 / 3}
    for label, value in expected.items():
        assert abs(mains[label].value - value) < 4 * mains[label].error, label
    inter = {e.label(): e for e in fit.interactions()}
    e = inter["n = 100 × drive = kinematic"]
    assert abs(e.value + 0.2) < 4 * e.error and e.error < 0.05
    tests = {t.factors: t for t in fit.pair_tests()}
    assert tests[("n", "drive")].p < 1e-6
    assert tests[("damping", "drive")].p > 1e-3


def test_errors_scale_up_when_cells_scatter_more_than_their_errors():
    rng = np.random.default_rng(4)
    honest = factorial.fit(FACTORS, cells(0.02, rng), "m", "m_err")
    rng = np.random.default_rng(4)
    too_small = factorial.fit(FACTORS, cells(0.02, rng, error_scale=0.2), "m", "m_err")
    assert too_small.scale > 5
    a = {e.label(): e.error for e in honest.main_effects()}
    b = {e.label(): e.error for e in too_small.main_effects()}
    # the scaled errors of the too-small cell errors are of the honest size, not five times smaller
    assert all(0.4 < b[k] / a[k] < 2.5 for k in a)


def test_incomplete_or_repeated_designs_are_refused():
    rng = np.random.default_rng(5)
    full = cells(0.01, rng)
    with pytest.raises(ValueError, match="not complete"):
        factorial.fit(FACTORS, full[1:], "m", "m_err")
    with pytest.raises(ValueError, match="twice"):
        factorial.fit(FACTORS, full + full[:1], "m", "m_err")
    with pytest.raises(ValueError, match="reference"):
        factorial.Factor("n", (5, 15), 100)
