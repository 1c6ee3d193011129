"""A wheel, installed outside the checkout, carries the deck templates and runs LIGGGHTS."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from tests.conftest import needs_liggghts
from tests.paths import ROOT


@needs_liggghts
@pytest.mark.liggghts
def test_a_wheel_installed_elsewhere_renders_and_runs_a_deck(tmp_path):
    source = tmp_path / "source"  # build from a copy: setuptools leaves build/ and egg-info behind
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, source / name)
    for name in ("pdsim", "templates"):
        shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__"))
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                    "--disable-pip-version-check", "-w", str(wheels), str(source)], check=True, timeout=300,
                   capture_output=True)
    (wheel,) = wheels.glob("pdsim-*.whl")
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--disable-pip-version-check",
                    "--target", str(site), str(wheel)], check=True, timeout=300, capture_output=True)
    assert (site / "pdsim" / "templates" / "damper.in.j2").exists()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env["PYTHONPATH"] = str(site)
    where = subprocess.run([sys.executable, "-c", "import pdsim.engines.liggghts.deck, pdsim.templates; "
                            "print(pdsim.engines.liggghts.deck.__file__); print(pdsim.templates.__file__)"],
                           cwd=elsewhere, env=env, capture_output=True, text=True, timeout=60, check=True)
    assert all(line.startswith(str(site)) for line in where.stdout.split()), where.stdout
    run = subprocess.run([sys.executable, "-m", "pdsim.cli", "-q", "run", "--confinement", "q1d",
                          "--frequency", "160", "--accel", "3", "--periods", "2", "--transient", "0",
                          "--samples-per-period", "50", "--settle", "0.002", "--set", "settle_check=false", "--particles", "3",
                          "--workdir", "run", "--json"],
                         cwd=elsewhere, env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    result = json.loads(run.stdout)  # with --json, stdout is the record alone
    assert result["engine"] == "liggghts" and result["valid"]
    assert (elsewhere / "run" / "in.pdsim").exists() and (elsewhere / "run" / "log.liggghts").exists()
