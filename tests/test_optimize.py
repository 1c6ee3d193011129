"""``pdsim design optimize``: a small budget end to end on a tiny damper, resumed with a larger budget
without running a finished design again, and bad design files refused naming the key."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from pdsim.cli.main import main

TINY = """description = "tiny"
output = "tiny.opt"
trials = {trials}
seeds = 2

[base]
confinement = "q1d"
engine = "native"
periods = 4
transient = 1
blocks = 2
samples_per_period = 50
settle_s = 0.002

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


def test_a_small_budget_runs_end_to_end_and_resumes_without_running_a_design_again(tmp_path, capsys):
    path = design(tmp_path, trials=2)
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 0
    out = tmp_path / "tiny.opt"
    first = pd.read_csv(out / "designs.csv")
    assert len(first) == 2 and first["eta_per_mass_ratio"].gt(0).all() and first["eta_per_mass_ratio_err"].gt(0).all()
    assert (out / "tradeoff.png").stat().st_size > 1000
    before = runs_in(out)
    assert len(before) == 4  # two designs, two seeds each
    capsys.readouterr()
    path.write_text(path.read_text().replace("trials = 2", "trials = 3"))
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 0
    again = pd.read_csv(out / "designs.csv")
    assert len(again) == 3
    pd.testing.assert_frame_equal(again.iloc[:2], first)  # the first two designs are the ones already run
    assert before <= runs_in(out) and len(runs_in(out)) <= 6  # a design proposed again runs nothing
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
    proc.wait(timeout=60)
    kept = runs_in(out)
    assert len(kept) >= 2 and not (out / "designs.csv").exists()
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    table = pd.read_csv(out / "designs.csv")
    assert len(table) == 3 and table["particles"].nunique() == 3
    assert kept <= runs_in(out)


def test_the_design_guides_design_file_reads():
    from pdsim.design import optimize

    root = Path(__file__).resolve().parent.parent
    plan = optimize.read(root / "campaigns" / "designs" / "glass_fill_radius.toml")
    assert plan.trials == 8 and set(plan.space) == {"particles", "material.radius_m"}
    assert plan.output == root / "runs" / "optimize" / "glass_fill_radius"
