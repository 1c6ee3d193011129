"""A modal table of a force-driven structure gives the force's shapes at its point in their own column."""

import pytest

from pdsim.model import modal_table


def test_a_force_shape_column_is_the_modes_participation(tmp_path):
    path = tmp_path / "tip.csv"
    path.write_text("frequency_hz,damping_ratio,shape_per_sqrt_kg,force_shape_per_sqrt_t\n18.1,0.01,0.37,11.6\n")
    (mode,) = modal_table.read(path)
    assert mode.participation == pytest.approx(11.6 / 1000**0.5)


def test_a_force_shape_beside_a_participation_is_refused(tmp_path):
    path = tmp_path / "both.csv"
    path.write_text("frequency_hz,damping_ratio,shape_per_sqrt_kg,participation_sqrt_kg,force_shape_per_sqrt_kg\n"
                    "18.1,0.01,0.37,0.5,0.37\n")
    with pytest.raises(modal_table.ModalTableError, match="participation is given in two columns"):
        modal_table.read(path)
