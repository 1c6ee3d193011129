"""Files pdsim did not write are never replaced or written among (D6 and the smaller items), particle
output has a cap (D8) and a full disk during it leaves nothing behind (D9), LIGGGHTS's forced restart
files are pdsim's to remove (D11), and a bad launcher is named as the user gave it."""

from __future__ import annotations

import errno
import os
import subprocess
import sys

import pandas as pd
import pytest

from campaign_util import native_campaign
from pdsim.cli import main as cli
from pdsim.rundir import layout
from tests.conftest import needs_liggghts

NATIVE = ["run", "--engine", "native", "--confinement", "q1d", "--frequency", "160", "--accel", "3",
          "--periods", "2", "--transient", "0", "--samples-per-period", "20", "--settle", "0.002", "--set", "settle_check=false"]
CAMPAIGN = native_campaign(output="OUTPUT")


@pytest.mark.engine
def test_collect_never_replaces_a_table_pdsim_did_not_write(tmp_path, capsys):
    (tmp_path / "c.toml").write_text(CAMPAIGN.replace("OUTPUT", "out"))
    assert cli.main(["-q", "campaign", "run", str(tmp_path / "c.toml")]) == 0
    mine = tmp_path / "mytable.parquet"
    pd.DataFrame({"mine": [1, 2]}).to_parquet(mine)
    before = mine.read_bytes()
    assert cli.main(["campaign", "collect", str(tmp_path / "c.toml"), "--out", str(tmp_path / "mytable")]) == 2
    assert "is not a table pdsim wrote" in capsys.readouterr().err
    assert mine.read_bytes() == before and not (tmp_path / "mytable.csv").exists()
    # its own table it replaces (and keeps an older one that knew more, as before)
    assert cli.main(["campaign", "collect", str(tmp_path / "c.toml"), "--out", str(tmp_path / "ours")]) == 0
    assert cli.main(["campaign", "collect", str(tmp_path / "c.toml"), "--out", str(tmp_path / "ours")]) == 0


def test_a_campaign_output_among_someone_elses_files_is_refused(tmp_path, capsys):
    (tmp_path / "theirs").mkdir()
    (tmp_path / "theirs" / "thesis.tex").write_text("mine\n")
    (tmp_path / "c.toml").write_text(CAMPAIGN.replace("OUTPUT", "theirs"))
    assert cli.main(["-q", "campaign", "run", str(tmp_path / "c.toml")]) == 2
    assert "is not a pdsim directory" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "theirs").iterdir()) == ["thesis.tex"]


@pytest.mark.engine
def test_seeds_into_someone_elses_directory_are_refused(tmp_path, capsys):
    (tmp_path / "theirs").mkdir()
    (tmp_path / "theirs" / "notes.txt").write_text("mine\n")
    assert cli.main(["-q", *NATIVE, "--seeds", "2", "--workdir", str(tmp_path / "theirs")]) == 2
    assert "is not a pdsim directory" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "theirs").iterdir()) == ["notes.txt"]
    assert cli.main(["-q", *NATIVE, "--seeds", "2", "--workdir", str(tmp_path / "mine")]) == 0
    assert cli.main(["-q", *NATIVE, "--seeds", "2", "--workdir", str(tmp_path / "mine"), "--overwrite"]) == 0


def test_particle_output_beyond_the_cap_is_refused_unless_forced(tmp_path, capsys):
    args = [*NATIVE[:-6], "--periods", "100000", "--transient", "0", "--dump-every", "1", "--workdir",
            str(tmp_path / "w")]
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert "frames" in err and "--force-dump" in err and "GB" in err
    assert not (tmp_path / "w").exists()
    from pdsim import RunConfig, simulate
    from pdsim.errors import ConfigError

    config = RunConfig(confinement="q1d", frequency_hz=160, accel_g=3, periods=100000, transient=0, engine="native")
    with pytest.raises(ConfigError, match="force"):
        simulate(config, tmp_path / "api", dump_every=1)
    assert not (tmp_path / "api").exists()


@pytest.mark.engine
def test_a_full_disk_during_particle_output_names_it_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    import meshio

    real = meshio.write
    calls = {"n": 0}

    def full(path, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] > 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(path, *args, **kwargs)

    monkeypatch.setattr(meshio, "write", full)
    assert cli.main(["-q", *NATIVE, "--dump-every", "2", "--workdir", str(tmp_path / "w")]) == 7
    err = capsys.readouterr().err
    assert "No space left on device" in err and str(tmp_path / "w") in err
    assert not (tmp_path / "w" / ".dump.tmp").exists() and not (tmp_path / "w" / "result.json").exists()


@pytest.mark.engine
def test_liggghts_forced_restart_files_are_pdsims_own(tmp_path):
    run = tmp_path / "r"
    assert cli.main(["-q", *NATIVE, "--workdir", str(run)]) == 0
    stray = run / "restart_forced_liggghts_1234.data"
    stray.write_text("what LIGGGHTS writes when a signal stops it\n")
    (run / "notes.txt").write_text("the user's\n")
    assert stray.name in layout.own_files(run)
    assert cli.main(["-q", *NATIVE, "--workdir", str(run), "--overwrite"]) == 0
    assert not stray.exists() and (run / "notes.txt").exists()


@needs_liggghts  # the binary's absence (exit 3) is found before the launcher's
def test_a_bad_launcher_in_the_environment_is_named_by_its_variable(tmp_path):
    out = subprocess.run([sys.executable, "-m", "pdsim.cli", "run", "--confinement", "q1d", "--frequency", "160",
                          "--accel", "3", "--periods", "2", "--workdir", str(tmp_path / "w")],
                         capture_output=True, text=True, timeout=120,
                         env={**os.environ, "PDSIM_LIGGGHTS_LAUNCHER": "mpirun -np 'two"})
    assert out.returncode == 2 and "PDSIM_LIGGGHTS_LAUNCHER" in out.stderr and "Traceback" not in out.stderr
