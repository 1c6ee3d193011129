"""The particle-impact benchmarks (pdsim contact-benchmarks): normal impacts in both engines against Hertz
theory within the stated tolerances, the closed forms, and the command's output and refusals."""

from __future__ import annotations

import csv
import subprocess
import sys

import jinja2
import pytest

from pdsim.engines.liggghts import deck
from pdsim.model import contact
from pdsim.studies import contact_benchmarks as cb
from pdsim.studies import contact_theory as theory
from tests.conftest import needs_liggghts
from tests.paths import ROOT


@pytest.fixture
def own_templates(monkeypatch):
    """The deck templates of this source tree (an installed pdsim.templates may be another clone's)."""
    monkeypatch.setattr(deck.environment(), "loader", jinja2.FileSystemLoader(ROOT / "templates"))


def _test1_case():
    pair = contact.pair_coefficients(cb.GLASS, 1.0, wall=False)
    return cb.normal_case("test1", pair, cb.GLASS, False, 20.0)


def _test2_case():
    pair = cb.wall_pair(cb.AL_ALLOY, cb.AL_ALLOY.radius_m)
    return cb.normal_case("test2", pair, cb.AL_ALLOY, True, 0.2)


def _run(engine, case, tmp_path):
    if engine == "native":
        from pdsim.engines.native import impact

        return impact.run(case)
    from pdsim.engines.liggghts import impact

    return impact.run(case, tmp_path / case.name)


ENGINES = ["native", pytest.param("liggghts", marks=[needs_liggghts, pytest.mark.liggghts])]


@pytest.mark.engine
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("make, speed", [(_test1_case, 20.0), (_test2_case, 0.2)], ids=["test1", "test2"])
def test_a_normal_elastic_impact_is_hertzian_within_the_stated_tolerances(engine, make, speed, tmp_path,
                                                                        own_templates):
    case = make()
    rows = cb.hertz_rows("x", _run(engine, case, tmp_path), engine, speed)
    assert {r.quantity for r in rows} == {"max_force_N", "max_overlap_m", "contact_time_s", "restitution"}
    for row in rows:
        assert row.ok, (row.quantity, row.value, row.reference, row.rel_error, row.tolerance)


@needs_liggghts
@pytest.mark.liggghts
def test_both_engines_integrate_the_same_damped_impact(tmp_path, own_templates):
    from pdsim.engines.liggghts import impact as liggghts
    from pdsim.engines.native import impact as native

    base = cb.wall_pair(cb.ALUMINA, cb.ALUMINA.radius_m)
    pair = theory.gamma_n_for_restitution(base, 0.6, 3.9)
    case = cb.normal_case("damped", pair, cb.ALUMINA, True, 3.9)
    a, b = native.run(case), liggghts.run(case, tmp_path / "damped")
    assert abs(cb.restitution(a) - cb.restitution(b)) < 1e-9
    assert abs(cb.restitution(a) - 0.6) / 0.6 < cb.TOL_DAMPED
    assert (abs(a.force_N - b.force_N).max() / a.force_N.max()) < 1e-9


@pytest.mark.slow
def test_the_closed_forms():
    pair = contact.pair_coefficients(cb.GLASS, 1.0, wall=False)
    # Hertz: energy 1/2 m v^2 = 2/5 k delta^5/2, and Chung & Ooi's constant 2.94
    d = theory.hertz_max_overlap_m(pair, 20.0)
    assert 0.5 * pair.m_eff_kg * 400.0 == pytest.approx(0.4 * pair.k_n_N_m32 * d**2.5, rel=1e-12)
    assert theory.HERTZ_TIME_FACTOR == pytest.approx(2.9432, abs=1e-4)
    assert theory.hertz_contact_time_s(pair, 20.0) == pytest.approx(contact.hertz_contact_time_s(pair, 20.0),
                                                                    rel=2e-3)
    assert theory.C1 == pytest.approx(1.15344, abs=1e-5) and theory.C2 == pytest.approx(0.79826, abs=1e-5)
    # the series and the numerical e of Eq. (6) agree within the first omitted order at small damping
    wall = cb.wall_pair(cb.ALUMINA, cb.ALUMINA.radius_m)
    damped = theory.gamma_n_for_restitution(wall, 0.98, 3.9)
    assert contact.restitution_coefficient(damped, 3.9) == pytest.approx(0.98, abs=1e-9)
    for v in (0.39, 3.9, 39.0):
        gap = abs(theory.restitution_series(damped, v) - contact.restitution_coefficient(damped, v))
        assert gap < theory.series_truncation(damped, v)


@pytest.mark.slow
def test_gross_sliding_beyond_the_limit_only():
    import math

    wall = cb.wall_pair(cb.ALUMINA, cb.ALUMINA.radius_m)
    pair = theory.gamma_n_for_restitution(wall, 0.98, 3.9)
    m = cb.ALUMINA.density_kg_m3 * 4.0 / 3.0 * math.pi * cb.ALUMINA.radius_m**3
    slides = {}
    for angle in (20.0, 60.0):
        a = math.radians(angle)
        case = cb.Oblique(angle, (3.9 * math.sin(a), 0.0, -3.9 * math.cos(a)), (0.0, 0.0, 0.0))
        v, w, slides[angle], _ = cb.sliding_rebound(pair, cb.ALUMINA, case)
        # the friction impulse mu int|F_n| dt takes v_t down and spins the sphere up about y
        impulse = pair.friction * theory.normal_impact(pair, 3.9 * math.cos(a)).abs_impulse_Ns
        assert v[0] == pytest.approx(case.velocity_m_s[0] - impulse / m, rel=1e-12)
        assert w[1] > 0.0
    # tan(theta) > 1.1 (7/2) mu (1 + e): about 35 degrees for the suite's alumina
    assert slides == {20.0: False, 60.0: True}


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "pdsim.cli", *args], capture_output=True, text=True, timeout=300,
                          cwd=cwd)


@pytest.mark.engine
def test_the_command_writes_the_columns_and_figures_and_exits_0(tmp_path):
    out = tmp_path / "bench"
    done = _cli("contact-benchmarks", "--engine", "native", "--out", str(out), cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    with open(out / cb.RESULTS) as handle:
        reader = csv.reader(handle)
        assert tuple(next(reader)) == cb.COLUMNS
        rows = list(reader)
    assert {row[0] for row in rows} == {"1", "2", "3", "4", "5", "6", "7", "8"}
    assert all(row[6] in ("true", "") for row in rows)
    assert (out / cb.FORCE_FIGURE).stat().st_size > 0 and (out / cb.REBOUND_FIGURE).stat().st_size > 0
    assert "test 4:" in done.stderr
    # a second time without --overwrite is refused, naming the option
    again = _cli("contact-benchmarks", "--engine", "native", "--out", str(out), cwd=tmp_path)
    assert again.returncode == 2 and "--out" in again.stderr


# the default engine is LIGGGHTS, whose absence (exit 3) is found before a bad --out
@pytest.mark.parametrize("args, named", [(["--engine", "lammps"], "--engine"),
                                         pytest.param(["--out", "afile"], "--out", marks=needs_liggghts)])
def test_bad_input_exits_2_naming_the_option(tmp_path, args, named):
    (tmp_path / "afile").write_text("x")
    done = _cli("contact-benchmarks", *args, cwd=tmp_path)
    assert done.returncode == 2
    assert named in done.stderr
    assert not (tmp_path / cb.RESULTS).exists()


def test_a_missing_liggghts_exits_3(tmp_path, monkeypatch):
    monkeypatch.setenv("PDSIM_LIGGGHTS", str(tmp_path / "no-liggghts"))
    done = _cli("contact-benchmarks", "--engine", "liggghts", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert done.returncode == 3, done.stderr
    assert not (tmp_path / "o").exists()
