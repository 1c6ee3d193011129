"""``pdsim design optimize``: a small budget end to end on a tiny damper, resumed with a larger budget
without running a finished design again, and bad design files refused naming the key."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from pdsim.cli.main import main
from tests.paths import ROOT

BASE = """
[base]
confinement = "q1d"
engine = "native"
periods = 4
transient = 1
blocks = 2
samples_per_period = 50
settle_s = 0.002
settle_check = false
"""
"""A tiny damper: a few spheres, a few periods."""

TINY = """description = "tiny"
output = "tiny.opt"
trials = {trials}
seeds = 4
""" + BASE + """
[space]
particles = [5, 15]
{space}
[objective]
name = "{objective}"
frequency_hz = 160
accel_g = 3
"""


def design(tmp_path, trials=3, space="", objective="eta_per_mass_ratio") -> Path:
    path = tmp_path / "design.toml"
    path.write_text(TINY.format(trials=trials, space=space, objective=objective))
    return path


def runs_in(folder: Path) -> set[str]:
    return {p.name for p in folder.glob("trials/designs.out/runs/*") if p.is_dir()}


@pytest.mark.engine
def test_a_small_budget_runs_end_to_end_and_resumes_without_running_a_design_again(tmp_path, capsys):
    path = design(tmp_path, trials=2)
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 0
    out = tmp_path / "tiny.opt"
    first = pd.read_csv(out / "designs.csv")
    assert len(first) == 2 and first["eta_per_mass_ratio"].gt(0).all() and first["eta_per_mass_ratio_err"].gt(0).all()
    assert (out / "tradeoff.png").stat().st_size > 1000
    before = runs_in(out)
    assert len(before) == 8  # two designs, four seeds each (the one pooling rule pools short runs from four on)
    capsys.readouterr()
    path.write_text(path.read_text().replace("trials = 2", "trials = 3"))
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 0
    again = pd.read_csv(out / "designs.csv")
    assert len(again) == 3
    pd.testing.assert_frame_equal(again.iloc[:2], first)  # the first two designs are the ones already run
    assert before <= runs_in(out) and len(runs_in(out)) <= 12  # a design proposed again runs nothing
    assert "best of 3 designs" in capsys.readouterr().err


@pytest.mark.parametrize("changes, key", [
    ({"space": "", "trials": 0}, "trials"),
    ({"objective": "peak"}, "objective.name"),
    ({"space": '"material.colour" = [1, 2]\n'}, "space.material.colour"),
    ({"space": '"material.friction" = [0.4, 0.2]\n'}, "space.material.friction"),
    ({"space": '"material.friction" = {choices = []}\n'}, "space.material.friction"),
])
def test_a_bad_design_file_is_refused_naming_its_key(tmp_path, capsys, changes, key):
    path = design(tmp_path, **changes)
    assert main(["design", "optimize", str(path)]) == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err
    assert not (tmp_path / "tiny.opt").exists()


def test_an_empty_space_is_refused(tmp_path, capsys):
    path = design(tmp_path)
    path.write_text(path.read_text().replace("particles = [5, 15]\n", ""))
    assert main(["design", "optimize", str(path)]) == 2
    assert "space" in capsys.readouterr().err


@pytest.mark.engine
def test_a_killed_optimiser_resumes_and_finishes_its_budget_reusing_the_finished_runs(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    path = design(tmp_path, trials=3)
    out = tmp_path / "tiny.opt"
    argv = [sys.executable, "-m", "pdsim.cli", "-q", "design", "optimize", str(path), "--workers", "1"]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 120
    while len(runs_in(out)) < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGTERM)
    proc.communicate(timeout=60)  # and its pipe closed
    kept = runs_in(out)
    assert len(kept) >= 2 and not (out / "designs.csv").exists()
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    table = pd.read_csv(out / "designs.csv")
    assert len(table) == 3 and table["particles"].nunique() == 3
    assert kept <= runs_in(out)


def test_the_design_guides_design_file_reads():
    from pdsim.design import spec

    root = ROOT
    plan = spec.read(root / "campaigns" / "designs" / "glass_fill_radius.toml")
    assert plan.trials == 8 and set(plan.space) == {"particles", "material.radius_m"}
    assert plan.output == root / "runs" / "optimize" / "glass_fill_radius"


RESPONSE = """description = "tiny response"
output = "tiny.opt"
trials = {trials}
seeds = 4
""" + BASE + """
[base.primary]
mass_kg = 0.05
stiffness_N_m = 50532
damping_N_s_m = 2.0

[space]
particles = [5, 15]

[objective]
name = "peak_reduction_per_mass_ratio"
band_hz = {band}
base_amplitude_m = {level}

[objective.surface]
accel_g = {accels}
frequency_hz = [150, 160, 170]
"""
"""A primary of f_0 = 160 Hz carrying a few spheres, excited so that its response spans about 1-6 g."""


def response_design(tmp_path, trials=2, band="[152, 168]", level="2.7e-6", accels="[0.5, 2, 8]") -> Path:
    path = tmp_path / "response.toml"
    path.write_text(RESPONSE.format(trials=trials, band=band, level=level, accels=accels))
    return path


@pytest.mark.engine
def test_a_response_objective_fits_each_designs_surfaces_and_finds_its_peak(tmp_path, capsys):
    path = response_design(tmp_path)
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 0
    out = tmp_path / "tiny.opt"
    table = pd.read_csv(out / "designs.csv")
    assert len(table) == 2 and table["note"].isna().all()
    # each design's 3 x 3 grid with its seeds, and its surfaces beside its campaign file
    assert len(runs_in(out)) == 2 * 36 and len(list((out / "trials").glob("*.surface.json"))) == 2
    alone = 2.7e-6 / (2 * 0.02)  # the primary alone at resonance: U / (2 zeta), zeta = C / (2 sqrt(K M))
    assert table["alone_peak_z_m"].to_numpy() == pytest.approx(alone, rel=0.01)
    assert (table["peak_z_m"] < table["alone_peak_z_m"]).all() and (table["peak_z_err_m"] > 0).all()
    assert ((table["peak_hz"] > 150) & (table["peak_hz"] < 160)).all()  # the grains' mass lowers the resonance
    ratio = table["mp_kg"] / 0.05
    reduction = 1 - table["peak_z_m"] / table["alone_peak_z_m"]
    assert table["peak_reduction_per_mass_ratio"].to_numpy() == pytest.approx((reduction / ratio).to_numpy())
    assert "best of 2 designs" in capsys.readouterr().err


@pytest.mark.engine
def test_a_design_whose_response_leaves_its_surface_is_left_out_and_spends_the_budget(tmp_path, capsys):
    # the response's peak (about 5 g) lies above a grid that stops at 3 g
    path = response_design(tmp_path, trials=1, accels="[0.5, 1.5, 3]")
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 4
    table = pd.read_csv(tmp_path / "tiny.opt" / "designs.csv")
    assert len(table) == 1 and table["peak_reduction_per_mass_ratio"].isna().all()
    assert "above the surface" in table["note"].iloc[0] and "objective.surface.accel_g" in table["note"].iloc[0]
    assert "no design finished" in capsys.readouterr().err


@pytest.mark.parametrize("changes, key, words", [
    ({"band": "[140, 168]"}, "objective.band_hz", "outside the frequencies"),
    ({"band": "[160, 150]"}, "objective.band_hz", "low < high"),
    ({"level": "1e-4"}, "objective.base_amplitude_m", "outside the surface"),
    ({"level": "1e-9"}, "objective.base_amplitude_m", "below"),
    ({"level": "-1"}, "objective.base_amplitude_m", "positive"),
    ({"accels": "[2]"}, "objective.surface.accel_g", "at least two"),
])
def test_a_response_objective_outside_its_surface_is_refused_before_a_run(tmp_path, capsys, changes, key, words):
    path = response_design(tmp_path, **changes)
    assert main(["design", "optimize", str(path)]) == 2
    err = capsys.readouterr().err
    assert key in err and words in err and "Traceback" not in err
    assert not (tmp_path / "tiny.opt").exists()


def test_an_objectives_keys_are_checked_for_its_kind(tmp_path, capsys):
    path = response_design(tmp_path)
    path.write_text(path.read_text().replace("[objective.surface]\n", "[objective.grid]\n"))
    assert main(["design", "optimize", str(path)]) == 2
    assert "objective.grid" in capsys.readouterr().err
    path = design(tmp_path)
    path.write_text(path.read_text().replace("accel_g = 3\n", "accel_g = 3\nband_hz = [100, 200]\n"))
    assert main(["design", "optimize", str(path)]) == 2
    assert "objective.band_hz" in capsys.readouterr().err


def test_the_design_guides_response_design_file_reads():
    from pdsim.design import spec

    root = ROOT
    plan = spec.read(root / "campaigns" / "designs" / "glass_fill_peak.toml")
    assert plan.objective == "peak_reduction_per_mass_ratio" and plan.envelope.band_hz == (28.0, 36.0)
    assert plan.runs_per_design == 24


@pytest.mark.engine
def test_an_operating_point_searched_with_the_design_labels_each_design_with_what_ran(tmp_path, capsys):
    import json

    path = design(tmp_path, trials=2, objective="negative_mass")
    path.write_text(path.read_text().replace("accel_g = 3", "accel_g = [6, 12]"))
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 0
    out = tmp_path / "tiny.opt"
    table = pd.read_csv(out / "designs.csv")
    assert len(table) == 2 and table["accel_g"].between(6, 12).all() and table["accel_g"].nunique() == 2
    ran = {(c["particles"], c["accel_g"]) for c in
           (json.loads(p.read_text()) for p in out.glob("trials/designs.out/runs/*/config.json"))}
    assert set(zip(table["particles"], table["accel_g"])) == ran
    # the objective is -m/m_p of the seeds pooled, with its error
    assert table["negative_mass_err"].gt(0).all()
    assert "accel_g" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["[12, 6]", "[6]", '["a", 7]', "[0, 7]", "[6, inf]"])
def test_a_searched_operating_point_must_be_a_range(tmp_path, capsys, value):
    path = design(tmp_path, objective="negative_mass")
    path.write_text(path.read_text().replace("accel_g = 3", f"accel_g = {value}"))
    assert main(["design", "optimize", str(path)]) == 2
    assert "objective.accel_g" in capsys.readouterr().err


@pytest.mark.parametrize("kind", ["point", "response"])
def test_a_designs_campaign_file_reads_back_as_the_configurations_it_was_written_from(tmp_path, kind):
    """The campaign of a design holds exactly its configurations, one a seed (and a grid point), so a
    design's runs keep their keys whichever way its file is spelled; it is not written again unchanged."""
    from pdsim.campaign import spec as campaigns
    from pdsim.design import spec, trials

    path = design(tmp_path, space='"material.friction" = {choices = [0.2, 0.4]}') if kind == "point" \
        else response_design(tmp_path)
    plan = spec.read(path)
    params = {"particles": 7, **({"material.friction": 0.4} if kind == "point" else {})}
    written = trials.campaign_file(plan, 3, params)
    _, points = campaigns.load(written)
    grid = [(f, a) for f in plan.envelope.frequency_hz for a in plan.envelope.accel_g] if plan.envelope \
        else [(plan.frequency_hz, plan.accel_g)]
    wanted = [spec.config_of(plan, params, seed).replace(frequency_hz=f, accel_g=a)
              for f, a in grid for seed in range(1, plan.seeds + 1)]
    key = lambda c: (c.frequency_hz, c.accel_g, c.seed)  # noqa: E731
    assert sorted((p.config for p in points), key=key) == sorted(wanted, key=key)
    before = written.stat().st_mtime_ns
    assert trials.campaign_file(plan, 3, params).stat().st_mtime_ns == before


def test_the_toml_writer_leaves_out_what_toml_cannot_hold_and_the_reader_reads_it_back(tmp_path):
    from pdsim import files

    path = tmp_path / "table.toml"
    path.write_text(files.toml_text({"a": 1.5, "b": None, "t": {"x": [1, 2], "y": None, "z": [{"k": "v", "n": None}]}}))
    assert files.read_toml(path) == {"a": 1.5, "t": {"x": [1, 2], "z": [{"k": "v"}]}}
    assert files.toml_value("[1, 2]") == [1, 2] and files.toml_value('"q1d"') == "q1d"
    with pytest.raises(ValueError):
        files.toml_value("q1d")


@pytest.mark.engine
def test_a_response_objective_on_a_structure_of_modes_scores_its_peak_there(tmp_path):
    """objective.modes_file: the designs' surfaces are balanced on the table's modes, not on their primary.
    The table is the primary as one mode (phi = 1/sqrt(M), Gamma = sqrt(M)) and a stiff second mode far
    above the band; the peak alone is then the primary's U / (2 zeta), and the designs' peaks lie below."""
    import math

    m, k, c = 0.05, 50532.0, 2.0
    first = (math.sqrt(k / m) / (2 * math.pi), c / (2 * math.sqrt(k * m)), 1 / math.sqrt(m), math.sqrt(m))
    (tmp_path / "beam.csv").write_text("frequency_hz,damping_ratio,shape_per_sqrt_kg,participation_sqrt_kg\n"
                                       + ",".join(map(repr, first)) + "\n2000.0,0.01,0.5,0.05\n")
    path = response_design(tmp_path)
    path.write_text(path.read_text().replace("base_amplitude_m = 2.7e-6\n",
                                             'base_amplitude_m = 2.7e-6\nmodes_file = "beam.csv"\n'))
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 0
    table = pd.read_csv(tmp_path / "tiny.opt" / "designs.csv")
    assert len(table) == 2 and table["note"].isna().all()
    assert table["alone_peak_z_m"].to_numpy() == pytest.approx(2.7e-6 / (2 * 0.02), rel=0.02)
    assert (table["peak_z_m"] < table["alone_peak_z_m"]).all()


def test_a_response_objectives_modal_table_must_be_one(tmp_path, capsys):
    path = response_design(tmp_path)
    path.write_text(path.read_text().replace("base_amplitude_m = 2.7e-6\n",
                                             'base_amplitude_m = 2.7e-6\nmodes_file = "missing.csv"\n'))
    assert main(["design", "optimize", str(path)]) == 2
    err = capsys.readouterr().err
    assert "missing.csv" in err and "Traceback" not in err
    assert not (tmp_path / "tiny.opt").exists()


def adaptive_design(tmp_path, surface: str = "target_peak_error = 0.05\nbudget = 40\n", trials: int = 2) -> Path:
    path = response_design(tmp_path, trials=trials)
    text = path.read_text().replace("seeds = 4\n", "seeds = 4\nconfirm = 0\n", 1)
    path.write_text(text + surface)
    return path


@pytest.mark.engine
def test_a_response_objective_can_sample_each_designs_surfaces_near_its_peak(tmp_path, capsys):
    import json

    path = adaptive_design(tmp_path)
    assert main(["-q", "design", "optimize", str(path), "--workers", "2"]) == 0
    out = tmp_path / "tiny.opt"
    table = pd.read_csv(out / "designs.csv")
    assert len(table) == 2 and table["note"].isna().all() and (table["peak_z_err_m"] > 0).all()
    # no grid was run: each design's runs are its adaptive fit's, journalled beside its campaign file
    assert not runs_in(out)
    for surface in sorted((out / "trials").glob("*.surface.json")):
        data = json.loads(surface.read_text())
        assert data["adaptive"]["target"]["peak_error"] == 0.05 and data["runs"] <= 40
        journal = surface.with_name(surface.name.replace(".surface.json", ".adaptive")) / "adaptive.json"
        assert journal.exists()
    assert "sampling its surfaces for the peak" in capsys.readouterr().err


@pytest.mark.parametrize("surface, key", [
    ("target_peak_error = 0\n", "objective.surface.target_peak_error"),
    ("target_peak_error = 2\n", "objective.surface.target_peak_error"),
    ("target_peak_error = 0.05\nbudget = 10\n", "objective.surface.budget"),
    ("budget = 40\n", "objective.surface.budget"),
])
def test_bad_adaptive_surfaces_of_a_design_file_are_refused_before_a_run(tmp_path, capsys, surface, key):
    path = adaptive_design(tmp_path, surface)
    assert main(["design", "optimize", str(path)]) == 2
    assert key in capsys.readouterr().err
    assert not (tmp_path / "tiny.opt" / "trials").exists()


def test_a_grid_studys_fingerprint_is_kept_beside_adaptive_surfaces(tmp_path):
    from pdsim.design import spec, storage

    grid = spec.read(response_design(tmp_path))
    sampled = spec.read(adaptive_design(tmp_path))
    assert repr(grid.envelope) == repr(sampled.envelope), "a grid's envelope reads as it did"
    assert storage.fingerprint(grid) != storage.fingerprint(sampled)


def test_a_point_whose_seeds_have_no_pooled_number_is_left_out_saying_why():
    from types import SimpleNamespace

    from pdsim.design import objectives

    table = pd.DataFrame([{"status": "complete", "eta_over_mass_ratio": None, "eta_over_mass_ratio_err": None}])
    campaign = SimpleNamespace(table=lambda pooled: table)
    value, err, mp, details = objectives.of_point("eta_per_mass_ratio", campaign)
    assert value != value and "no pooled number" in details["reason"] and "seeds" in details["reason"]
