"""``pdsim design fit --adaptive``: a tiny damper sampled to a target end to end (native engine, seconds), a
killed fit resumed without running a finished run again, a budget that cannot reach its target said after
the initial design, and bad input refused before any run, naming the option."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pdsim.cli.main import main
from pdsim.design import adaptive, next_points, surrogate

TINY = """description = "tiny adaptive"
output = "tiny.out"

[base]
confinement = "q1d"
engine = "native"
particles = 5
periods = 16
transient = 20
samples_per_period = 50
settle_s = 0.002
settle_check = false
[base.primary]
mass_kg = 1.0
stiffness_N_m = 39500
damping_N_s_m = 20.0

[sweep]
accel_g = [0.5, 8.0]
frequency_hz = [26.0, 38.0]
seeds = 4
"""
"""A tiny damper (5 spheres in a column) on a 1 kg, 31.6 Hz primary damped at 5 %, so that its transient is
over within the 20 periods discarded; four seeds, so that short runs pool (docs/statistics.md)."""

FIT = ["--adaptive", "--base-amplitude", "5e-5", "--from", "27", "--to", "36", "--initial", "6", "--batch", "1",
       "--workers", "2"]


def campaign(tmp_path: Path, text: str = TINY) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(text)
    return path


def runs_in(workdir: Path) -> dict[str, float]:
    """Each finished run's result file and when it was written."""
    return {p.parent.name: p.stat().st_mtime_ns for p in workdir.glob("runs/*/result.json")}


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """The tiny damper fitted to 0.2 %: (its folder, the surface file, what it said, its exit status)."""
    import contextlib
    import io

    folder = tmp_path_factory.mktemp("adaptive")
    path = campaign(folder)
    out = folder / "s.json"
    said = io.StringIO()
    with contextlib.redirect_stderr(said):
        code = main(["-q", "design", "fit", str(path), *FIT, "--target-peak-error", "0.002", "--budget", "48",
                     "--out", str(out)])
    return folder, out, said.getvalue(), code


def initial_runs(fitted, workdir: Path) -> None:
    """The fitted damper's initial design's runs copied into ``workdir`` (its runs folder; no journal): a fit
    there finds them finished by their keys."""
    import shutil

    from pdsim.campaign.api import Campaign

    folder = fitted[0]
    first = json.loads((folder / "s.json").read_text())["adaptive"]["rounds"][0]["points"]
    source = adaptive.campaign_of(Campaign.from_file(folder / "tiny.toml"), folder / "tiny.out" / "adaptive", first)
    for run_dir in source.plan()["run_dir"]:
        shutil.copytree(run_dir, workdir / "runs" / Path(run_dir).name)


@pytest.mark.engine
def test_a_tiny_fit_samples_itself_to_its_target_and_records_how(fitted, capsys):
    tmp_path, out, said, code = fitted
    path = tmp_path / "tiny.toml"
    data = json.loads(out.read_text())
    record = data["adaptive"]
    assert code == 0, said
    assert record["stop"]["reason"] == "target" and "(target)" in said
    rounds = record["rounds"]
    assert len(rounds) >= 2, "the initial design alone should not reach 0.2 %"
    assert rounds[-1]["peak_error"] <= 0.002 < rounds[0]["peak_error"]
    # every round's points are on the record with their seeds, and the runs used are what ran
    assert len(rounds[0]["points"]) == 6 and all(p["seeds"] == [1, 2, 3, 4] for p in rounds[0]["points"])
    assert data["runs"] == sum(len(p["seeds"]) for r in rounds for p in r["points"]) == rounds[-1]["runs"]
    assert data["runs"] == len(runs_in(tmp_path / "tiny.out" / "adaptive")) <= 48
    # the rounds' points are fixed points of the response near its peak, not the plane's corners
    later = [p for r in rounds[1:] for p in r["points"]]
    assert all(29 < p["frequency_hz"] < 34 and 1 < next_points.expected_accel_g(p) < 3 for p in later), later
    # and they are run at the user's base amplitude, so that each lands on the response itself
    assert all(p.get("amplitude_m") == 5e-5 for p in later)
    runs = surrogate.load(out)
    measured = {round(f, 6): a for a, f in zip(runs.accel_g, runs.frequency_hz)}
    for p in later:
        assert measured[round(p["frequency_hz"], 6)] == pytest.approx(p["expected_accel_g"], rel=0.1)
    # the surface file is one the other commands read
    surface = surrogate.load(out)
    assert surface.made["runs"] == data["runs"] and surface.made["adaptive"]["stop"]["reason"] == "target"
    assert out.with_suffix(".png").stat().st_size > 1000
    assert main(["-q", "design", "predict", str(out), "--base-amplitude", "5e-5", "--from", "27", "--to", "36",
                 "--points", "6", "--out", str(tmp_path / "frf")]) == 0
    # asked again, a finished surface is not replaced
    assert main(["-q", "design", "fit", str(path), *FIT, "--target-peak-error", "0.002", "--budget", "48",
                 "--out", str(out)]) != 0
    assert "overwrite" in capsys.readouterr().err


@pytest.mark.engine
def test_a_budget_that_cannot_reach_the_target_is_said_after_the_initial_design(fitted, tmp_path, capsys):
    path = campaign(tmp_path)
    out = tmp_path / "s.json"
    initial_runs(fitted, tmp_path / "tiny.out" / "adaptive")
    code = main(["-q", "design", "fit", str(path), *FIT, "--target-peak-error", "1e-5", "--budget", "28",
                 "--out", str(out)])
    said = capsys.readouterr().err
    assert code == 5, said
    record = json.loads(out.read_text())["adaptive"]
    assert record["stop"]["reason"] == "unreachable" and "raise --budget" in said
    assert len(record["rounds"]) == 1 and record["rounds"][0]["floor"] > 1e-5
    assert len(runs_in(tmp_path / "tiny.out" / "adaptive")) == 24, "no run beyond the initial design"


@pytest.mark.engine
def test_a_killed_fit_resumes_running_only_what_is_missing(fitted, tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    path = campaign(tmp_path)
    out = tmp_path / "s.json"
    work = tmp_path / "work"
    initial_runs(fitted, work)
    argv = [sys.executable, "-m", "pdsim.cli", "-q", "design", "fit", str(path), *FIT, "--target-peak-error",
            "0.002", "--budget", "48", "--out", str(out), "--workdir", str(work)]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    journal = work / adaptive.JOURNAL
    deadline = time.monotonic() + 120
    # killed once the first round's points are chosen, while their runs go
    while time.monotonic() < deadline and proc.poll() is None:
        if journal.exists() and len(json.loads(journal.read_text())["rounds"]) >= 2:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGTERM)
    proc.communicate(timeout=60)
    assert not out.exists(), "a killed fit leaves no surface that looks finished"
    kept = runs_in(work)
    chosen = json.loads(journal.read_text())["rounds"]
    assert len(kept) >= 24 and len(chosen) >= 2
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "resuming" in done.stderr
    after = runs_in(work)
    assert all(after[key] == stamp for key, stamp in kept.items()), "a finished run was run again"
    record = json.loads(out.read_text())["adaptive"]
    # the rounds chosen before the kill are the rounds it finished with
    assert [r["points"] for r in record["rounds"][:len(chosen)]] == [r["points"] for r in chosen]
    assert json.loads(out.read_text())["runs"] == len(after)


@pytest.mark.parametrize("options, named", [
    (["--target-peak-error", "0"], "--target-peak-error"),
    (["--target-peak-error", "1.5"], "--target-peak-error"),
    (["--target-peak-error", "nan"], "--target-peak-error"),
    (["--target-peak-error", "0.01", "--budget", "20"], "--budget"),
    (["--target-peak-error", "0.01", "--from", "20"], "--from/--to"),
    (["--target-peak-error", "0.01", "--to", "40"], "--from/--to"),
    (["--target-peak-error", "0.01", "--initial", "3"], "--initial"),
    (["--target-peak-error", "0.01", "--batch", "0"], "--batch"),
    (["--target-peak-error", "0.01", "--workers", "0"], "--workers"),
    # 0.05 mm given as 0.05 (metres): the structure would move far above the sampled accelerations
    (["--target-peak-error", "0.01", "--base-amplitude", "0.05"], "--base-amplitude"),
    (["--target-peak-error", "0.01", "--base-amplitude", "5e-9"], "--base-amplitude"),
])
def test_bad_input_is_refused_before_any_run_naming_the_option(tmp_path, capsys, options, named):
    path = campaign(tmp_path)
    argv = ["design", "fit", str(path), "--adaptive", "--base-amplitude", "5e-5", "--from", "27", "--to", "36",
            "--initial", "6"]
    # the later of an option given twice wins, as argparse reads it
    assert main([*argv, *options]) == 2
    err = capsys.readouterr().err
    assert named in err and "Traceback" not in err
    assert not (tmp_path / "tiny.out").exists(), "nothing is run or written"


@pytest.mark.parametrize("edit, named", [
    (("seeds = 4", "seeds = 1"), "seeds"),
    (("seeds = 4", "seeds = 4\ndamping_factor = [1, 2]"), "sweeps damping_factor"),
    (("accel_g = [0.5, 8.0]\n", ""), "accel_g"),
])
def test_a_campaign_an_adaptive_fit_cannot_sample_is_refused(tmp_path, capsys, edit, named):
    path = campaign(tmp_path, TINY.replace(*edit).replace("[base]\n", "[base]\naccel_g = 2.0\n"
                                                          if edit[0].startswith("accel_g") else "[base]\n"))
    assert main(["design", "fit", str(path), *FIT, "--target-peak-error", "0.01"]) == 2
    assert named in capsys.readouterr().err
    assert not (tmp_path / "tiny.out").exists()


def test_adaptive_options_without_adaptive_are_refused(tmp_path, capsys):
    path = campaign(tmp_path)
    assert main(["design", "fit", str(path), "--target-peak-error", "0.01"]) == 2
    assert "--target-peak-error" in capsys.readouterr().err and not (tmp_path / "tiny.out").exists()
    assert main(["design", "fit", str(path), "--adaptive", "--from", "27", "--to", "36", "--base-amplitude",
                 "5e-5"]) == 2
    assert "--target-peak-error" in capsys.readouterr().err


def test_a_journal_of_another_fit_is_refused(tmp_path, capsys):
    path = campaign(tmp_path)
    work = tmp_path / "work"
    work.mkdir()
    (work / adaptive.JOURNAL).write_text(json.dumps({"format": adaptive.FORMAT, "fingerprint": "0" * 16,
                                                      "rounds": []}))
    assert main(["design", "fit", str(path), *FIT, "--target-peak-error", "0.01", "--workdir", str(work)]) == 2
    assert "another fit" in capsys.readouterr().err
    (work / adaptive.JOURNAL).write_text("{not json")
    assert main(["design", "fit", str(path), *FIT, "--target-peak-error", "0.01", "--workdir", str(work)]) == 2
    assert "damaged" in capsys.readouterr().err


def test_the_initial_design_spans_the_region_from_its_corners():
    region = adaptive.Region((0.5, 8.0), (27.0, 36.0), (1, 2))
    points = adaptive.initial_design(region, 8)
    assert points[:4] == [(0.5, 27.0), (8.0, 27.0), (0.5, 36.0), (8.0, 36.0)]
    inside = np.array(points[4:])
    assert len(inside) == 4 and (inside[:, 0] > 0.5).all() and (inside[:, 0] < 8).all()
    assert points == adaptive.initial_design(region, 8), "the same design every time"


@pytest.mark.engine
def test_a_fit_resumed_with_a_lower_budget_stops_where_that_budget_would_have(fitted, tmp_path, capsys):
    import shutil

    path = campaign(tmp_path)
    out = tmp_path / "s.json"
    work = tmp_path / "work"
    shutil.copytree(fitted[0] / "tiny.out" / "adaptive", work)
    before = runs_in(work)
    assert len(json.loads((work / adaptive.JOURNAL).read_text())["rounds"]) >= 2
    code = main(["-q", "design", "fit", str(path), *FIT, "--target-peak-error", "0.002", "--budget", "24",
                 "--out", str(out), "--workdir", str(work)])
    said = capsys.readouterr().err
    assert code == 5, said
    assert "pass the budget of 24 runs: left out" in said
    data = json.loads(out.read_text())
    assert data["runs"] == 24 and len(data["adaptive"]["rounds"]) == 1
    assert data["adaptive"]["stop"]["reason"] == "budget"
    assert runs_in(work) == before, "no run is run again, and none is deleted"


def test_within_budget_keeps_the_rounds_the_budget_pays_for():
    journal = {"rounds": [{"round": k, "points": [{"seeds": [1, 2, 3, 4]}] * (6 if k == 0 else 1)}
                          for k in range(4)], "stop": {"reason": "target"}}
    assert adaptive.within_budget(dict(journal), 40) == []
    trimmed = dict(journal)
    dropped = adaptive.within_budget(trimmed, 29)
    assert [r["round"] for r in dropped] == [2, 3] and len(trimmed["rounds"]) == 2 and "stop" not in trimmed
    trimmed = dict(journal)
    assert [r["round"] for r in adaptive.within_budget(trimmed, 24)] == [1, 2, 3]
