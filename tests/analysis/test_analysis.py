"""Eqs. (8)-(11) on synthetic signals whose m and eta are known exactly."""

import math

import numpy as np
import pandas as pd
import pytest

from pdsim import analysis
from pdsim.analysis import fourier
from pdsim.errors import InvalidRun
from pdsim.rundir.timeseries import ALWAYS_WINDOW, TimeSeries
from tests.conftest import small_config

W = 2 * math.pi * 160.0


def window_mean_cos(amplitude, phase, t, window):
    """Exact mean of A cos(w s + phase) over s in (t - window, t]."""
    return amplitude * (np.sin(W * t + phase) - np.sin(W * (t - window) + phase)) / (W * window)


def synthetic(config, a_force, phi_force, a_accel, phi_accel, force_window=False, n_grains=None):
    s = config.samples_per_period
    dt = config.period_s / s
    n = (config.transient + config.periods) * s
    t = dt * np.arange(1, n + 1)
    force = (
        window_mean_cos(a_force, phi_force, t, dt) if force_window else a_force * np.cos(W * t + phi_force)
    ) + 23.0  # a static part (the weight) must not matter
    gamma = window_mean_cos(a_accel, phi_accel, t, dt)
    frame = pd.DataFrame(
        {
            "t_s": t,
            "u_m": np.zeros(n),
            "z_m": -a_accel / W**2 * np.cos(W * t + phi_accel),
            "zdot_m_s": np.zeros(n),
            "gamma_m_s2": gamma,
            "F_N": force,
            "fp_floor_N": -0.1 * np.ones(n),
            "fp_wall_N": np.zeros(n),
            "z_low_m": np.zeros(n),
            "z_high_m": np.zeros(n),
            "n_grains": np.full(n, config.n_particles if n_grains is None else n_grains),
            "floor_ref_m": np.zeros(n),
        }
    )
    window = ALWAYS_WINDOW | ({"F_N"} if force_window else set())
    return TimeSeries(frame, dt, s, frozenset(window), {"wall_height_m": 1.0})


@pytest.mark.parametrize("force_window", [False, True])
def test_m_and_eta_recovered_exactly(force_window):
    config = small_config(periods=6, transient=2, blocks=3)
    M = config.primary.mass_kg
    m_true, phase_lag = 0.004, 0.03
    a_accel, phi_accel = 31.0, 0.4
    a_force = (M + m_true) * a_accel
    # eta = tan(phi_z - phi_F), phi_z = phi_gamma + pi
    phi_force = phi_accel + math.pi - math.atan(phase_lag)
    series = synthetic(config, a_force, phi_force, a_accel, phi_accel, force_window)
    result = analysis.analyse(series, config)
    assert result.m_kg == pytest.approx(m_true, abs=1e-10)
    assert result.eta == pytest.approx(phase_lag, abs=1e-12)
    assert result.measured_accel_g == pytest.approx(a_accel / config.primary.gravity_m_s2, rel=1e-12)
    assert result.m_err_kg < 1e-10 and result.eta_err < 1e-12
    assert result.m_over_mp == pytest.approx(m_true / config.particles_mass_kg, rel=1e-8)
    assert result.eta_over_mass_ratio == pytest.approx(phase_lag / config.mass_ratio, rel=1e-10)
    assert result.valid


def test_block_errors_reflect_block_scatter():
    config = small_config(periods=4, transient=0, blocks=4)
    series = synthetic(config, 2.4 * 31.0, math.pi, 31.0, 0.0)
    f = series.frame.copy()
    s = config.samples_per_period
    # one period with 1 % more force: the blocks disagree, the error says so
    f.loc[2 * s : 3 * s - 1, "F_N"] = 23.0 + 1.01 * (f.loc[2 * s : 3 * s - 1, "F_N"] - 23.0)
    scattered = TimeSeries(f, series.sample_interval_s, s, series.window_columns, series.meta)
    result = analysis.analyse(scattered, config)
    block_m = 1.01 * 2.4 - config.primary.mass_kg
    others = 2.4 - config.primary.mass_kg
    expected = np.std([others, others, block_m, others], ddof=1) / 2
    assert result.m_err_kg == pytest.approx(expected, rel=1e-6)


def test_point_and_window_fundamentals_of_one_sinusoid_agree():
    dt = 1 / 160 / 40
    t = dt * np.arange(1, 401)
    point = fourier.fundamental(2.0 * np.cos(W * t + 0.3), t, W)
    window = fourier.fundamental(window_mean_cos(2.0, 0.3, t, dt), t, W, dt)
    assert point == pytest.approx(window, abs=1e-12)
    assert fourier.amplitude(point) == pytest.approx(2.0, rel=1e-12)  # Eq. (10) gives half


def test_too_short_a_series_is_refused():
    config = small_config(periods=4, transient=1, blocks=2)
    series = synthetic(config.replace(periods=2, blocks=2), 70.0, math.pi, 31.0, 0.0)
    with pytest.raises(InvalidRun, match="too short"):
        analysis.analyse(series, config)


def test_a_lost_sphere_makes_the_run_invalid_not_analysed():
    config = small_config()
    series = synthetic(config, 70.0, math.pi, 31.0, 0.0, n_grains=config.n_particles - 1)
    result = analysis.analyse(series, config)
    assert not result.valid and "left" in result.invalid_reason
    assert math.isnan(result.m_kg)
    assert result.to_dict()["m_kg"] is None


def test_quarter_impulses_place_a_single_kick():
    config = small_config(periods=2, transient=0, blocks=2)
    series = synthetic(config, 2.4 * 31.0, math.pi, 31.0, 0.0)
    f = series.frame.copy()
    f["fp_floor_N"] = 0.0
    s = config.samples_per_period
    # z_1 = A cos(w t + pi) here: at w t = pi/4 the box is below equilibrium moving up -> quarter (2)
    k = s // 8
    f.loc[k - 1, "fp_floor_N"] = -1.0
    result = analysis.analyse(TimeSeries(f, series.sample_interval_s, s, series.window_columns, series.meta), config)
    q = result.impulse_quarters_N_s
    assert q[1] == pytest.approx(-series.sample_interval_s / 2) and q[0] == q[2] == q[3] == 0
    assert result.impulse_fraction_12 == pytest.approx(1.0)
