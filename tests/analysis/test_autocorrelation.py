"""pdsim's statistical inefficiency and steady-state start give pymbar's numbers (pymbar is the oracle)."""

import contextlib
import io

import numpy as np
import pytest

from pdsim.analysis import autocorrelation

with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
    timeseries = pytest.importorskip("pymbar.timeseries")


def _ar1(rng, n, rho, offset=3.0):
    noise = rng.standard_normal(n)
    x = np.empty(n)
    x[0] = noise[0]
    for i in range(1, n):
        x[i] = rho * x[i - 1] + noise[i]
    return x + offset


def _series():
    rng = np.random.default_rng(20261217)
    for n in (3, 4, 5, 8, 20, 100, 700):
        for rho in (0.0, 0.5, 0.9, 0.99):
            for copy in range(3):
                x = _ar1(rng, n, rho)
                if copy == 2:
                    x[n // 2:] = x[n // 2]  # a constant tail, as a bed frozen at rest gives
                yield x


@pytest.mark.parametrize("fast", [False, True])
def test_inefficiency_is_pymbars_bit_for_bit(fast):
    for x in _series():
        assert autocorrelation.inefficiency(x, fast=fast) == timeseries.statistical_inefficiency(x, fast=fast)


@pytest.mark.slow
def test_steady_start_is_pymbars():
    """The same start; pymbar keeps g and n_eff in single precision, pdsim in double."""
    for x in _series():
        for every in (1, 7):
            t0, g, n_eff = autocorrelation.steady_start(x, every)
            ref_t0, ref_g, ref_n_eff = timeseries.detect_equilibration(x, fast=True, nskip=every)
            assert t0 == ref_t0
            assert g == pytest.approx(ref_g, rel=1e-6) and n_eff == pytest.approx(ref_n_eff, rel=1e-6)


def test_independent_and_correlated_limits():
    rng = np.random.default_rng(5)
    assert autocorrelation.inefficiency(rng.standard_normal(20000)) == pytest.approx(1.0, abs=0.1)
    rho = 0.8  # g = (1 + rho) / (1 - rho) = 9 for an AR(1) series
    assert autocorrelation.inefficiency(_ar1(rng, 100000, rho)) == pytest.approx(9.0, rel=0.15)
    assert autocorrelation.inefficiency(np.full(50, 2.0)) == 1.0


def test_steady_start_finds_a_transient():
    rng = np.random.default_rng(9)
    x = rng.standard_normal(1000)
    x[:200] += np.linspace(8.0, 0.0, 200)
    t0, _, _ = autocorrelation.steady_start(x, 10)
    assert 100 <= t0 <= 260
