"""The factorial study of the negative mass (pdsim/studies/paper/negative_mass.py) and the seed-scatter
check of every study (honesty.py), on synthetic runs of known truth: the verdicts must find the region
that was put in, and only it."""

from __future__ import annotations

import itertools
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from pdsim.studies.paper import honesty, negative_mass as nm
from pdsim.studies.paper.study import Study

ACCELS = (4.0, 6.0, 9.0, 12.0)


class Store:
    """Configurations by key: only the two fields the factorial reads that a table does not hold."""

    def __init__(self):
        self.configs = {}

    def config(self, key):
        return self.configs[key]


def _runs(truth, seeds=4, error=0.01, scatter=0.01, source=nm.FACTORIAL, rng=None):
    rng = rng or np.random.default_rng(1)
    store, rows = Store(), []
    levels = [f.levels for f in nm.FACTORS]
    for conf, n, damping, drive, k in itertools.product(*levels):
        for accel in ACCELS:
            for seed in range(1, seeds + 1):
                key = f"{conf}-{n}-{damping}-{drive}-{k}-{accel}-{seed}"
                store.configs[key] = SimpleNamespace(material=SimpleNamespace(youngs_modulus_pa=nm.STIFFNESS[k]),
                                                     n_particles=n)
                m = truth(conf, n, damping, drive, k, accel) + rng.normal(0, scatter)
                rows.append(dict(key=key, source=source, engine="native", confinement=conf, frequency_hz=160.0,
                                 drive=drive, damping=damping, target_accel_g=accel, measured_accel_g=accel,
                                 # as a real study labels them: cells that depart from the paper's model
                                 variant=f"particles {n}, damping x{damping:g}, {k}", seed=seed, n_periods=150, valid=True, converged=True,
                                 equilibration_period=0, transient_periods=99, m_over_mp=m, m_over_mp_err=error,
                                 eta_over_mass_ratio=1.0 / accel + rng.normal(0, scatter),
                                 eta_over_mass_ratio_err=error))
    return Study(pd.DataFrame(rows), (), store)


def positive(conf, n, damping, drive, k, accel):
    return 0.6 / accel


def negative_in_one_corner(conf, n, damping, drive, k, accel):
    """m falls through zero at 6 g to -0.3 at 12 g, only for strict 1D with 100 spheres at damping x1."""
    if conf == "1d" and n == 100 and damping == 1.0:
        return 0.05 * (6.0 - accel)
    return positive(conf, n, damping, drive, k, accel)


def test_the_region_put_in_is_found_and_only_it():
    study = _runs(negative_in_one_corner)
    v = nm.verdict(study)
    # four cells (drive x k_n reading) cross zero near 6 g; no wider box was run, so the order is open
    assert v.verdict == "partly", v.summary
    assert "4 of 72 cells have m < 0 from about 6 g" in v.summary
    a = nm.answer(nm.cells(study))
    assert {(o.cell["confinement"], o.cell["particles"], o.cell["damping"]) for o in a.negative_from_six} == {("1d", 100, 1.0)}
    assert abs(a.most_negative.lowest + 0.3) < 0.05
    fit = nm.fits(nm.cells(study))[12.0]
    effects = {e.label(): e for e in fit.main_effects()}
    # averaged over the other choices, 100 spheres and damping x1 each pull m down at 12 g
    assert effects["particles = 100"].value < -3 * effects["particles = 100"].error
    assert effects["damping = 1.0"].value < -3 * effects["damping = 1.0"].error
    assert abs(effects["drive = kinematic"].value) < 3 * effects["drive = kinematic"].error


def test_no_negative_mass_anywhere_disagrees_and_an_incomplete_design_is_not_tested():
    assert nm.verdict(_runs(positive)).verdict == "disagrees"
    study = _runs(positive)
    half = Study(study.runs[study.runs["target_accel_g"] <= 6.0], (), study.store)
    v = nm.verdict(half)
    assert v.verdict == "not tested" and "4 g, 6 g" in v.finding


def test_the_paper_part_of_a_study_leaves_the_factorial_out():
    study = _runs(positive)
    assert study.paper_part().runs.empty
    assert len(study.runs) == 72 * 4 * 4


def test_the_seed_scatter_check_trusts_honest_errors_and_catches_small_ones():
    honest = honesty.by_confinement(honesty.table(_runs(positive, error=0.01, scatter=0.01)))
    assert set(honest["single run's error"]) == {"trusted"}
    small = honesty.by_confinement(honesty.table(_runs(positive, error=0.002, scatter=0.01)))
    assert set(small["single run's error"]) == {"too small: quote the seed spread"}
    ratio = float(small["m/m_p: scatter / own error"].iloc[0].split()[0])
    assert 3.5 < ratio < 6.5  # the errors were made five times too small


def _corner_rows(study, source, confinement, engine, accels, value, particles, seeds=4, rng=None):
    rng = rng or np.random.default_rng(7)
    rows = []
    for accel in accels:
        for seed in range(1, seeds + 1):
            key = f"{source}-{engine}-{confinement}-{accel}-{seed}"
            study.store.configs[key] = SimpleNamespace(
                material=SimpleNamespace(youngs_modulus_pa=nm.STIFFNESS["Hertz"]), n_particles=particles)
            rows.append(dict(key=key, source=source, engine=engine, confinement=confinement, frequency_hz=160.0,
                             drive="coupled", damping=1.0, target_accel_g=accel, measured_accel_g=accel, variant="",
                             seed=seed, n_periods=150, valid=True, converged=True, equilibration_period=0,
                             transient_periods=99, m_over_mp=value(accel) + rng.normal(0, 0.01), m_over_mp_err=0.01,
                             eta_over_mass_ratio=0.2, eta_over_mass_ratio_err=0.01))
    return rows


def test_the_corner_is_checked_in_both_engines_and_against_the_wider_boxes():
    study = _runs(negative_in_one_corner)
    column = lambda a: 0.05 * (6.0 - a)  # noqa: E731
    rows = (_corner_rows(study, nm.CORNER, "1d", "liggghts", (4.0, 12.0), column, 100)
            + _corner_rows(study, nm.CORNER, "1d", "native", (4.0, 12.0), column, 100)
            + _corner_rows(study, nm.CORNER_WIDE, "q2d", "native", ACCELS, lambda a: 0.5 * column(a), 250)
            + _corner_rows(study, nm.CORNER_WIDE, "3d", "native", ACCELS, lambda a: 0.25 * column(a), 250))
    both = Study(pd.concat([study.runs, pd.DataFrame(rows)], ignore_index=True), (), study.store)
    # the most negative cell is one of the four 1d/100/x1 cells; the corner was run with its choices
    most = nm.answer(nm.cells(both)).most_negative
    for r in rows:
        both.store.configs[r["key"]].material.youngs_modulus_pa = nm.STIFFNESS[most.cell["stiffness"]]
    both.runs.loc[both.runs["source"].isin([nm.CORNER, nm.CORNER_WIDE]), "drive"] = most.cell["drive"]
    v = nm.verdict(both)
    assert v.verdict == "agrees", v.summary
    assert "agree within 3σ" in v.finding and "1D column is the most negative" in v.summary
    # the wider boxes as negative as the column: the order the paper states is not there
    flat = [dict(r, m_over_mp=column(r["target_accel_g"])) if r["source"] == nm.CORNER_WIDE else r for r in rows]
    for r in flat:
        r["drive"] = most.cell["drive"]
    same = Study(pd.concat([study.runs, pd.DataFrame(flat)], ignore_index=True), (), both.store)
    assert nm.verdict(same).verdict == "partly"


@pytest.mark.slow
def test_the_heatmap_is_drawn_from_the_factorial(tmp_path):
    from pdsim.studies.paper import gallery

    paths = gallery.draw("negative_mass", _runs(negative_in_one_corner), tmp_path)
    assert [p.suffix for p in paths] == [".png", ".pdf"] and all(p.stat().st_size > 10_000 for p in paths)


def test_a_run_two_campaigns_share_belongs_to_both_in_either_order():
    """The corner reran some of the factorial's own runs (same keys): whichever campaign is read first,
    the factorial's cell keeps them and the corner finds them."""
    from pdsim.studies.paper.study import one_row_per_run

    factorial = pd.DataFrame({"key": ["a", "b", "c"], "source": nm.FACTORIAL, "seed": [1, 2, 3]})
    corner = pd.DataFrame({"key": ["c", "d"], "source": nm.CORNER, "seed": [3, 4]})
    for frames in ([factorial, corner], [corner, factorial]):
        study = Study(one_row_per_run(pd.concat(frames, ignore_index=True)), ())
        assert len(study.runs) == 4  # c is one run, not two seeds
        assert sorted(study.of_campaign(nm.FACTORIAL)["key"]) == ["a", "b", "c"]
        assert sorted(study.of_campaign(nm.CORNER)["key"]) == ["c", "d"]
