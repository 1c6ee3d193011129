"""``pdsim crossval``: the agreement criterion, and both engines on short runs of many spheres.

With many spheres the trajectories part after a few impacts (the dynamics is
chaotic), so the check is statistical: A_gamma/g, m/m_p and eta/(m_p/M) of
the two engines within three combined block standard errors (with the small
floors of :mod:`pdsim.studies.crossval`).
"""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from pdsim.studies import crossval
from pdsim.cli.main import main
from pdsim.studies.crossval import Row
from tests.conftest import needs_liggghts


def test_agreement_is_three_combined_block_errors():
    row = Row("m/m_p", 0.30, 0.03, 0.30 + 0.99 * 3 * math.hypot(0.03, 0.04), 0.04)
    assert row.tolerance == pytest.approx(3 * 0.05)
    assert row.agree
    assert not Row("m/m_p", 0.30, 0.03, 0.30 + 1.01 * 3 * 0.05, 0.04).agree
    assert not Row("m/m_p", 0.30, 0.03, 0.30 - 1.01 * 3 * 0.05, 0.04).agree


def test_agreement_floors_apply_where_the_block_errors_vanish():
    # a periodic run: every block equal, the engines differ only by rounding carried through the transient
    assert Row("A_gamma/g", 3.0, 0.0, 3.0 * (1 + 0.009), 0.0).agree
    assert not Row("A_gamma/g", 3.0, 0.0, 3.0 * (1 + 0.011), 0.0).agree
    assert Row("m/m_p", 0.0, 0.0, 0.0049, 0.0).agree
    assert not Row("m/m_p", 0.0, 0.0, 0.0051, 0.0).agree


def _run(accel_g, m, m_err, eta, eta_err):
    return SimpleNamespace(measured_accel_g=accel_g, m_over_mp=m, m_over_mp_err=m_err, eta_over_mass_ratio=eta,
                           eta_over_mass_ratio_err=eta_err, valid=True, converged=True, equilibration_period=0,
                           transient_periods=20)


def test_one_seed_keeps_its_block_errors():
    est = crossval.estimates([_run(3.4, 0.15, 0.01, 0.44, 0.02)], [0.003])
    assert est == {"A_gamma/g": (3.4, 0.003), "m/m_p": (0.15, 0.01), "eta/(m_p/M)": (0.44, 0.02)}


def test_the_spread_between_seeds_enters_the_error_when_it_exceeds_the_block_errors():
    # 3d at 160 Hz: block errors of 0.002-0.006 in m/m_p, but seeds 0.01 apart
    runs = [_run(3.67, m, 0.002, 0.44, 0.02) for m in (0.124, 0.135, 0.143, 0.146)]
    est = crossval.estimates(runs, [0.002] * 4)
    assert est["m/m_p"][0] == pytest.approx(0.137)
    # the one pooling rule: the seed spread's standard error widened by Student's t for four seeds
    from pdsim.analysis.pooling import small_sample_factor

    assert est["m/m_p"][1] == pytest.approx(np.std([0.124, 0.135, 0.143, 0.146], ddof=1) / 2 * small_sample_factor(4))
    # eta: the seeds agree exactly, so the block errors (over 4 runs) remain
    assert est["eta/(m_p/M)"] == (pytest.approx(0.44), pytest.approx(0.02 / 2))


def test_a_missing_value_never_agrees():
    assert not Row("eta/(m_p/M)", float("nan"), 0.01, 0.5, 0.01).agree
    assert Row("eta/(m_p/M)", float("nan"), 0.01, 0.5, 0.01).to_dict()["reference"] is None


@pytest.mark.engine
def test_bad_input_is_refused_before_anything_runs(tmp_path, capsys):
    assert main(["crossval", "--frequency", "-5", "--workdir", str(tmp_path / "x")]) == 2
    assert "frequency" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    assert main(["crossval", "--seeds", "0", "--workdir", str(tmp_path / "y")]) == 2
    assert not (tmp_path / "y").exists()
    assert main(["crossval", "--confinement", "2d", "--workdir", str(tmp_path / "z")]) == 2
    assert "invalid --confinement: unknown '2d'" in capsys.readouterr().err
    assert main(["crossval", "--engines", "native", "native", "--workdir", str(tmp_path / "z")]) == 2
    assert main(["crossval", "--engines", "liggghts", "lammps", "--workdir", str(tmp_path / "z")]) == 2
    assert not (tmp_path / "z").exists()


@needs_liggghts
@pytest.mark.liggghts
@pytest.mark.parametrize("confinement, periods", [("1d", 100), ("q1d", 40)])
def test_many_spheres_agree_in_the_statistics(tmp_path, capsys, confinement, periods):
    code = main(["crossval", "--confinement", confinement, "--frequency", "160", "--accel", "3.4",
                 "--periods", str(periods), "--transient", "5", "--blocks", "10", "--samples-per-period", "100",
                 "--workdir", str(tmp_path), "--json"])
    captured = capsys.readouterr()
    out = captured.err  # the table, for people
    record = json.loads(captured.out)  # with --json, stdout is the record alone
    assert [row["quantity"] for row in record["rows"]] == ["A_gamma/g", "m/m_p", "eta/(m_p/M)"]
    failed = [row for row in record["rows"] if not row["agree"]]
    assert not failed, out
    assert code == 0
    (lig,), (nat,) = record["results"]["liggghts"], record["results"]["native"]
    assert lig["engine"] == "liggghts" and nat["engine"] == "native"
    # the trajectories have parted: the agreement is statistical, not a copy
    assert nat["m_over_mp"] != lig["m_over_mp"]
    assert (tmp_path / "crossval.json").exists()
    # the tolerance is set by the block errors here, not by the floors
    m_row = record["rows"][1]
    assert m_row["tolerance"] == pytest.approx(
        crossval.SIGMAS * math.hypot(m_row["reference_err"], m_row["other_err"]))


def test_compare_pairs_the_pooled_rows_of_two_engines():
    import pandas as pd

    from pdsim.studies import compare

    base = {"row": "pooled", "confinement": "q1d", "frequency_hz": 160.0, "accel_g": 3.4, "seeds": 6,
            "measured_accel_g": 3.42, "measured_accel_g_err": 0.001, "eta_over_mass_ratio": 0.57,
            "eta_over_mass_ratio_err": 0.005}
    frame = pd.DataFrame([
        {**base, "engine": "liggghts", "m_over_mp": 0.12, "m_over_mp_err": 0.01},
        {**base, "engine": "native", "m_over_mp": 0.13, "m_over_mp_err": 0.01},
        {**base, "accel_g": 6.0, "engine": "liggghts", "m_over_mp": 0.02, "m_over_mp_err": 0.002},
        {**base, "accel_g": 6.0, "engine": "native", "m_over_mp": 0.09, "m_over_mp_err": 0.002},
        {**base, "row": "run", "engine": "native", "m_over_mp": 9.0, "m_over_mp_err": 0.0},
    ])
    table = compare.compare(frame)
    m = table[table["quantity"] == "m/m_p"].set_index("accel_g")
    assert bool(m.loc[3.4, "agree"]) and not bool(m.loc[6.0, "agree"])
    assert m.loc[6.0, "difference"] == pytest.approx(0.07)
    assert "**no**" in compare.markdown(table)


def test_compare_names_a_point_by_a_swept_nested_field_and_the_target_acceleration():
    import pandas as pd

    from pdsim.studies import compare

    base = {"row": "pooled", "confinement": "q1d", "frequency_hz": 8.0, "target_accel_g": 4.0, "seeds": 4,
            "measured_accel_g": 4.0, "measured_accel_g_err": 0.001, "eta_over_mass_ratio": 0.18,
            "eta_over_mass_ratio_err": 0.003, "m_over_mp": 1.15, "m_over_mp_err": 0.001}
    rows = []
    for gap, native_shift in ((0.009, 0.0), (0.024, 0.1)):
        rows.append({**base, "engine": "liggghts", "enclosure.lid_gap_m": gap})
        rows.append({**base, "engine": "native", "enclosure.lid_gap_m": gap, "m_over_mp": 1.15 + native_shift})
    frame = pd.DataFrame(rows)
    table = compare.compare(frame)
    m = table[table["quantity"] == "m/m_p"].set_index("enclosure.lid_gap_m")
    assert bool(m.loc[0.009, "agree"]) and not bool(m.loc[0.024, "agree"])
    assert set(table["accel_g"]) == {4.0}
    assert "| 0.024 | m/m_p |" in compare.markdown(table)
