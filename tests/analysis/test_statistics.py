"""Correlation-aware errors: against series of known autocorrelation, and the analysis's use of them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pdsim.analysis import fourier, statistics


def ar1(phi: float, n: int, seed: int = 0, sigma: float = 1.0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = np.empty(n)
    x[0] = rng.normal() * sigma / math.sqrt(1 - phi * phi)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + sigma * rng.normal()
    return x


@pytest.mark.parametrize("phi", [0.0, 0.5, 0.9])
def test_statistical_inefficiency_of_ar1_series(phi):
    expected = (1 + phi) / (1 - phi)
    found = np.median([statistics.statistical_inefficiency(ar1(phi, 20000, seed)) for seed in range(5)])
    assert found == pytest.approx(expected, rel=0.2)


def test_the_correlation_aware_error_is_calibrated_on_ar1_series():
    """Over many independent series the error covers the spread of their means (z spread ~ 1),
    while the naive error of independent samples is sqrt(g) too small."""
    phi, n = 0.8, 2000
    means, errors, naive = [], [], []
    for seed in range(200):
        x = ar1(phi, n, seed)
        g = statistics.statistical_inefficiency(x)
        means.append(x.mean())
        errors.append(math.sqrt(g * x.var(ddof=1) / n))
        naive.append(x.std(ddof=1) / math.sqrt(n))
    z = (np.array(means) - 0.0) / np.array(errors)
    assert 0.85 < z.std() < 1.15
    assert (np.array(means) / np.array(naive)).std() > 2.5  # sqrt(g) = 3 for phi = 0.8


def test_equilibration_start_finds_a_known_transient():
    rng = np.random.default_rng(3)
    steady = rng.normal(size=600)
    series = np.concatenate([np.linspace(8.0, 0.5, 120) + rng.normal(size=120), steady])
    assert 80 <= statistics.equilibration_start(series) <= 160
    assert statistics.equilibration_start(steady) < 0.3 * steady.size  # noise: no long transient


def test_the_start_shift_error_is_calibrated_on_stationary_series():
    """On white noise the move of the mean when the first n1 analysed periods are dropped has the error
    the formula gives (z spread ~ 1), and the move is exactly the subset's mean minus the whole's."""
    first, start, n = 20, 45, 80
    zs = [statistics.start_shift(np.random.default_rng(seed).normal(size=n), first, start)[1] for seed in range(400)]
    assert 0.85 < np.std(zs) < 1.15 and abs(np.mean(zs)) < 0.15
    h = np.array([0.0, 0.0, 1.0, -1.0, 1.0, -1.0, 3.0, 5.0, 3.0, 5.0])
    kept_error = statistics.mean_error(h[6:])
    move, z = statistics.start_shift(h, 2, 6)
    assert move == 2.0 and z == pytest.approx(2.0 / (kept_error * math.sqrt(4 / 8)))
    assert all(math.isnan(x) for x in statistics.start_shift(h, 2, 2) + statistics.start_shift(h, 2, 8))


def _estimate(start: int, move: float = math.nan, z: float = math.nan, scale: float = 1.0):
    return statistics.Estimate(0.0, 1.0, 1.0, 50.0, start, move, z), scale


def test_a_late_start_that_moves_its_estimate_within_its_error_or_the_floor_is_not_counted():
    from pdsim.analysis.apparent import START_SHIFT_FLOOR, steady_start

    steady = _estimate(3)
    # the detection's noise: the move is 0.6 of its errors -> steady from the transient
    assert steady_start((steady, _estimate(36, 0.02, 0.6)), 27, False) == 27
    # a real transient still in the analysed periods moves the estimate: it counts
    assert steady_start((steady, _estimate(36, 0.02, -4.0)), 27, False) == 36
    assert steady_start((steady, _estimate(36, 0.02, 1.7)), 27, False) == 36
    # a rigid bed's eta: many of its tiny errors, but 1e-5 -- below the floor
    assert steady_start((steady, _estimate(36, 1e-5, -32.0)), 27, False) == 27
    # the floor is relative to the scale (A_gamma of 7.5 g moved by 0.47 g: counts)
    assert steady_start((steady, _estimate(75, 0.47, 10.0, scale=7.5)), 40, False) == 75
    assert steady_start((steady, _estimate(75, 0.5 * START_SHIFT_FLOOR * 7.5, 10.0, scale=7.5)), 40, False) == 40
    # a drifting envelope: the late start counts whatever its move
    assert steady_start((steady, _estimate(75, 1e-6, 0.3)), 40, True) == 75
    # within the transient: as detected
    assert steady_start((_estimate(12), _estimate(5)), 27, False) == 12


def test_a_transient_left_in_the_analysed_periods_is_not_forgiven():
    """A decay that the discarded periods did not remove: detected late, and its move is many errors."""
    rng = np.random.default_rng(5)
    n, first = 120, 10
    h = rng.normal(size=n) * 0.2
    h[:60] += np.linspace(3.0, 0.0, 60)
    est = statistics.estimate(0.0, h, first)
    assert est.equilibration_period > first
    assert abs(est.start_shift_z) > 2.0 and abs(est.start_shift) > 0.1


def test_per_period_fundamentals_average_to_the_whole():
    spp, periods, w = 40, 7, 2 * math.pi * 160
    t = (np.arange(spp * periods) + 1) / (spp * 160)
    x = 3.0 * np.cos(w * t + 0.4) + 0.3 * np.random.default_rng(1).normal(size=t.size)
    per = fourier.per_period(x, t, w, spp)
    assert per.mean() == pytest.approx(fourier.fundamental(x, t, w), rel=1e-12)
    window = 1 / (spp * 160)
    per_w = fourier.per_period(x, t, w, spp, window)
    assert per_w.mean() == pytest.approx(fourier.fundamental(x, t, w, window), rel=1e-12)


def test_the_influence_series_is_the_first_order_change_of_m_and_eta():
    rng = np.random.default_rng(2)
    F = 30 * np.exp(1j * 2.9) + rng.normal(size=400) + 1j * rng.normal(size=400)
    G = 12 * np.exp(1j * 0.1) + 0.3 * (rng.normal(size=400) + 1j * rng.normal(size=400))
    Fm, Gm = F.mean(), G.mean()
    m = lambda f, g: abs(f) / abs(g) - 2.37  # noqa: E731
    eta = lambda f, g: math.tan(np.angle(g) + math.pi - np.angle(f))  # noqa: E731
    eps = 1e-6
    k = 17
    dm = (m(Fm + eps * (F[k] - Fm), Gm + eps * (G[k] - Gm)) - m(Fm, Gm)) / eps
    de = (eta(Fm + eps * (F[k] - Fm), Gm + eps * (G[k] - Gm)) - eta(Fm, Gm)) / eps
    assert statistics.influence_m(F, G, Fm, Gm)[k] == pytest.approx(dm, rel=1e-4)
    assert statistics.influence_eta(F, G, Fm, Gm, eta(Fm, Gm))[k] == pytest.approx(de, rel=1e-4)


def test_binned_errors_of_independent_samples_agree():
    x = np.random.default_rng(5).normal(size=3000)
    naive = x.std(ddof=1) / math.sqrt(x.size)
    for name, (b, use_g) in statistics.ESTIMATORS.items():
        assert statistics.binned_error(x, b, use_g) == pytest.approx(naive, rel=0.35), name


def test_pooling_seeds():
    p = statistics.pool([1.0, 1.2, 0.8, 1.0], [0.01, 0.01, 0.01, 0.01])
    assert p.mean == pytest.approx(1.0) and p.runs == 4
    assert p.seed_error == pytest.approx(np.std([1.0, 1.2, 0.8, 1.0], ddof=1) / 2)
    assert p.pooled_error == pytest.approx(0.005)
    assert p.error == p.seed_error  # the spread between seeds is larger: it is what is quoted
    one = statistics.pool([1.0], [0.02])
    assert math.isnan(one.seed_error) and one.error == pytest.approx(0.02)
    assert math.isnan(one.scatter) and one.run_errors_honest is None


def test_seed_scatter_tells_honest_run_errors_from_too_small_ones():
    rng = np.random.default_rng(11)
    honest = too_small = 0
    for _ in range(400):
        sigma = rng.uniform(0.5, 1.5, size=6)
        values = rng.normal(0.0, sigma)
        honest += statistics.pool(values, sigma).run_errors_honest
        too_small += statistics.pool(values, sigma / 2.5).run_errors_honest  # the 2.5x
    assert 0.90 < honest / 400 < 0.99  # a 95 % test of honest errors
    assert too_small / 400 < 0.15
    p = statistics.pool([1.0, 1.2, 0.8, 1.0], [0.1, 0.1, 0.1, 0.1])
    assert p.scatter == pytest.approx(math.sqrt(0.08 / 0.01 / 3))
    assert p.scatter_limit == pytest.approx(math.sqrt(7.8147 / 3), rel=1e-4)  # chi-square 95 %, 3 dof


@pytest.mark.engine
def test_a_run_keeps_its_period_fundamentals_and_reports_its_statistics(tmp_path):
    from pdsim.run import simulate
    from tests.conftest import small_config

    config = small_config(engine="native", periods=60, transient=10)
    result = simulate(config, tmp_path)
    with np.load(tmp_path / "periods.npz") as data:
        F, G = data["force"], data["accel"]
    assert F.shape == G.shape == (70,)
    m = abs(F[10:].mean()) / abs(G[10:].mean()) - config.primary.mass_kg
    assert m == pytest.approx(result.m_kg, rel=1e-9, abs=1e-12)
    assert result.n_eff_m == pytest.approx(60 / result.g_m) and result.g_m > 0
    assert 0 <= result.equilibration_period < 70
    assert result.converged == (result.equilibration_period <= 10 and min(result.n_eff_m, result.n_eff_eta) >= 20)
    assert math.isfinite(result.m_err_blocks_kg) and result.m_err_kg > 0


@pytest.mark.engine
def test_a_short_run_is_not_converged(tmp_path):
    from pdsim.run import simulate
    from tests.conftest import small_config

    result = simulate(small_config(engine="native", periods=8, transient=1), tmp_path)
    assert not result.converged and "n_eff" in result.convergence_note


def test_the_distributions_without_scipy_stats_are_scipy_stats_to_the_last_bit():
    from scipy import stats

    from pdsim.analysis.statistics import chi2_ppf, chi2_sf, t_ppf

    rng = np.random.default_rng(3)
    for dof in [*range(0, 60), 0.5, 2.5, 400, 5000, -1]:
        for x in [-1.0, 0.0, 1e-300, 0.5, 3.0, float(dof), 1e6, math.inf, math.nan, *rng.exponential(max(dof, 1), 8)]:
            expected = float(stats.chi2.sf(x, dof))
            assert chi2_sf(x, dof) == expected or (math.isnan(expected) and math.isnan(chi2_sf(x, dof)))
        for q in (0.0, 0.5, 0.8413, 0.95, 1.0):
            for mine, theirs in ((chi2_ppf(q, dof), stats.chi2.ppf(q, dof)), (t_ppf(q, dof), stats.t.ppf(q, dof))):
                assert mine == float(theirs) or (math.isnan(mine) and math.isnan(theirs))
