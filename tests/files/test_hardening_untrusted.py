"""Inspecting a campaign someone sent (status, collect, reanalyse, report, figure, the Python API's
plan, status and table) executes no program the file names, nor $PDSIM_LIGGGHTS; only running it
does, after saying which."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from campaign_util import cli

from tests.conftest import needs_liggghts

BASE = """description = "untrusted"
output = "out"
{profile}
[base]
engine = "liggghts"
confinement = "q1d"
frequency_hz = 160
periods = 2
transient = 0
samples_per_period = 20
settle_s = 0.002
settle_check = false
particles = 3

[sweep]
accel_g = [3]
"""


def _recorder(tmp_path: Path) -> tuple[Path, Path]:
    """A program that records each call and then behaves as the real LIGGGHTS would."""
    marker = tmp_path / "called.txt"
    real = shutil.which("liggghts") or "/usr/bin/liggghts"
    fake = tmp_path / "fake-liggghts"
    fake.write_text(f'#!/bin/sh\necho "$@" >> {marker}\nexec {real} "$@"\n')
    fake.chmod(0o755)
    return fake, marker


def _pdsim(args, cwd, env=None):
    return cli(*args, cwd=cwd, env=env, timeout=300)


@needs_liggghts
@pytest.mark.liggghts
@pytest.mark.parametrize("where", ["file", "environment"])
def test_inspecting_a_campaign_runs_no_program_it_names(tmp_path, where):
    fake, marker = _recorder(tmp_path)
    profile = f'[liggghts]\nbinary = "{fake}"\n' if where == "file" else ""
    env = {"PDSIM_LIGGGHTS": str(fake)} if where == "environment" else {}
    (tmp_path / "c.toml").write_text(BASE.format(profile=profile))
    # nothing run yet: every inspecting command answers without executing the binary
    status = _pdsim(["campaign", "status", "c.toml"], tmp_path, env)
    assert status.returncode == 1 and "1 pending" in status.stdout, status.stdout + status.stderr
    assert "not asked its version" in status.stdout
    assert not marker.exists()
    # running it executes the binary, after saying which
    run = _pdsim(["-q", "campaign", "run", "c.toml"], tmp_path, env)
    assert run.returncode == 0, run.stdout + run.stderr
    assert f"execute {fake}" in run.stderr
    assert marker.exists()
    marker.unlink()
    for args in (["campaign", "status", "c.toml"], ["campaign", "collect", "c.toml"],
                 ["campaign", "reanalyse", "c.toml"], ["report", "c.toml", "--out", "report"],
                 ["figure", "fig2", "c.toml", "--out", "fig"]):
        out = _pdsim(args, tmp_path, env)
        assert "Traceback" not in out.stderr, out.stderr
        assert not marker.exists(), f"pdsim {' '.join(args)} executed the campaign's binary"
    status = _pdsim(["campaign", "status", "c.toml"], tmp_path, env)
    assert status.returncode == 0 and "1 complete" in status.stdout, status.stdout
    from pdsim import Campaign

    old = os.environ.get("PDSIM_LIGGGHTS")
    os.environ.update(env)
    try:
        campaign = Campaign.from_file(tmp_path / "c.toml")
        assert campaign.status()["complete"] == 1
        assert len(campaign.table()) == 1 and set(campaign.plan()["status"]) == {"complete"}
    finally:
        if old is None:
            os.environ.pop("PDSIM_LIGGGHTS", None)
        else:
            os.environ["PDSIM_LIGGGHTS"] = old
    assert not marker.exists()
