"""Figures from a campaign table: the power-law fit, refused tables, a plot written."""

import numpy as np
import pandas as pd
import pytest

from pdsim import figures


def table(rows):
    base = dict(status="complete", valid=True, frequency_hz=160.0, m_over_mp_err=0.01, eta_over_mass_ratio_err=0.01)
    return pd.DataFrame([{**base, **r} for r in rows])


def test_power_law_fit_recovers_exponent_and_prefactor():
    a = np.geomspace(1.5, 5.0, 7)
    k, c = figures.power_law_fit(a, 0.7 * a**-2.0)
    assert k == pytest.approx(-2.0, abs=1e-12) and c == pytest.approx(0.7, rel=1e-12)


def test_power_law_fit_ignores_non_positive_values():
    a = np.array([2.0, 3.0, 4.0, 8.0])
    k, _ = figures.power_law_fit(a, np.array([0.5, 1 / 3, 0.25, -0.1]) )
    assert k == pytest.approx(-1.0, abs=1e-12)


def test_a_table_without_results_is_refused(tmp_path):
    path = tmp_path / "t.csv"
    pd.DataFrame({"confinement": ["3d"]}).to_csv(path, index=False)
    with pytest.raises(ValueError, match="not a campaign table"):
        figures.read_table(path)


def test_failed_and_invalid_runs_are_left_out_and_the_plot_is_written(tmp_path):
    rows = [
        dict(confinement=c, measured_accel_g=a, m_over_mp=a**-2.0, eta_over_mass_ratio=1.5 / a)
        for c in ("q1d", "3d") for a in (1.5, 2.5, 4.0, 7.0)
    ]
    rows += [dict(confinement="3d", measured_accel_g=3.0, m_over_mp=9.0, eta_over_mass_ratio=9.0, status="failed"),
             dict(confinement="3d", measured_accel_g=3.0, m_over_mp=9.0, eta_over_mass_ratio=9.0, valid=False)]
    path = tmp_path / "t.csv"
    table(rows).to_csv(path, index=False)
    frame = figures.read_table(path)
    assert len(frame) == 8
    text = figures.summary(frame, (1.5, 5.0))
    assert "3d   m ~ (A/g)^-2.00" in text and "(A/g)^-1.00" in text
    out = figures.plot(frame, tmp_path / "fig2.png", "test")
    assert out.stat().st_size > 10_000
