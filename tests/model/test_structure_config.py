"""A damper on a real structure, refused where it cannot be: each field named, before anything runs."""

from __future__ import annotations

import pytest

from pdsim.cli.main import main
from pdsim.errors import ConfigError
from pdsim.model.config import RunConfig

BASE = dict(confinement="3d", frequency_hz=20.0)
MODE = {"frequency_hz": 20.0, "damping_ratio": 0.01, "shape": 0.5, "participation": 1.0}


@pytest.mark.parametrize("given, field, words", [
    ({"accel_g": 2.0, "drive_axis": "w"}, "drive_axis", "choose one of x, y, z"),
    ({"accel_g": 2.0, "primary": {"modes": [{**MODE, "frequency_hz": 0.0}]}}, "primary.modes.frequency_hz", "> 0"),
    ({"accel_g": 2.0, "primary": {"modes": [{**MODE, "frequency_hz": -3.0}]}}, "primary.modes.frequency_hz", "> 0"),
    ({"accel_g": 2.0, "primary": {"modes": [{**MODE, "damping_ratio": 1.0}]}}, "primary.modes.damping_ratio", "< 1"),
    ({"accel_g": 2.0, "primary": {"modes": [{**MODE, "damping_ratio": -0.1}]}}, "primary.modes.damping_ratio", ">= 0"),
    ({"accel_g": 2.0, "primary": {"modes": [{**MODE, "shape": 0.0}]}}, "primary.modes.shape", "must not be 0"),
    ({"accel_g": 2.0, "primary": {"force_amplitude_N": 3.0}}, "primary.force_amplitude_N", "through its base"),
    ({"amplitude_m": 1e-4, "primary": {"excitation": "force"}}, "amplitude_m", "driven by a force"),
    ({"accel_g": 2.0, "primary": {"excitation": "force", "force_amplitude_N": 3.0}},
     "accel_g/primary.force_amplitude_N", "exactly one"),
    ({"accel_g": 2.0, "primary": {"excitation": "push"}}, "primary.excitation", "choose one of base, force"),
    ({"accel_g": 2.0, "drive": "kinematic", "primary": {"excitation": "force"}}, "primary.excitation", "kinematic"),
    ({"accel_g": 2.0, "drive": "kinematic", "primary": {"modes": [MODE]}}, "primary.modes", "kinematic"),
    ({"accel_g": 2.0, "confinement": "1d", "drive_axis": "x"}, "drive_axis", "strict 1D"),
    ({"accel_g": 2.0, "primary": {"modes_file": "no-such-table.csv"}}, "primary.modes_file", "no-such-table.csv"),
    ({"accel_g": 2.0, "primary": {"modes_file": "t.csv", "modes": [MODE]}}, "primary.modes_file", "give one"),
])
def test_a_structure_that_cannot_be_is_refused_naming_its_field(given, field, words):
    with pytest.raises(ConfigError) as err:
        RunConfig(**{**BASE, **given})
    assert err.value.parameter == field and words in err.value.reason


def test_the_command_line_refuses_a_drive_axis_before_anything_runs(tmp_path, capsys):
    code = main(["run", "--confinement", "3d", "--frequency", "20", "--accel", "2", "--engine", "native",
                 "--set", "drive_axis=sideways", "--workdir", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert code == 2 and "drive_axis" in err and "Traceback" not in err
    assert not (tmp_path / "run").exists()


def test_a_structure_keeps_the_keys_of_runs_without_one():
    """The new fields at their defaults add nothing to a run's configuration (and so to its key)."""
    data = RunConfig(**BASE, accel_g=2.0).to_dict()
    assert "drive_axis" not in data
    assert set(data["primary"]) == {"mass_kg", "stiffness_N_m", "damping_N_s_m", "gravity_m_s2"}
