"""design predict --modes: a structure of several modes in place of the primary. One mode that is the
surface's own primary predicts what the primary does, to rounding; two modes are balanced at the damper's
point; a table that cannot be, or given beside the primary's fields, is refused before any work."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from pdsim.cli.main import main
from pdsim.model import modes
from pdsim.model.primary import PrimarySystem
from tests.paths import ROOT

SURFACE = ROOT / "docs" / "results" / "design" / "glass_surface.json"
BAND = ["--base-amplitude", "5e-5", "--from", "29", "--to", "34", "--points", "4"]


def _table(path, rows):
    path.write_text("frequency_hz,damping_ratio,shape_per_sqrt_kg,participation_sqrt_kg\n"
                    + "".join(",".join(repr(float(v)) for v in row) + "\n" for row in rows))
    return path


@pytest.mark.slow
def test_one_mode_that_is_the_primary_predicts_what_the_primary_does(tmp_path):
    one = modes.of_primary(PrimarySystem(mass_kg=1.0, stiffness_N_m=39500.0, damping_N_s_m=2.0))
    table = _table(tmp_path / "one.csv", [(one.frequency_hz, one.damping_ratio, one.shape, one.participation)])
    assert main(["-q", "design", "predict", str(SURFACE), *BAND, "--out", str(tmp_path / "a")]) == 0
    assert main(["-q", "design", "predict", str(SURFACE), *BAND, "--modes", str(table), "--out", str(tmp_path / "b")]) == 0
    a, b = pd.read_csv(tmp_path / "a" / "frf.csv"), pd.read_csv(tmp_path / "b" / "frf.csv")
    assert len(a) == len(b) and a["accel_g"].notna().all()
    for column in ("undamped_z_m", "rigid_z_m", "accel_g", "z_m", "accel_lo_g", "accel_hi_g", "m_over_mp"):
        assert np.allclose(b[column], a[column], rtol=1e-9, atol=0), column


@pytest.mark.slow
def test_two_modes_are_balanced_at_the_dampers_point(tmp_path):
    rows = [(31.6, 0.005, 0.9, 1.1), (80.0, 0.01, -0.7, 0.4)]
    table = _table(tmp_path / "two.csv", rows)
    assert main(["-q", "design", "predict", str(SURFACE), *BAND, "--modes", str(table), "--out", str(tmp_path)]) == 0
    frf = pd.read_csv(tmp_path / "frf.csv")
    structure = modes.Structure(tuple(modes.Mode(frequency_hz=f, damping_ratio=z, shape=s, participation=p)
                                      for f, z, s, p in rows))
    for _, row in frf.iterrows():
        w = 2 * math.pi * row["frequency_hz"]
        assert row["undamped_z_m"] == pytest.approx(abs(structure.response(w, 0.0, 5e-5, "base")), rel=1e-12)
        # a fixed point: the damper's point moves with the A_gamma the surfaces were read at
        assert row["z_m"] * w**2 / 9.8 == pytest.approx(row["accel_g"], rel=1e-12)


def test_a_modal_table_beside_the_primarys_fields_or_one_that_cannot_be_is_refused(tmp_path, capsys):
    table = _table(tmp_path / "one.csv", [(31.6, 0.005, 1.0, 1.0)])
    assert main(["design", "predict", str(SURFACE), *BAND, "--modes", str(table), "--mass", "2",
                 "--out", str(tmp_path / "a")]) == 2
    assert "--modes" in capsys.readouterr().err
    bad = _table(tmp_path / "bad.csv", [(31.6, 1.5, 1.0, 1.0)])
    assert main(["design", "predict", str(SURFACE), *BAND, "--modes", str(bad), "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "the modal table" in err and "damping_ratio" in err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
