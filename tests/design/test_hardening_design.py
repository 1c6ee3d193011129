"""The design path against a careless or hostile user: an operating point put among a design's fields,
two optimisers on one study, a study file that is a link or damaged, outputs written into folders
pdsim did not write, and numbers that are not finite."""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from campaign_util import cli
from test_optimize import BASE
from pdsim.cli.main import main
from tests.paths import ROOT

DESIGN = """description = "tiny"
output = "tiny.opt"
trials = 1
seeds = 4
""" + BASE + """{base}
[space]
particles = [5, 15]
{space}
[objective]
name = "eta_per_mass_ratio"
frequency_hz = 160
accel_g = 3
"""
"""test_optimize's tiny damper, one design, with lines to add to its base and its space."""


def design(tmp_path: Path, space: str = "", base: str = "") -> Path:
    path = tmp_path / "design.toml"
    path.write_text(DESIGN.format(space=space, base=base))
    return path


@pytest.mark.parametrize("line, key", [
    ("frequency_hz = [100, 200]", "space.frequency_hz"),
    ("accel_g = [1, 8]", "space.accel_g"),
    ("seed = [1, 9]", "space.seed"),
    ("amplitude_m = [1e-5, 1e-4]", "space.amplitude_m"),
    ("frequency_hz = {choices = [142, 160]}", "space.frequency_hz"),
])
def test_an_operating_point_among_the_designs_fields_is_refused_naming_it(tmp_path, capsys, line, key):
    assert main(["design", "optimize", str(design(tmp_path, space=line))]) == 2
    err = capsys.readouterr().err
    assert key in err and "objective" in err or "seeds" in err
    assert "Traceback" not in err and not (tmp_path / "tiny.opt").exists()


@pytest.mark.parametrize("line, key", [("frequency_hz = 142", "base.frequency_hz"), ("seed = 3", "base.seed")])
def test_an_operating_point_in_the_base_is_refused_too(tmp_path, capsys, line, key):
    assert main(["design", "optimize", str(design(tmp_path, base=line))]) == 2
    assert key in capsys.readouterr().err


@pytest.mark.parametrize("space, key", [('"material.friction" = {choices = ["0.2", "0.4"]}', "material.friction"),
                                        ("particles = [5.0, 15.0]", "particles")])
def test_a_value_the_field_cannot_take_is_refused_before_a_run(tmp_path, capsys, space, key):
    # a range of floats for a count is refused here, not at the first proposal of 8.7 spheres
    path = design(tmp_path)
    path.write_text(path.read_text().replace("particles = [5, 15]", space))
    assert main(["design", "optimize", str(path)]) == 2
    assert f"base/space: {key}" in capsys.readouterr().err and not (tmp_path / "tiny.opt").exists()


@pytest.mark.parametrize("space", ["particles = [5, inf]", "particles = [nan, 15]", "particles = [true, 15]",
                                   '"material.friction" = {choices = [[0.2], 0.4]}',
                                   '"material.friction" = {choices = [nan]}'])
def test_a_space_of_no_finite_numbers_is_refused(tmp_path, capsys, space):
    path = design(tmp_path)
    path.write_text(path.read_text().replace("particles = [5, 15]", space))
    assert main(["design", "optimize", str(path)]) == 2
    err = capsys.readouterr().err
    assert "space." in err and "Traceback" not in err


HOLD = """import sys, time
from pathlib import Path
from pdsim.rundir.layout import claim_output
with claim_output(Path(sys.argv[1]), "output", (), False, ("study.db",)):
    print("held", flush=True)
    time.sleep(60)
"""


@pytest.mark.engine
def test_a_second_optimiser_on_the_same_output_is_refused_and_the_study_is_untouched(tmp_path):
    path = design(tmp_path)
    out = tmp_path / "tiny.opt"
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        second = cli("design", "optimize", str(path), cwd=tmp_path, timeout=120)
        assert second.returncode == 2, second.stderr
        assert "being written by another pdsim process" in second.stderr and "Traceback" not in second.stderr
        assert not (out / "study.db").exists()
    finally:
        holder.kill()
        holder.communicate()  # and its pipe closed
    # the holder gone (even killed), the lock is free
    again = cli("-q", "design", "optimize", str(path), "--workers", "1", cwd=tmp_path, timeout=300)
    assert again.returncode == 0, again.stderr


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """A finished one-design study."""
    where = tmp_path_factory.mktemp("study")
    path = design(where)
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 0
    return where


@pytest.mark.engine
def test_every_label_of_a_reported_design_is_the_value_its_runs_ran(study):
    import json

    import pandas as pd

    table = pd.read_csv(study / "tiny.opt" / "designs.csv")
    ran = {json.loads(p.read_text())["particles"]
           for p in (study / "tiny.opt" / "trials" / "designs.out" / "runs").glob("*/config.json")}
    assert set(table["particles"]) == ran and len(ran) == 1


def _copy(study: Path, tmp_path: Path) -> Path:
    import shutil

    shutil.copytree(study, tmp_path / "s")
    return tmp_path / "s"


def test_a_study_file_that_is_a_symbolic_link_is_not_followed(tmp_path, capsys):
    path = design(tmp_path)
    out = tmp_path / "tiny.opt"
    out.mkdir()
    target = tmp_path / "precious.txt"
    target.write_text("mine\n")
    (out / "study.db").symlink_to(target)
    assert main(["design", "optimize", str(path)]) == 2
    err = capsys.readouterr().err
    assert "study.db" in err and "symbolic link" in err
    assert target.read_text() == "mine\n"


def _not_optuna(db: Path) -> None:
    db.unlink()
    with sqlite3.connect(db) as con:
        con.execute("create table mine (x integer)")


DAMAGES = {
    "garbage": lambda db: db.write_bytes(b"not a database at all\n" * 40),
    "truncated": lambda db: db.write_bytes(db.read_bytes()[:3000]),
    "another sqlite database": _not_optuna,
    "a directory": lambda db: (db.unlink(), db.mkdir()),
    "a FIFO": lambda db: (db.unlink(), os.mkfifo(db)),
}


@pytest.mark.engine
@pytest.mark.parametrize("name", sorted(DAMAGES))
def test_a_damaged_study_is_named_and_nothing_runs(study, tmp_path, name):
    where = _copy(study, tmp_path)
    DAMAGES[name](where / "tiny.opt" / "study.db")
    before = sorted(p.name for p in (where / "tiny.opt").rglob("*"))
    done = cli("design", "optimize", str(where / "design.toml"), cwd=where, timeout=60)
    assert done.returncode == 2, done.stdout + done.stderr
    assert "optimiser's study" in done.stderr and "study.db" in done.stderr and "Traceback" not in done.stderr
    assert sorted(p.name for p in (where / "tiny.opt").rglob("*")) == before


@pytest.mark.engine
def test_a_study_of_another_design_is_refused(study, tmp_path, capsys):
    where = _copy(study, tmp_path)
    path = where / "design.toml"
    path.write_text(path.read_text().replace("particles = [5, 15]", "particles = [5, 20]"))
    assert main(["design", "optimize", str(path)]) == 2
    assert "another design" in capsys.readouterr().err


def test_an_optimiser_does_not_write_into_a_folder_of_someone_elses_files(tmp_path, capsys):
    path = design(tmp_path)
    (tmp_path / "tiny.opt").mkdir()
    (tmp_path / "tiny.opt" / "designs.csv").write_text("my own table\n")
    (tmp_path / "tiny.opt" / "notes.txt").write_text("mine\n")
    assert main(["design", "optimize", str(path)]) == 2
    assert "designs.csv" in capsys.readouterr().err
    assert (tmp_path / "tiny.opt" / "designs.csv").read_text() == "my own table\n"
    assert sorted(p.name for p in (tmp_path / "tiny.opt").iterdir()) == ["designs.csv", "notes.txt"]


# -- predictions, checks and surfaces ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def surface(tmp_path_factory) -> Path:
    from test_design import damper, table

    from pdsim.design import surrogate

    fitted = surrogate.fit(table(lambda a, f: 0.3, lambda a, f: 0.4), damper())
    return fitted.save(tmp_path_factory.mktemp("surface") / "s.json")


PREDICT = ["--base-amplitude", "1e-4", "--from", "26", "--to", "40", "--points", "4"]


@pytest.mark.slow
def test_a_users_frf_csv_survives_a_prediction_into_its_folder(surface, tmp_path, capsys):
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "frf.csv").write_text("my measurements\n")
    assert main(["design", "predict", str(surface), *PREDICT, "--out", str(folder)]) == 2
    assert "frf.csv" in capsys.readouterr().err
    assert (folder / "frf.csv").read_text() == "my measurements\n" and not (folder / "frf.png").exists()
    assert main(["-q", "design", "predict", str(surface), *PREDICT, "--out", str(folder), "--overwrite"]) == 0
    assert (folder / "frf.csv").read_text().startswith("frequency_hz")


@pytest.mark.slow
def test_a_prediction_is_not_replaced_unless_asked(surface, tmp_path, capsys):
    out = tmp_path / "frf"
    assert main(["-q", "design", "predict", str(surface), *PREDICT, "--out", str(out)]) == 0
    assert (out / ".pdsim-run").exists()
    first = (out / "frf.csv").read_text()
    assert main(["design", "predict", str(surface), *PREDICT, "--from", "27", "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err and (out / "frf.csv").read_text() == first


@pytest.mark.slow
def test_a_prediction_among_someone_elses_files_leaves_them_alone(surface, tmp_path):
    (tmp_path / "thesis.tex").write_text("mine\n")
    assert main(["-q", "design", "predict", str(surface), *PREDICT, "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frf.csv", "frf.png", "thesis.tex"]
    assert (tmp_path / "thesis.tex").read_text() == "mine\n"


@pytest.mark.parametrize("argv, option", [
    (["--base-amplitude", "inf", "--from", "26", "--to", "40"], "--base-amplitude"),
    (["--base-amplitude", "nan", "--from", "26", "--to", "40"], "--base-amplitude"),
    (["--force=-inf", "--from", "26", "--to", "40"], "--force"),
    (["--base-amplitude", "1e-4", "--from", "26", "--to", "inf"], "--to"),
    (["--base-amplitude", "1e-4", "--from", "26", "--to", "40", "--points", "1000000000"], "--points"),
    (["--base-amplitude", "1e-4", "--from", "26", "--to", "40", "--stiffness", "inf"], "--stiffness"),
    (["--base-amplitude", "1e-4", "--from", "26", "--to", "40", "--damping", "nan"], "--damping"),
])
def test_a_prediction_takes_only_finite_numbers(surface, tmp_path, capsys, argv, option):
    assert main(["design", "predict", str(surface), *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert option in err and "Traceback" not in err and not (tmp_path / "o").exists()


def test_a_surface_file_is_not_replaced_unless_asked(tmp_path):
    from pdsim.design import surrogate
    from pdsim.rundir.layout import WorkdirRefused
    from test_design import damper, table

    fitted = surrogate.fit(table(lambda a, f: 0.3, lambda a, f: 0.4), damper())
    path = tmp_path / "s.json"
    path.write_text("mine\n")
    with pytest.raises(WorkdirRefused, match="--overwrite"):
        fitted.save(path, overwrite=False)
    assert path.read_text() == "mine\n"
    link = tmp_path / "link.json"
    link.symlink_to(tmp_path / "elsewhere.json")
    with pytest.raises(WorkdirRefused):
        fitted.save(link, overwrite=False)
    assert not (tmp_path / "elsewhere.json").exists()


def test_the_fit_command_refuses_an_existing_surface_before_fitting(tmp_path, capsys):
    campaign = tmp_path / "c.toml"
    campaign.write_text('description = "x"\noutput = "out"\n[base]\nengine = "native"\nconfinement = "q1d"\n'
                        'periods = 4\n[sweep]\naccel_g = [1, 2]\nfrequency_hz = [100, 200]\n')
    (tmp_path / "s.json").write_text("mine\n")
    assert main(["design", "fit", str(campaign), "--out", str(tmp_path / "s.json")]) == 2
    assert "--overwrite" in capsys.readouterr().err and (tmp_path / "s.json").read_text() == "mine\n"


@pytest.mark.slow
def test_a_users_report_html_is_not_replaced_and_a_second_report_into_the_same_folder_waits_its_turn(tmp_path):
    root = ROOT
    (tmp_path / "report.html").write_text("mine\n")
    started = time.monotonic()
    mine = cli("report", "--from", str(root / "docs" / "results" / "bundle"), "--out", str(tmp_path), timeout=60)
    assert mine.returncode == 2 and "report.html" in mine.stderr and time.monotonic() - started < 10
    assert (tmp_path / "report.html").read_text() == "mine\n"
    out = tmp_path / "r"
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        second = cli("report", "--from", str(root / "docs" / "results" / "bundle"), "--out", str(out), timeout=60)
        assert second.returncode == 2 and "being written by another pdsim process" in second.stderr
    finally:
        holder.kill()
        holder.communicate()  # and its pipe closed
