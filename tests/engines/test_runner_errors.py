"""Error paths of the command line and the LIGGGHTS runner (fake binaries: errors only, never physics)."""

import os
import stat

import pytest

from pdsim.cli import main as cli

ARGS = ["run", "--confinement", "q1d", "--frequency", "160", "--accel", "3", "--periods", "2",
        "--transient", "0", "--blocks", "2", "--samples-per-period", "50", "--settle", "0.001", "--set", "settle_check=false"]


def fake_binary(tmp_path, body: str):
    path = tmp_path / "fake-liggghts"
    path.write_text("#!/bin/sh\n" + body + "\n")
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return path


@pytest.mark.parametrize(
    "bad, words",
    [
        (["--confinement", "2d"], "invalid --confinement"),
        (["--frequency", "-1"], "invalid --frequency: must be > 0"),
        (["--periods", "0"], "invalid --periods"),
        (["--accel", "0"], "invalid --accel"),
        (["--box", "0.004", "0.02"], "not wider than a particle"),
    ],
)
def test_bad_input_exits_2_before_anything_is_created(tmp_path, capsys, bad, words):
    args = list(ARGS)
    flag, values = bad[0], bad[1:]
    if flag in args:
        args[args.index(flag) + 1] = values[0]
    else:
        args += bad
    workdir = tmp_path / "never"
    assert cli.main(args + ["--workdir", str(workdir)]) == cli.EXIT_BAD_INPUT
    assert words in capsys.readouterr().err
    assert not workdir.exists()


def test_missing_binary_says_how_to_install(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("PDSIM_LIGGGHTS", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    workdir = tmp_path / "never"
    assert cli.main(ARGS + ["--workdir", str(workdir)]) == cli.EXIT_NO_ENGINE
    err = capsys.readouterr().err
    assert "apt-get install -y --no-install-recommends liggghts" in err
    assert not workdir.exists()


def test_engine_error_reports_the_log_tail_and_keeps_the_run_directory(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PDSIM_LIGGGHTS", str(fake_binary(tmp_path, 'echo "LIGGGHTS (fake)"; echo "ERROR: Lost atoms: original 15 current 14"; exit 1')))
    workdir = tmp_path / "run"
    assert cli.main(ARGS + ["--workdir", str(workdir)]) == cli.EXIT_FAILED
    err = capsys.readouterr().err
    assert "ERROR: Lost atoms" in err and str(workdir.resolve()) in err
    assert (workdir / "in.pdsim").exists() and (workdir / "config.json").exists()
    assert not (workdir / "result.json").exists()


def test_exit_zero_without_the_completion_mark_is_a_failure(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PDSIM_LIGGGHTS", str(fake_binary(tmp_path, 'echo "LIGGGHTS (fake) stopped early"; exit 0')))
    workdir = tmp_path / "run"
    assert cli.main(ARGS + ["--workdir", str(workdir)]) == cli.EXIT_FAILED
    assert "no completion mark" in capsys.readouterr().err
    assert not (workdir / "result.json").exists()


def test_an_error_line_with_exit_zero_is_a_failure(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PDSIM_LIGGGHTS", str(fake_binary(tmp_path, 'echo "ERROR: Unknown command"; echo PDSIM_COMPLETE; exit 0')))
    assert cli.main(ARGS + ["--workdir", str(tmp_path / "run")]) == cli.EXIT_FAILED
    assert "ERROR: Unknown command" in capsys.readouterr().err


def test_pdsim_liggghts_pointing_nowhere_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PDSIM_LIGGGHTS", str(tmp_path / "nothing"))
    assert cli.main(ARGS + ["--workdir", str(tmp_path / "run")]) == cli.EXIT_NO_ENGINE
    assert "not an executable" in capsys.readouterr().err
    assert not os.path.exists(tmp_path / "run")
