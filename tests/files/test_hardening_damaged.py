"""Damaged files of finished runs: named, reported as damaged by every command alike, never a
traceback, and the other runs still processed (D2, D3, D12, D13)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from campaign_util import cli, native_campaign

pytestmark = pytest.mark.engine

CAMPAIGN = native_campaign(accels=(2, 3), periods=4, transient=1, samples=40, settle_s=0.005)


def _pdsim(args, cwd):
    return cli(*args, cwd=cwd, timeout=300)


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    where = tmp_path_factory.mktemp("finished")
    (where / "c.toml").write_text(CAMPAIGN)
    out = _pdsim(["-q", "campaign", "run", "c.toml"], where)
    assert out.returncode == 0, out.stdout + out.stderr
    return where


def _copy(finished: Path, tmp_path: Path) -> tuple[Path, list[Path]]:
    shutil.copytree(finished, tmp_path / "c", dirs_exist_ok=True)
    runs = sorted(p for p in (tmp_path / "c" / "out" / "runs").iterdir() if (p / "result.json").exists())
    assert len(runs) == 2
    return tmp_path / "c", runs


DAMAGES = {
    "truncated time series": (lambda run: (run / "timeseries.npz").write_bytes((run / "timeseries.npz").read_bytes()[:1000]),
                              "timeseries.npz is damaged"),
    "emptied periods": (lambda run: (run / "periods.npz").write_bytes(b""), "periods.npz is damaged"),
    "state.json deleted": (lambda run: (run / "state.json").unlink(), "state.json is missing"),
}


@pytest.mark.parametrize("name", sorted(DAMAGES))
def test_a_damaged_run_is_damaged_to_every_command_and_the_others_go_on(finished, tmp_path, name):
    damage, words = DAMAGES[name]
    where, (bad, good) = _copy(finished, tmp_path)
    damage(bad)
    status = _pdsim(["campaign", "status", "c.toml"], where)
    assert status.returncode == 1 and "1 complete" in status.stdout and "1 damaged" in status.stdout, status.stdout
    assert words in status.stdout
    before = (good / "result.json").stat().st_mtime_ns
    reanalyse = _pdsim(["campaign", "reanalyse", "c.toml"], where)
    assert reanalyse.returncode == 1 and "Traceback" not in reanalyse.stderr, reanalyse.stderr
    assert "1 finished runs reanalysed" in reanalyse.stdout and "1 damaged" in reanalyse.stdout
    assert (good / "result.json").stat().st_mtime_ns != before  # the good one was processed
    run = _pdsim(["-q", "campaign", "run", "c.toml"], where)
    assert run.returncode == 1 and "damaged" in run.stdout and "Traceback" not in run.stderr, run.stdout
    verify = _pdsim(["campaign", "verify", "c.toml"], where)
    assert "Traceback" not in verify.stderr
    assert "1 runs rerun" in verify.stdout, verify.stdout  # the damaged one is not called identical
    collect = _pdsim(["campaign", "collect", "c.toml"], where)
    assert collect.returncode == 0 and "Traceback" not in collect.stderr


def test_animating_a_damaged_run_is_a_message(tmp_path):
    run = tmp_path / "r"
    out = _pdsim(["-q", "run", "--engine", "native", "--confinement", "q1d", "--frequency", "160", "--accel", "3",
                  "--periods", "2", "--transient", "0", "--samples-per-period", "20", "--settle", "0.002", "--set", "settle_check=false",
                  "--dump-every", "2", "--workdir", str(run)], tmp_path)
    assert out.returncode == 0, out.stderr
    (run / "timeseries.npz").write_bytes((run / "timeseries.npz").read_bytes()[:1000])
    anim = _pdsim(["animate", str(run), "--out", str(tmp_path / "x.gif")], tmp_path)
    assert anim.returncode == 4 and "Traceback" not in anim.stderr, anim.stderr
    assert "timeseries.npz" in anim.stderr and "damaged" in anim.stderr
