"""A campaign on read-only storage: the commands that only read it (status, collect and figure into a
writable place) work, and the ones that must write say so cleanly (D5)."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from campaign_util import cli, native_campaign

CAMPAIGN = native_campaign(accels=(2, 3), periods=4, transient=1, samples=40, settle_s=0.005)


def _pdsim(args, cwd):
    return cli(*args, cwd=cwd, timeout=300)


@pytest.fixture
def read_only(tmp_path):
    mount = tmp_path / "ro"
    mount.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64m", "tmpfs", str(mount)], capture_output=True).returncode:
        pytest.skip("cannot mount a file system here (needs root)")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], capture_output=True)


@pytest.mark.engine
def test_inspecting_a_campaign_on_read_only_storage_works(tmp_path, read_only):
    (read_only / "c.toml").write_text(CAMPAIGN)
    assert _pdsim(["-q", "campaign", "run", "c.toml"], read_only).returncode == 0
    # a failed run that once held its lock
    runs = sorted((read_only / "out" / "runs").iterdir())
    (runs[0] / "result.json").unlink()
    (runs[0] / ".lock").touch()
    assert subprocess.run(["mount", "-o", "remount,ro", str(read_only)], capture_output=True).returncode == 0
    status = _pdsim(["campaign", "status", "c.toml"], read_only)
    assert status.returncode == 1 and "1 complete" in status.stdout, status.stdout + status.stderr
    assert "Read-only" not in status.stderr
    collect = _pdsim(["campaign", "collect", str(read_only / "c.toml"), "--out", str(tmp_path / "table")], tmp_path)
    assert collect.returncode == 0, collect.stderr
    assert (tmp_path / "table.csv").exists()
    figure = _pdsim(["figure", "fig2", str(read_only / "c.toml"), "--out", str(tmp_path / "fig")], tmp_path)
    assert "Traceback" not in figure.stderr and "Read-only" not in figure.stderr, figure.stderr
    # a command that must write says which file it could not write, and nothing else
    reanalyse = _pdsim(["campaign", "reanalyse", "c.toml"], read_only)
    assert reanalyse.returncode == 7 and "Read-only file system" in reanalyse.stderr, reanalyse.stderr
    assert "Traceback" not in reanalyse.stderr


@pytest.mark.liggghts
def test_a_liggghts_run_on_a_full_disk_is_named_as_such(tmp_path):
    if shutil.which("liggghts") is None:
        pytest.skip("LIGGGHTS not installed")
    small = tmp_path / "small"
    small.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=400k", "tmpfs", str(small)],
                      capture_output=True).returncode:
        pytest.skip("cannot mount a file system here (needs root)")
    try:
        out = _pdsim(["-q", "run", "--confinement", "q1d", "--frequency", "160", "--accel", "3", "--periods", "60",
                      "--transient", "0", "--workdir", str(small / "w")], tmp_path)
        assert out.returncode == 7, out.stderr
        assert "No space left on device" in out.stderr and str(small / "w") in out.stderr
        assert not (small / "w" / "result.json").exists()
    finally:
        subprocess.run(["umount", "-l", str(small)], capture_output=True)
