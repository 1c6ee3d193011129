"""The command line's view of the schema: every field settable by --set or --config, errors by name."""

from __future__ import annotations

import argparse
import json

import pytest

from pdsim.cli import main as cli
from pdsim.model import schema
from pdsim.model.config import RunConfig
from pdsim.errors import ConfigError
from pdsim.cli.options import add_config_arguments, config_from_args, literal
from tests.paths import DATA

REQUIRED = ["--confinement", "q1d", "--frequency", "160", "--accel", "3"]


def parse(argv, defaults=None) -> RunConfig:
    parser = argparse.ArgumentParser()
    add_config_arguments(parser, defaults)
    return config_from_args(parser.parse_args(argv))


def test_flags_give_the_same_config_as_the_api():
    config = parse(REQUIRED + ["--periods", "7", "--dt", "paper", "--box", "0.01", "0.02", "--limit-force",
                               "--engine", "native", "--seed", "3"])
    assert config == RunConfig(confinement="q1d", frequency_hz=160.0, accel_g=3.0, periods=7, dt="paper",
                               box_m=(0.01, 0.02), limit_force=True, engine="native", seed=3)


# a value for every settable field, each different from its default, all compatible with one another
VALUES = {
    "confinement": "3d", "frequency_hz": 80.0, "accel_g": 2.5, "periods": 12, "transient": 3, "particles": 40,
    "drive": "kinematic", "dt": 2e-7, "samples_per_period": 64, "settle_s": 0.05, "settle_max_s": 0.5, "settle_check": False, "settle_drag_s": 0.01,
    "blocks": 4, "drop_height_m": 0.001, "seed": 9, "box_m": (0.03, 0.04), "limit_force": True,
    "damping_factor": 2.0, "engine": "native", "target_error": 0.01, "max_periods": 40,
    "material.youngs_modulus_pa": 1e11, "material.poisson_ratio": 0.3, "material.density_kg_m3": 7800.0,
    "material.friction": 0.2, "material.gamma_n": 1000.0, "material.gamma_s": 2000.0, "material.radius_m": 0.002,
    "primary.mass_kg": 3.0, "primary.stiffness_N_m": 20000.0, "primary.damping_N_s_m": 5.0,
    "primary.gravity_m_s2": 9.81, "enclosure.lid_gap_m": 0.012, "drive_axis": "x",
}
# the fields that exclude one of VALUES (a cylinder has no box_m, a lid a height or a gap), set instead of it
OTHERS = {"box_m": ("enclosure.shape", "cylinder"), "enclosure.lid_gap_m": ("enclosure.lid_height_m", 0.05)}
OTHER_VALUES = {**{k: v for k, v in VALUES.items() if k not in OTHERS}, **dict(OTHERS.values()),
                "enclosure.radius_m": 0.02, "enclosure.cylinder_facets": 200}
HEX = DATA.parent.parent / "campaigns" / "cavities" / "hexagonal_prism_mm.stl"
# a mesh cavity filled by deposition with a size law; and the box's triangles, sizes, a mixture, positions
MESH_VALUES = {**{k: v for k, v in VALUES.items() if k not in ("box_m", "enclosure.lid_gap_m")},
               "enclosure.shape": "mesh", "enclosure.mesh_file": str(HEX), "enclosure.mesh_scale": 0.001,
               "enclosure.mesh_up": "y",
               "grains.law": "lognormal", "grains.median_radius_m": 0.0018, "grains.sigma": 0.1,
               "grains.min_radius_m": 0.0015, "grains.max_radius_m": 0.002, "grains.classes": 2,
               "grains.packing": "deposition"}
GRAIN_VALUES = {**{k: v for k, v in VALUES.items() if k != "enclosure.lid_gap_m"},
                "enclosure.native_mesh_walls": True, "grains.sizes": ((0.002, 0.5), (0.0015, 0.5)),
                "grains.mixture": ({"fraction": 1.0, "density_kg_m3": 2500.0},), "grains.packing": "file",
                "grains.positions_file": str(DATA / "positions_40.txt"),
                # a force-driven structure of two modes, coupled (the kinematic drive has neither)
                "drive": "coupled", "primary.excitation": "force", "primary.force_amplitude_N": 2.0,
                "primary.modes": ({"frequency_hz": 70.0, "damping_ratio": 0.02, "shape": 0.6, "participation": 0.5},
                                  {"frequency_hz": 300.0, "damping_ratio": 0.01, "shape": -0.3,
                                   "participation": 0.4})}
GRAIN_VALUES.pop("accel_g")
ALL_SETS = [VALUES, OTHER_VALUES, MESH_VALUES, GRAIN_VALUES]


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(map(_toml, value)) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}"
    return repr(value)


def _same(stored, given) -> bool:
    """A stored value is the given one (lists for tuples; a table holds at least the given fields)."""
    if isinstance(given, (tuple, list)):
        return isinstance(stored, list) and len(stored) == len(given) and all(map(_same, stored, given))
    if isinstance(given, dict):
        return all(_same(stored[k], v) for k, v in given.items())
    return stored == given


@pytest.mark.parametrize("values", ALL_SETS, ids=["box", "cylinder", "mesh", "grains"])
def test_every_field_is_settable_with_set(values):
    assert set().union(*ALL_SETS) == set(schema.leaf_fields(RunConfig)) - {"amplitude_m"}
    argv = [arg for name, value in values.items() for arg in ("--set", f"{name}={_toml(value)}")]
    config = schema.flatten(parse(argv).to_dict())
    for name, value in values.items():
        assert _same(config[name], value), name


def test_every_field_is_settable_from_a_config_file_and_flags_override_it(tmp_path):
    lines, tables = [], {}
    for name, value in VALUES.items():
        head, _, sub = name.partition(".")
        if sub:
            tables.setdefault(head, []).append(f"{sub} = {_toml(value)}")
        else:
            lines.append(f"{name} = {_toml(value)}")
    text = "\n".join(lines) + "\n" + "".join(f"[{t}]\n" + "\n".join(rows) + "\n" for t, rows in tables.items())
    path = tmp_path / "damper.toml"
    path.write_text(text)
    config = parse(["--config", str(path)])
    flat = schema.flatten(config.to_dict())
    assert all(flat[n] == (list(v) if isinstance(v, tuple) else v) for n, v in VALUES.items())
    over = parse(["--config", str(path), "--periods", "20", "--set", "primary.mass_kg=4"])
    assert over.periods == 20 and over.primary.mass_kg == 4.0 and over.material.radius_m == 0.002


def test_the_config_file_reads_like_a_campaign_base(tmp_path):
    from pdsim.campaign import spec

    (tmp_path / "c.toml").write_text('[base]\nconfinement = "q1d"\nfrequency_hz = 160\naccel_g = 3\n'
                                     '[base.material]\nradius_m = 0.002\n')
    (tmp_path / "run.toml").write_text('confinement = "q1d"\nfrequency_hz = 160\naccel_g = 3\n'
                                       '[material]\nradius_m = 0.002\n')
    _, (point,) = spec.load(tmp_path / "c.toml")
    assert parse(["--config", str(tmp_path / "run.toml")]) == point.config


def test_a_campaign_file_as_config_gives_its_base(tmp_path):
    from pdsim.campaign import spec

    (tmp_path / "c.toml").write_text('output = "x"\n[base]\nconfinement = "3d"\nfrequency_hz = 100\n'
                                     '[base.material]\nradius_m = 0.0025\n[sweep]\naccel_g = [2, 4]\n')
    _, points = spec.load(tmp_path / "c.toml")
    assert parse(["--config", str(tmp_path / "c.toml"), "--accel", "4"]) == points[1].config


@pytest.mark.parametrize(
    "argv, parameter, words",
    [
        (REQUIRED + ["--set", "primary.mass_kg=-1"], "--set primary.mass_kg", "> 0"),
        (REQUIRED + ["--set", "material.poisson_ratio=0.7"], "--set material.poisson_ratio", "< 0.5"),
        (REQUIRED + ["--set", "material.friction=-0.1"], "--set material.friction", ">= 0"),
        (REQUIRED + ["--set", "material.radius_m=nan"], "--set material.radius_m", "finite"),
        (REQUIRED + ["--set", "material.colour=red"], "--set material.colour", "unknown material field"),
        (REQUIRED + ["--set", "colour=red"], "--set colour", "unknown parameter"),
        (REQUIRED + ["--set", "material=3"], "--set material", "is a table"),
        (REQUIRED + ["--set", "periods"], "--set", "NAME=VALUE"),
        (REQUIRED + ["--set", "periods=3", "--periods", "4"], "--periods", "given twice"),
        (REQUIRED + ["--frequency", "fast"], "--frequency", "must be a number"),
        (["--frequency", "160", "--accel", "3"], "--confinement", "is required"),
        (REQUIRED + ["--amplitude", "0.001"], "--accel/--amplitude", "exactly one"),
        (REQUIRED + ["--periods", "4", "--blocks", "9"], "--blocks", "at least as many periods"),
        (REQUIRED + ["--set", "dt=1e-3"], "--set dt", "contact time"),
    ],
)
def test_bad_values_are_refused_by_the_name_the_user_wrote(argv, parameter, words):
    with pytest.raises(ConfigError) as err:
        parse(argv)
    assert err.value.parameter == parameter
    assert words in err.value.reason


def test_a_config_file_error_names_the_file_and_the_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('confinement = "q1d"\nfrequency_hz = 160\naccel_g = 3\n[primary]\nmass_kg = 0\n')
    with pytest.raises(ConfigError) as err:
        parse(["--config", str(path)])
    assert err.value.parameter == f"{path}: primary.mass_kg"
    with pytest.raises(ConfigError, match="cannot read"):
        parse(["--config", str(tmp_path / "missing.toml")])
    (tmp_path / "broken.toml").write_text("[primary\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        parse(["--config", str(tmp_path / "broken.toml")])


def test_values_are_toml_literals_or_words():
    assert literal("3") == 3 and literal("2.5e-3") == 2.5e-3 and literal("true") is True
    assert literal("[0.02, 0.03]") == [0.02, 0.03] and literal('"3"') == "3"
    assert literal("paper") == "paper" and literal("3d") == "3d"


def test_command_defaults_sit_below_the_config_file(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("frequency_hz = 8\n")
    config = parse(["--config", str(path)], defaults={"confinement": "1d", "frequency_hz": 160.0, "accel_g": 3.4})
    assert (config.confinement, config.frequency_hz, config.accel_g) == ("1d", 8.0, 3.4)


def test_pdsim_run_with_set_exits_2_naming_the_field(tmp_path, capsys):
    workdir = tmp_path / "never"
    code = cli.main(["run", *REQUIRED, "--set", "primary.mass_kg=-1", "--workdir", str(workdir)])
    assert code == cli.EXIT_BAD_INPUT
    assert "invalid --set primary.mass_kg: must be > 0, got -1" in capsys.readouterr().err
    assert not workdir.exists()


@pytest.mark.engine
def test_pdsim_run_sets_nested_fields_and_the_damping_factor(tmp_path, capsys):
    code = cli.main(["-q", "run", *REQUIRED, "--periods", "2", "--transient", "0", "--samples-per-period", "50",
                     "--settle", "0.002", "--set", "settle_check=false", "--engine", "native", "--set", "damping_factor=1",
                     "--set", "primary.mass_kg=3", "--set", "material.radius_m=0.0025",
                     "--workdir", str(tmp_path), "--json"])
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    stored = json.loads((tmp_path / "config.json").read_text())
    assert stored["damping_factor"] == 1.0 and stored["primary"]["mass_kg"] == 3.0
    assert stored["material"]["radius_m"] == 0.0025
    assert result["mp_kg"] == pytest.approx(15 * 8030 * 4 / 3 * 3.141592653589793 * 0.0025**3)


@pytest.mark.engine
def test_verbose_says_what_is_launched_and_quiet_says_nothing(tmp_path, capsys):
    args = ["run", *REQUIRED, "--periods", "2", "--transient", "0", "--samples-per-period", "50",
            "--settle", "0.002", "--set", "settle_check=false", "--engine", "native"]
    assert cli.main(["-v", *args, "--workdir", str(tmp_path / "v")]) == 0
    assert "native: " in capsys.readouterr().err
    assert cli.main(["-q", *args, "--workdir", str(tmp_path / "q")]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.engine
def test_pdsim_run_with_seeds_runs_replicas_and_pools_them(tmp_path, capsys):
    code = cli.main(["-q", "run", *REQUIRED, "--periods", "20", "--transient", "2", "--samples-per-period", "50",
                     "--settle", "0.002", "--set", "settle_check=false", "--engine", "native", "--seeds", "3", "--seed", "7",
                     "--workdir", str(tmp_path), "--json"])
    assert code == 0
    captured = capsys.readouterr()
    record = json.loads(captured.out)  # with --json, stdout is the record and nothing else
    assert [r["workdir"] for r in record["runs"]] == [str((tmp_path / f"seed{s}").resolve()) for s in (7, 8, 9)]
    # the one pooling rule (pdsim.analysis.pooling) decides which seeds count: the mean is theirs
    from pdsim.analysis.pooling import pooled_runs

    used = pooled_runs(record["runs"])
    assert record["pooled"]["pooled_seeds"] == len(used)
    if used:
        assert record["pooled"]["m_over_mp"]["mean"] == pytest.approx(sum(r["m_over_mp"] for r in used) / len(used))
    else:
        assert "no seed pooled" in captured.err
    assert f"3 seeds (3 valid, {len(used)} pooled)" in captured.err
    assert cli.main(["-q", "run", *REQUIRED, "--seeds", "0", "--workdir", str(tmp_path / "x")]) == 2
