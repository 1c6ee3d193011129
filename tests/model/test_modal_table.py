"""A structure's modes read from an FE export (pdsim.model.modal_table): units converted by their column
names, and every table that is not one refused with the file and the row or column named."""

from __future__ import annotations

import math

import pytest

from pdsim.errors import DamagedFile
from pdsim.model import modal_table


def test_a_csv_in_si_and_the_same_modes_in_millimetre_tonne_units(tmp_path):
    si = tmp_path / "modes.csv"
    si.write_text("mode,frequency_hz,damping_ratio,shape_per_sqrt_kg,participation_sqrt_kg\n"
                  "1,14.2,0.01,0.61,1.4\n2,88.9,0.02,-0.61,0.78\n")
    fe = tmp_path / "abaqus.csv"
    fe.write_text(" frequency_rad_s , damping_percent , shape_per_sqrt_t , participation_sqrt_t \n"
                  f"{2 * math.pi * 14.2},1,{0.61 * math.sqrt(1000)},{1.4 / math.sqrt(1000)}\n"
                  f"{2 * math.pi * 88.9},2,{-0.61 * math.sqrt(1000)},{0.78 / math.sqrt(1000)}\n")
    a, b = modal_table.read(si), modal_table.read(fe)
    assert [m.frequency_hz for m in a] == [14.2, 88.9] and [m.shape for m in a] == [0.61, -0.61]
    for x, y in zip(a, b):
        for field in ("frequency_hz", "damping_ratio", "shape", "participation"):
            assert getattr(y, field) == pytest.approx(getattr(x, field), rel=1e-12)


def test_a_toml_table_of_modes(tmp_path):
    path = tmp_path / "modes.toml"
    path.write_text("[[modes]]\nfrequency_hz = 14.2\ndamping_ratio = 0.01\nshape_per_sqrt_kg = 0.61\n"
                    "[[modes]]\nfrequency_hz = 88.9\ndamping_ratio = 0.02\nshape_per_sqrt_kg = -0.61\n"
                    "participation_sqrt_kg = 0.78\n")
    modes = modal_table.read(path)
    assert len(modes) == 2 and modes[0].participation == 0.0 and modes[1].participation == 0.78


@pytest.mark.parametrize("name, text, words", [
    ("a.csv", "frequency,damping_ratio,shape_per_sqrt_kg\n14,0.01,0.6\n", "unknown column 'frequency'"),
    ("a.csv", "frequency_hz,damping_ratio\n14,0.01\n", "no column for shape"),
    ("a.csv", "frequency_hz,frequency_rad_s,damping_ratio,shape_per_sqrt_kg\n14,88,0.01,0.6\n",
     "frequency_hz is given in two columns"),
    ("a.csv", "frequency_hz,damping_ratio,shape_per_sqrt_kg\n14,0.01,zero\n", "mode 1: shape_per_sqrt_kg must be a number"),
    ("a.csv", "frequency_hz,damping_ratio,shape_per_sqrt_kg\n14,0.01,0.6\n30,0.01,\n", "mode 2: shape_per_sqrt_kg is empty"),
    ("a.csv", "frequency_hz,damping_ratio,shape_per_sqrt_kg\n14,1.5,0.6\n", "mode 1: damping_ratio must be < 1"),
    ("a.csv", "frequency_hz,damping_ratio,shape_per_sqrt_kg\n-14,0.01,0.6\n", "mode 1: frequency_hz must be > 0"),
    ("a.csv", "frequency_hz,damping_ratio,shape_per_sqrt_kg\n14,0.01,0\n", "mode 1: shape must not be 0"),
    ("a.csv", "frequency_hz,damping_ratio,shape_per_sqrt_kg\n", "holds no mode"),
    ("a.toml", "modes = 3\n", "[[modes]] tables"),
    ("a.toml", "[[modes]]\nfrequency_hz = '14'\ndamping_ratio = 0.01\nshape_per_sqrt_kg = 0.6\n", "must be a number"),
    ("a.toml", "[[modes]]\nfrequency_hz = 14\n", "mode 1: has no column for damping_ratio"),
    ("a.txt", "", "must be a .csv or .toml file"),
])
def test_what_is_not_a_modal_table_is_refused(tmp_path, name, text, words):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(DamagedFile) as err:
        modal_table.read(path)
    assert words in str(err.value) and "the modal table" in str(err.value)


def test_a_missing_file_is_refused_by_name(tmp_path):
    with pytest.raises(DamagedFile, match="nothing.csv"):
        modal_table.read(tmp_path / "nothing.csv")


def test_a_table_of_more_modes_than_any_structure_needs_or_of_bytes_is_refused(tmp_path):
    big = tmp_path / "big.csv"
    big.write_text("frequency_hz,damping_ratio,shape_per_sqrt_kg\n" + "14,0.01,0.6\n" * (modal_table.MAX_MODES + 1))
    with pytest.raises(DamagedFile, match="more than the 10000"):
        modal_table.read(big)
    binary = tmp_path / "modes.csv"
    binary.write_bytes(bytes(range(256)))
    with pytest.raises(DamagedFile, match="not UTF-8"):
        modal_table.read(binary)
