"""The surfaces of m and eta and the harmonic-balance response predicted from them, against closed forms
(a damper of constant m and eta is a complex mass), and the command line's refusals."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from pdsim.cli.main import main
from pdsim.design import response, surrogate
from pdsim.errors import ConfigError
from pdsim.model.primary import PrimarySystem
from tests.paths import ROOT

PRIMARY = {"mass_kg": 1.0, "stiffness_N_m": 39500.0, "damping_N_s_m": 2.0, "gravity_m_s2": 9.81}
MP = 0.065


def table(m_over_mp, eta_ratio, accels=(0.3, 1.0, 3.0, 6.0, 12.0), freqs=(24.0, 28.0, 32.0, 36.0, 44.0),
          err=0.002) -> pd.DataFrame:
    """Pooled rows of a damper whose m/m_p and eta/(m_p/M) are the functions given of (A, f)."""
    rows = [{"row": "pooled", "status": "complete", "measured_accel_g": a, "frequency_hz": f,
             "m_over_mp": m_over_mp(a, f), "m_over_mp_err": err, "eta_over_mass_ratio": eta_ratio(a, f),
             "eta_over_mass_ratio_err": err} for a in accels for f in freqs]
    return pd.DataFrame(rows)


def damper():
    return {"campaign": "synthetic", "mp_kg": MP, "primary": dict(PRIMARY)}


@pytest.mark.slow
def test_a_smooth_surface_is_interpolated_within_its_errors_and_reloads_to_the_same_numbers(tmp_path):
    smooth = lambda a, f: 0.2 + 0.05 * math.log(a) - 0.002 * (f - 32.0)  # noqa: E731
    surface = surrogate.fit(table(smooth, lambda a, f: 0.4 - 0.01 * a), damper())
    a, f = np.array([0.5, 2.0, 8.0]), np.array([26.0, 30.0, 40.0])
    mean, sd = surface.predict("m_over_mp", a, f)
    truth = np.array([smooth(x, y) for x, y in zip(a, f)])
    assert np.all(np.abs(mean - truth) < 0.01) and np.all(sd < 0.01)
    again = surrogate.load(surface.save(tmp_path / "surface.json"))
    np.testing.assert_allclose(again.predict("m_over_mp", a, f)[0], mean, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(again.predict("eta_over_mass_ratio", a, f)[1],
                               surface.predict("eta_over_mass_ratio", a, f)[1], rtol=1e-12, atol=1e-14)


def test_a_surface_does_not_extrapolate():
    surface = surrogate.fit(table(lambda a, f: 0.1, lambda a, f: 0.4), damper())
    for a, f in ((20.0, 30.0), (2.0, 60.0), (0.1, 30.0)):
        with pytest.raises(ConfigError) as err:
            surface.predict("m_over_mp", a, f)
        assert err.value.parameter == "surface" and "outside the sampled region" in err.value.reason


@pytest.mark.slow
def test_a_constant_damper_is_the_complex_mass_of_eqs_8_11():
    # m and eta constant: every fixed point is the closed form with m_d = (M + m) e^{-i atan eta} - M
    m_ratio, eta_ratio = 0.4, 0.5
    surface = surrogate.fit(table(lambda a, f: m_ratio, lambda a, f: eta_ratio), damper())
    primary = PrimarySystem(**PRIMARY)
    freqs = np.array([27.0, 30.0, 31.0, 33.0, 40.0])
    U = 1e-4
    out = response.predict(surface, primary, freqs, U, "base", draws=8)
    m_d = response.damper_mass(m_ratio * MP, eta_ratio * MP / 1.0, 1.0)
    for _, row in out.iterrows():
        w = 2 * math.pi * row["frequency_hz"]
        z = abs(response.amplitude(primary, w, m_d, U, "base"))
        assert row["accel_g"] == pytest.approx(w**2 * z / 9.81, rel=2e-3)
        assert row["stable"] and row["accel_lo_g"] <= row["accel_g"] * 1.01 and row["accel_hi_g"] >= row["accel_g"] * 0.99
    # the damper's loss lowers and its mass shifts the peak from the empty primary's
    peak = out.loc[out["accel_g"].idxmax()]
    assert peak["accel_g"] < (peak["undamped_z_m"] * (2 * math.pi * peak["frequency_hz"]) ** 2 / 9.81)


@pytest.mark.slow
def test_a_rigid_damper_is_the_rigid_mass_and_force_excitation_too():
    surface = surrogate.fit(table(lambda a, f: 1.0, lambda a, f: 0.0), damper())
    primary = PrimarySystem(**PRIMARY)
    out = response.predict(surface, primary, np.array([28.0, 36.0]), 2.0, "force", draws=4)
    for _, row in out.iterrows():
        assert row["z_m"] == pytest.approx(row["rigid_z_m"], rel=2e-3)


@pytest.mark.slow
def test_a_loss_that_falls_with_amplitude_gives_several_fixed_points_near_the_resonance():
    # eta falling steeply with A_gamma (a bed that stops dissipating when thrown high): near the
    # resonance both a low, damped and a high, undamped response balance, with an unstable one between
    falling = lambda a, f: 4.0 / (1.0 + (a / 2.0) ** 4)  # noqa: E731
    surface = surrogate.fit(table(lambda a, f: 0.0, falling, accels=np.geomspace(0.3, 12.0, 12), err=0.001),
                            damper())
    primary = PrimarySystem(mass_kg=1.0, stiffness_N_m=39500.0, damping_N_s_m=4.0)
    out = response.predict(surface, primary, np.linspace(30.0, 33.5, 8), 4e-5, "base", draws=4)
    several = out.groupby("frequency_hz")["branch"].max()
    assert (several >= 2).any(), out[["frequency_hz", "branch", "accel_g", "stable"]]
    three = out[out["frequency_hz"] == several.idxmax()]
    assert list(three["stable"])[:3] == [True, False, True]


def test_crossings_find_each_root_and_its_stability():
    a = np.linspace(0.0, 10.0, 101)
    roots = response._crossings(a, a + np.sin(a))  # predicted - A = sin(A): roots at pi, 2 pi, 3 pi
    assert [round(r, 2) for r, _ in roots[1:]] == [3.14, 6.28, 9.42]
    assert [s for _, s in roots[1:]] == [True, False, True]


@pytest.mark.slow
def test_the_command_line_fits_and_predicts_and_refuses_bad_input(tmp_path, capsys):
    surface = surrogate.fit(table(lambda a, f: 0.3, lambda a, f: 0.4), damper())
    path = surface.save(tmp_path / "s.json")
    out = tmp_path / "frf"
    assert main(["design", "predict", str(path), "--base-amplitude", "1e-4", "--from", "26", "--to", "40",
                 "--points", "8", "--out", str(out)]) == 0
    frame = pd.read_csv(out / "frf.csv")
    assert len(frame) >= 8 and (out / "frf.png").stat().st_size > 1000
    capsys.readouterr()
    for argv, words in (
        (["--base-amplitude", "1e-4", "--from", "10", "--to", "40"], "--from/--to"),
        (["--base-amplitude", "-1", "--from", "26", "--to", "40"], "--base-amplitude"),
        (["--base-amplitude", "1e-4", "--from", "30", "--to", "26"], "--from/--to"),
        (["--base-amplitude", "1e-4", "--from", "26", "--to", "40", "--mass", "0"], "--mass"),
    ):
        assert main(["design", "predict", str(path), *argv, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err
    (tmp_path / "bad.json").write_text("{}")
    assert main(["design", "predict", str(tmp_path / "bad.json"), "--force", "1", "--from", "26", "--to", "40"]) == 2
    assert main(["design", "fit", str(tmp_path / "none.toml")]) == 2


def test_a_prediction_says_each_step_before_it_starts_and_quiet_keeps_only_its_result(tmp_path, capsys):
    surface = surrogate.fit(table(lambda a, f: 0.3, lambda a, f: 0.4), damper())
    path = surface.save(tmp_path / "s.json")
    argv = ["design", "predict", str(path), "--base-amplitude", "1e-4", "--from", "26", "--to", "40",
            "--points", "20", "--out", str(tmp_path / "frf")]
    assert main(argv) == 0
    said = capsys.readouterr().err.splitlines()
    steps = [next(i for i, line in enumerate(said) if words in line)
             for words in ("reading the surface", "harmonic balance at 20 frequencies", "harmonic balance: 1 of 20",
                           "harmonic balance: 20 of 20", "drawing", "fixed points at 20 frequencies")]
    assert steps == sorted(steps)
    # a line every tenth of the frequencies, not one per frequency
    assert 10 <= sum("harmonic balance:" in line for line in said) <= 12
    assert main(["-q", *argv, "--overwrite"]) == 0
    quiet = capsys.readouterr().err.splitlines()
    assert len(quiet) == 1 and "fixed points at 20 frequencies" in quiet[0]  # the result, not the steps


def test_a_surface_draws_on_one_blas_thread_whatever_the_machine_sets():
    from threadpoolctl import threadpool_info, threadpool_limits

    surface = surrogate.fit(table(lambda a, f: 0.3 + 0.01 * a, lambda a, f: 0.4), damper())
    with surrogate.one_blas_thread():
        assert {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"} == {1}
    a, f = np.geomspace(0.5, 10.0, 50), np.full(50, 30.0)
    with threadpool_limits(1, user_api="blas"):
        one = surface.sample("m_over_mp", a, f, 8)
    with threadpool_limits(2, user_api="blas"):
        two = surface.sample("m_over_mp", a, f, 8)
    assert np.array_equal(one, two)


def test_a_table_that_cannot_make_a_surface_is_refused():
    with pytest.raises(ConfigError) as err:
        surrogate.fit(table(lambda a, f: 0.1, lambda a, f: 0.4, accels=np.geomspace(0.5, 8, 8), freqs=(30.0,)), damper())
    assert err.value.parameter == "table" and "one frequency" in err.value.reason
    with pytest.raises(ConfigError) as err:
        surrogate.fit(pd.DataFrame({"frequency_hz": [1.0]}), damper())
    assert err.value.parameter == "table"


def test_the_higher_harmonics_share_of_a_signal_is_measured():
    from pdsim.design.check import harmonics_share

    s, periods = 64, 10
    t = np.arange(s * periods) / s
    signal = 3.0 * np.cos(2 * np.pi * t + 0.3) + 0.3 * np.cos(2 * np.pi * 3 * t) + 0.4 * np.sin(2 * np.pi * 2 * t)
    assert harmonics_share(signal, s, periods) == pytest.approx(0.5 / 3.0, rel=1e-9)
    assert harmonics_share(np.cos(2 * np.pi * t), s, periods) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.slow
def test_a_prediction_is_compared_with_direct_runs_point_by_point():
    from pdsim.design.check import compare

    surface = surrogate.fit(table(lambda a, f: 0.4, lambda a, f: 0.5), damper())
    primary = PrimarySystem(**PRIMARY)
    m_d = response.damper_mass(0.4 * MP, 0.5 * MP, 1.0)
    rows = []
    for f, shift in ((28.0, 0.0), (31.0, 0.0), (34.0, 0.5)):
        w = 2 * math.pi * f
        a = w**2 * abs(response.amplitude(primary, w, m_d, 1e-4, "base")) / 9.81
        rows.append({"amplitude_m": 1e-4, "frequency_hz": f, "measured_accel_g": a + shift,
                     "measured_accel_g_err": 0.01, "harmonics_share": 0.05})
    out = compare(surface, primary, pd.DataFrame(rows), draws=8)
    assert list(out["agree"]) == [True, True, False]
    assert out["difference_g"].iloc[2] == pytest.approx(-0.5, abs=0.02)


def closed_peak(primary, m_d, level, lo, hi):
    """(f, Z) of the closed-form response's peak of a constant complex mass, on a fine grid."""
    f = np.linspace(lo, hi, 40001)
    z = np.abs(response.amplitude(primary, 2 * math.pi * f, m_d, level, "base"))
    return f[z.argmax()], z.max()


@pytest.mark.slow
def test_the_peak_of_a_constant_damper_is_the_closed_forms_and_outside_the_surface_it_is_refused():
    surface = surrogate.fit(table(lambda a, f: 0.4, lambda a, f: 0.5), damper())
    primary = PrimarySystem(**PRIMARY)
    top = response.peak(surface, primary, (27.0, 40.0), 5e-5, draws=12, points=131)
    f_true, z_true = closed_peak(primary, response.damper_mass(0.4 * MP, 0.5 * MP, 1.0), 5e-5, 27.0, 40.0)
    assert top.z_m == pytest.approx(z_true, rel=2e-3) and abs(top.frequency_hz - f_true) <= 0.1
    assert 0 < top.z_err_m < 0.05 * top.z_m and top.frequency_err_hz > 0
    f_alone, z_alone = closed_peak(primary, 0.0, 5e-5, 27.0, 40.0)
    assert top.alone_z_m == pytest.approx(z_alone, rel=1e-4) and top.reduction == pytest.approx(1 - z_true / z_alone,
                                                                                                  rel=5e-3)
    for band, level, where in (((27.0, 50.0), 5e-5, "outside the frequencies"), ((27.0, 40.0), 1e-3, "above"),
                               ((24.0, 26.0), 1e-6, "below")):
        with pytest.raises(ConfigError) as err:
            response.peak(surface, primary, band, level, draws=4)
        assert err.value.parameter == "band" and where in err.value.reason


@pytest.mark.slow
def test_the_measured_and_predicted_peaks_are_compared_as_their_own_quantities():
    from pdsim.design.check import compare, peaks

    surface = surrogate.fit(table(lambda a, f: 0.4, lambda a, f: 0.5), damper())
    primary = PrimarySystem(**PRIMARY)
    m_d = response.damper_mass(0.4 * MP, 0.5 * MP, 1.0)
    rows = []
    for u, moved in ((5e-5, 0.0), (4e-5, 1.0)):  # the second amplitude's peak is measured one point early
        for f in (28.0, 30.0, 31.0, 32.0, 34.0):
            w = 2 * math.pi * f
            a = w**2 * abs(response.amplitude(primary, w, m_d, u, "base")) / 9.81
            rows.append({"amplitude_m": u, "frequency_hz": f, "measured_accel_g": a * (1 + moved * (f == 30.0)),
                         "measured_accel_g_err": 0.002, "harmonics_share": 0.01})
    out = peaks(surface, primary, compare(surface, primary, pd.DataFrame(rows), draws=8), draws=8).set_index(
        "amplitude_m")
    good, bad = out.loc[5e-5], out.loc[4e-5]
    assert good["peak_z_agree"] and good["peak_hz_agree"] and good["measured_peak_hz"] == 31.0
    assert good["measured_peak_resolution_hz"] == 0.5
    f_true, z_true = closed_peak(primary, m_d, 5e-5, 28.0, 34.0)
    assert good["between_peak_z_m"] == pytest.approx(z_true, rel=3e-3)
    assert bad["measured_peak_hz"] == 30.0 and not bad["peak_hz_agree"]


@pytest.mark.slow
def test_no_peak_verdict_is_claimed_where_the_measured_peak_has_no_prediction():
    from pdsim.design.check import peaks

    surface = surrogate.fit(table(lambda a, f: 0.4, lambda a, f: 0.5), damper())
    compared = pd.DataFrame({"amplitude_m": 5e-5, "frequency_hz": [30.0, 31.0, 32.0],
                             "measured_accel_g": [3.0, 9.0, 4.0], "measured_accel_g_err": 0.01,
                             "predicted_accel_g": [3.0, math.nan, 4.0], "predicted_lo_g": [2.9, math.nan, 3.9],
                             "predicted_hi_g": [3.1, math.nan, 4.1],
                             "note": ["", "no fixed point in the sampled accelerations", ""]})
    row = peaks(surface, PrimarySystem(**PRIMARY), compared, draws=4).iloc[0]
    assert row["measured_peak_hz"] == 31.0 and "no fixed point" in row["peak_note"]
    assert "peak_z_agree" not in row or not isinstance(row["peak_z_agree"], bool)


def test_points_whose_runs_reach_their_steady_state_late_are_named():
    from pdsim.design.check import _unsteady

    runs = pd.DataFrame({"point": ["a", "a", "b"], "seed": [1, 2, 1], "status": "complete",
                         "equilibration_period": [49, 3, 20], "transient_periods": 20})
    notes = _unsteady(runs)
    assert set(notes) == {"a"} and "period 49 (seeds 1)" in notes["a"] and "after the 20 discarded" in notes["a"]


@pytest.mark.engine
def test_the_command_line_checks_a_prediction_against_a_direct_campaign(tmp_path, capsys):
    # a synthetic surface, and a tiny damper on the same primary run directly at three frequencies
    surface = surrogate.fit(table(lambda a, f: 0.4, lambda a, f: 0.5), damper())
    path = surface.save(tmp_path / "s.json")
    direct = tmp_path / "direct.toml"
    direct.write_text("""description = "tiny direct"
output = "direct.out"

[base]
confinement = "q1d"
engine = "native"
particles = 5
periods = 4
transient = 2
blocks = 2
samples_per_period = 50
settle_s = 0.002
settle_check = false
[base.primary]
mass_kg = 1.0
stiffness_N_m = 39500
damping_N_s_m = 2.0

[sweep]
amplitude_m = [5e-5]
frequency_hz = [28.0, 31.0, 34.0]
seeds = 4
""")
    assert main(["-q", "campaign", "run", str(direct), "--workers", "1"]) == 0
    out = tmp_path / "check"
    capsys.readouterr()
    assert main(["design", "check", str(path), str(direct), "--out", str(out)]) == 0
    said = capsys.readouterr().err
    assert "points agree within 3 combined errors" in said and "U = 0.05 mm: peak measured" in said
    points, tops = pd.read_csv(out / "check.csv"), pd.read_csv(out / "peaks.csv")
    assert len(points) == 3 and points["predicted_accel_g"].notna().all() and "steady_note" in points
    assert len(tops) == 1 and tops["measured_peak_hz"].iloc[0] == 31.0
    assert (out / "check.png").stat().st_size > 1000


def test_a_band_that_does_not_hold_its_fixed_point_is_still_drawn(tmp_path):
    from pdsim.design import figure

    frame = pd.DataFrame({"frequency_hz": [30.0, 31.0], "undamped_z_m": 1e-3, "rigid_z_m": 1e-3, "branch": 0,
                          "accel_g": [2.0, 3.0], "accel_lo_g": [2.1, 2.5], "accel_hi_g": [2.4, 3.5], "stable": True})
    out = figure.draw(frame, PrimarySystem(**PRIMARY), "base", 1e-4, tmp_path / "frf.png")
    assert out.stat().st_size > 1000


@pytest.mark.slow
def test_a_surface_never_predicts_a_negative_loss_factor():
    """The shipped 3d surface's linear fit reached eta/(m_p/M) = -0.089 near 11 Hz at U = 0.2 mm;
    fitted through the softplus warp, neither the surface nor its draws nor the response go below zero."""
    
    shipped = ROOT / "docs" / "results" / "design" / "paper3d_surface.json"
    surface = surrogate.load(shipped)
    assert surface.transforms == surrogate.TRANSFORMS
    a, f = np.meshgrid(np.linspace(0.2, 14.8, 60), np.linspace(10.6, 19.0, 40))
    inside = surface.inside(a.ravel(), f.ravel())
    eta = surface.predict("eta_over_mass_ratio", a.ravel()[inside], f.ravel()[inside], std=False)
    assert eta.min() > 0
    assert surface.sample("eta_over_mass_ratio", a.ravel()[inside][:200], f.ravel()[inside][:200], 8).min() > 0
    primary = response.primary_of(surface.damper["primary"])
    curve = response.predict(surface, primary, np.linspace(10.6, 19.0, 12), 2e-4, "base", draws=4)
    assert curve["eta_over_mass_ratio"].dropna().min() > 0
    # the rigid limit on its sampled points: m/m_p = 1 and eta next to nothing at 0.2 g
    assert surface.predict("m_over_mp", 0.2, 15.0, std=False) == pytest.approx(1.0, abs=0.01)
    assert surface.predict("eta_over_mass_ratio", 0.2, 15.0, std=False) < 0.002
    # a surface of the old format, fitted linearly, has its eta clipped at zero
    old = surrogate.Surface(surface.accel_g, surface.frequency_hz, surface.values, surface.kernels, surface.damper)
    assert old.predict("eta_over_mass_ratio", a.ravel()[inside], f.ravel()[inside], std=False).min() >= 0.0
