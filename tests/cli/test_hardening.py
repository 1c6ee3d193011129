"""Nothing lost, nothing left running, no tracebacks: the cases found by testing as a new user would.

Real signals go to real processes for the kill cases, and each checks that no LIGGGHTS of the test
is left; disk failures are mocked OSErrors (root ignores permissions, so a read-only directory
cannot be made here), impossible input is refused before anything starts.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from campaign_util import cli as cli_process
from campaign_util import output_dir, statuses, write_campaign
from conftest import needs_liggghts
from pdsim.cli import main as cli
from pdsim.rundir import layout as rundir

SHORT = ["--confinement", "q1d", "--frequency", "160", "--accel", "3", "--periods", "2", "--transient", "0",
         "--samples-per-period", "50", "--settle", "0.002", "--set", "settle_check=false"]
NATIVE = [*SHORT, "--engine", "native"]


def run(*args: str) -> int:
    return cli.main(["-q", "run", *args])


# -- 1. no silent overwrite ----------------------------------------------------------------------


@pytest.mark.engine
def test_a_finished_run_is_not_replaced_without_overwrite(tmp_path, capsys):
    workdir = tmp_path / "run"
    assert run(*NATIVE, "--workdir", str(workdir)) == 0
    first = (workdir / "result.json").read_text()
    capsys.readouterr()
    assert run(*NATIVE, "--seed", "2", "--workdir", str(workdir)) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "holds a finished result" in err and "--overwrite" in err
    assert (workdir / "result.json").read_text() == first
    assert run(*NATIVE, "--seed", "2", "--workdir", str(workdir), "--overwrite") == 0
    assert json.loads((workdir / "config.json").read_text())["seed"] == 2


def test_files_pdsim_did_not_write_are_never_touched(tmp_path, capsys, monkeypatch):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "in.pdsim").write_text("my own deck\n")
    (mine / "notes.txt").write_text("keep me\n")
    monkeypatch.chdir(mine)
    for extra in ([], ["--overwrite"]):
        assert run(*NATIVE, "--workdir", ".", *extra) == cli.EXIT_BAD_INPUT
        assert "not a pdsim directory" in capsys.readouterr().err
    assert sorted(p.name for p in mine.iterdir()) == ["in.pdsim", "notes.txt"]
    assert (mine / "in.pdsim").read_text() == "my own deck\n"


@pytest.mark.engine
def test_overwrite_removes_only_pdsims_files(tmp_path):
    workdir = tmp_path / "run"
    assert run(*NATIVE, "--workdir", str(workdir)) == 0
    (workdir / "my-analysis.py").write_text("# mine\n")
    assert run(*NATIVE, "--workdir", str(workdir), "--overwrite") == 0
    assert (workdir / "my-analysis.py").read_text() == "# mine\n"


def test_a_workdir_that_is_a_file_is_refused(tmp_path, capsys):
    path = tmp_path / "a-file"
    path.write_text("x")
    assert run(*NATIVE, "--workdir", str(path)) == cli.EXIT_BAD_INPUT
    assert "is a file, not a directory" in capsys.readouterr().err


def test_a_workdir_that_cannot_be_created_is_a_clear_io_error(capsys):
    assert run(*NATIVE, "--workdir", "/proc/pdsim-cannot/run") == cli.EXIT_IO
    err = capsys.readouterr().err
    assert "/proc/pdsim-cannot" in err and "Traceback" not in err


@needs_liggghts
@pytest.mark.liggghts
def test_crossval_into_a_finished_crossval_is_refused(tmp_path, capsys):
    args = ["crossval", "--confinement", "1d", "--periods", "2", "--transient", "0", "--samples-per-period", "50",
            "--settle", "0.002", "--set", "settle_check=false", "--workdir", str(tmp_path / "x")]
    assert cli.main(["-q", *args]) in (0, 6)
    record = (tmp_path / "x" / "crossval.json").read_text()
    capsys.readouterr()
    assert cli.main(["-q", *args]) == cli.EXIT_BAD_INPUT
    assert "crossval.json" in capsys.readouterr().err
    assert (tmp_path / "x" / "crossval.json").read_text() == record
    assert cli.main(["-q", *args, "--overwrite"]) in (0, 6)


# -- 2, 3. nothing left running --------------------------------------------------------------------


def _children(pid: int) -> list[int]:
    found = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            pass
    return found


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def _wait_for_liggghts(proc: subprocess.Popen, count: int = 1, timeout: float = 60) -> list[int]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        kids = [k for k in _children(proc.pid) if "liggghts" in Path(f"/proc/{k}/cmdline").read_bytes().decode()]
        if len(kids) >= count:
            return kids
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.1)
    raise AssertionError("LIGGGHTS never started")


def _gone_within(pids: list[int], seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if not any(_alive(p) for p in pids):
            return True
        time.sleep(0.05)
    return False


def _start(args: list[str], cwd: Path) -> subprocess.Popen:
    # SIGINT as a terminal's Ctrl-C meets it, even when pytest runs as a background job (which a
    # shell starts with SIGINT ignored, and Python then keeps ignored)
    return subprocess.Popen([sys.executable, "-m", "pdsim.cli", *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


LONG = ["--confinement", "q1d", "--frequency", "160", "--accel", "3", "--periods", "100000", "--transient", "0"]


@needs_liggghts
@pytest.mark.liggghts
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
def test_a_stopped_run_stops_its_liggghts_and_says_so(tmp_path, signum):
    proc = _start(["run", *LONG, "--workdir", "run"], tmp_path)
    pids = _wait_for_liggghts(proc)
    time.sleep(0.5)
    os.kill(proc.pid, signum)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == (130 if signum == signal.SIGINT else 128 + signum), err
    assert "Traceback" not in err and ("terminated" in err or "interrupted" in err)
    assert _gone_within(pids, 1.0), "LIGGGHTS outlived pdsim"
    assert not (tmp_path / "run" / "result.json").exists()
    assert "stopped" in (tmp_path / "run" / "stdout.txt").read_text()


@needs_liggghts
@pytest.mark.liggghts
def test_a_killed_run_takes_its_liggghts_along(tmp_path):
    proc = _start(["run", *LONG, "--workdir", "run"], tmp_path)
    pids = _wait_for_liggghts(proc)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=20)
    assert _gone_within(pids, 1.0), "LIGGGHTS outlived a SIGKILLed pdsim"


@needs_liggghts
@pytest.mark.liggghts
def test_crossval_stops_on_the_first_ctrl_c(tmp_path):
    proc = _start(["crossval", "--confinement", "q1d", "--periods", "20000", "--transient", "0", "--seeds", "2",
                   "--workdir", "x"], tmp_path)
    pids = _wait_for_liggghts(proc)
    time.sleep(1.0)  # the native run is under way too
    start = time.monotonic()
    os.kill(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert time.monotonic() - start < 5.0, "crossval took too long to stop"
    assert proc.returncode == 130, err
    assert "interrupted; 0 of 4 runs had finished" in err and "Traceback" not in err
    assert _gone_within(pids, 1.0)
    assert not (tmp_path / "x" / "crossval.json").exists()


# -- 4, 5. damaged records, impossible physics ---------------------------------------------------


@pytest.fixture(scope="module")
def native_done(tmp_path_factory) -> Path:
    path = write_campaign(tmp_path_factory.mktemp("native"), (2.0, 3.0, 4.0))
    path.write_text(path.read_text().replace("[base]", '[base]\nengine = "native"'))
    out = cli_process("campaign", "run", str(path), "--workers", "2")
    assert out.returncode == 0, out.stdout + out.stderr
    return path


def _copy(done: Path, tmp_path: Path) -> Path:
    shutil.copytree(done.parent, tmp_path / "c")
    return tmp_path / "c" / done.name


@pytest.mark.engine
@pytest.mark.parametrize("damage", ["null", "[1, 2]", '"text"', "edit"])
def test_a_damaged_result_is_reported_and_blocks_nothing(native_done, tmp_path, damage):
    path = _copy(native_done, tmp_path)
    victim = sorted((output_dir(path) / "runs").iterdir())[0]
    if damage == "edit":
        record = json.loads((victim / "result.json").read_text())
        record["m_over_mp"] = "lots"
        (victim / "result.json").write_text(json.dumps(record))
    else:
        (victim / "result.json").write_text(damage)
    for command in ("status", "collect", "run"):
        out = cli_process("campaign", command, str(path))
        assert "Traceback" not in out.stderr, out.stderr
        assert out.returncode in (0, 1), (command, out.stderr)
    assert sorted(statuses(path).values()) == ["complete", "complete", "damaged"]
    table = output_dir(path) / f"{path.stem}.csv"
    import pandas as pd

    frame = pd.read_csv(table)
    assert frame["m_over_mp"].dtype.kind == "f"
    assert (frame["status"] == "damaged").sum() == 1


@pytest.mark.slow
def test_impossible_physics_in_a_campaign_is_refused_before_it_starts(tmp_path):
    path = write_campaign(tmp_path, (2.0,))
    for table, line in (("primary", "mass_kg = -1"), ("material", "friction = -0.3"),
                        ("material", "poisson_ratio = 0.7"), ("material", "friction = inf")):
        path.write_text(path.read_text().split("[base.")[0] + f"[base.{table}]\n{line}\n")
        out = cli_process("campaign", "run", str(path))
        assert out.returncode == 2 and f"base.{table}." in out.stderr, out.stderr
        assert "Traceback" not in out.stderr
    assert not output_dir(path).exists()


# -- 6, 7. clear messages instead of tracebacks ---------------------------------------------------


@pytest.mark.parametrize(
    "args, words",
    [
        (["--frequency", "1e308"], "--frequency"),
        (["--frequency", "1e-30"], "time steps"),
        (["--dt=1e-300"], "time steps"),
        (["--dt", "1e-3"], "0.001 s exceeds"),
        (["--particles", "10000000"], "GiB"),
        (["--plot", "/nonexistent/x.png"], "--plot"),
    ],
)
def test_bad_values_are_refused_before_anything_starts(tmp_path, capsys, args, words):
    workdir = tmp_path / "never"
    start = time.monotonic()
    assert run(*NATIVE, *args, "--workdir", str(workdir)) == cli.EXIT_BAD_INPUT  # a repeated flag: the last wins
    assert time.monotonic() - start < 10
    assert words in capsys.readouterr().err
    assert not workdir.exists()


@pytest.mark.engine
def test_a_plot_into_a_directory_name_says_where_it_went(tmp_path, capsys):
    assert run(*NATIVE, "--workdir", str(tmp_path / "run"), "--plot", str(tmp_path / "picture"), "--json") == 0
    captured = capsys.readouterr()
    assert f"plot: {tmp_path / 'picture.png'}" in captured.err and (tmp_path / "picture.png").exists()
    assert json.loads(captured.out)["engine"] == "native"  # with --json, stdout is the record alone


@pytest.mark.engine
@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EROFS])
def test_a_full_or_read_only_disk_during_a_run_is_named_and_leaves_no_result(tmp_path, capsys, monkeypatch, code):
    real = os.replace

    def failing(src, dst):  # the disk fills (or turns read-only) as the result is written
        if Path(dst).name == "result.json":
            raise OSError(code, os.strerror(code))
        return real(src, dst)

    monkeypatch.setattr(rundir.os, "replace", failing)
    workdir = tmp_path / "run"
    assert run(*NATIVE, "--workdir", str(workdir)) == cli.EXIT_IO
    err = capsys.readouterr().err
    assert str(workdir / "result.json") in err and os.strerror(code) in err and "Traceback" not in err
    assert not (workdir / "result.json").exists()
    assert not list(workdir.glob(".*.tmp"))


def test_an_atomic_write_that_fails_leaves_nothing_behind(tmp_path, monkeypatch):
    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError) as err:
        rundir.atomic_write_text(tmp_path / "result.json", "{}")
    assert err.value.filename == str(tmp_path / "result.json")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.engine
def test_campaign_command_errors_are_messages(tmp_path):
    path = write_campaign(tmp_path, (2.0,))
    for args, code, words in (
        (["run", str(path), "--scheduler", "tcp://127.0.0.1:1"], 2, "only for --executor dask"),
        (["run", str(path), "--executor", "dask", "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "-5"],
         2, "--connect-timeout"),
        (["run", str(path), "--executor", "dask", "--scheduler", "not a url", "--connect-timeout", "2"], 4,
         "cannot reach the dask scheduler"),
        (["collect", str(path), "--out", "/proc/pdsim-cannot/table"], 7, "/proc/pdsim-cannot"),
    ):
        out = cli_process("campaign", *args, timeout=60)
        assert out.returncode == code, (args, out.stderr)
        assert words in out.stderr and "Traceback" not in out.stderr, out.stderr


def test_a_huge_sweep_is_refused_at_once(tmp_path):
    path = tmp_path / "huge.toml"
    path.write_text('[base]\nconfinement = "q1d"\n[sweep]\naccel_g = {start = 1, stop = 10, count = 1000}\n'
                    'frequency_hz = {start = 5, stop = 300, count = 1000, spacing = "log"}\n')
    start = time.monotonic()
    out = cli_process("campaign", "status", str(path))
    assert out.returncode == 2 and "1,000,000 runs" in out.stderr
    assert time.monotonic() - start < 20


@pytest.mark.engine
def test_a_changed_base_says_what_happened_and_keeps_the_old_table(native_done, tmp_path):
    path = _copy(native_done, tmp_path)
    assert cli_process("campaign", "collect", str(path)).returncode == 0
    table = output_dir(path) / f"{path.stem}.csv"
    before = table.read_text()
    path.write_text(path.read_text().replace("periods = 4", "periods = 5"))
    status = cli_process("campaign", "status", str(path))
    assert "3 finished runs" in status.stdout and "belong to no point" in status.stdout
    out = cli_process("campaign", "collect", str(path))
    assert "kept it as" in out.stdout
    kept = [p for p in output_dir(path).glob(f"{path.stem}.*.csv")]
    assert len(kept) == 1 and kept[0].read_text() == before


# -- reproducible means checked ---------------------------------------------------------------------


@pytest.mark.engine
@pytest.mark.parametrize("engine", ["native", pytest.param("liggghts", marks=[needs_liggghts, pytest.mark.liggghts])])
def test_the_same_configuration_twice_gives_identical_numbers(tmp_path, engine):
    results = []
    for name in ("a", "b"):
        assert run(*SHORT, "--engine", engine, "--workdir", str(tmp_path / name)) == 0
        results.append(json.loads((tmp_path / name / "result.json").read_text()))
    for r in results:
        r.pop("wall_s"), r.pop("workdir")
    assert results[0] == results[1]


@pytest.mark.engine
def test_campaign_verify_reproduces_a_campaign_and_finds_a_changed_result(native_done, tmp_path):
    path = _copy(native_done, tmp_path)
    out = cli_process("campaign", "verify", str(path))
    assert out.returncode == 0, out.stdout + out.stderr
    assert "3 runs rerun: 3 identical, 0 differ" in out.stdout
    victim = sorted((output_dir(path) / "runs").iterdir())[0]
    record = json.loads((victim / "result.json").read_text())
    record["eta"] *= 1.0 + 1e-12  # what a new engine version might do
    (victim / "result.json").write_text(json.dumps(record))
    out = cli_process("campaign", "verify", str(path), "--sample", "3")
    assert out.returncode == 1
    assert "2 identical, 1 differ" in out.stdout and "eta: recorded" in out.stdout
    assert "recorded with" in out.stdout and "rerun with" in out.stdout
    assert not list(output_dir(path).glob("pdsim-verify-*")), "the scratch runs are removed"


@pytest.mark.parametrize("damage", [b"not an npz", b""])
def test_a_damaged_time_series_is_a_read_error(tmp_path, damage):
    from pdsim.errors import ReadError
    from pdsim.rundir.timeseries import TimeSeries

    (tmp_path / "timeseries.npz").write_bytes(damage)
    with pytest.raises(ReadError, match="not a pdsim time series"):
        TimeSeries.load(tmp_path / "timeseries.npz")


@pytest.mark.engine
def test_a_full_disk_under_the_campaign_runner_is_a_message_and_keeps_finished_runs(tmp_path, capsys,
                                                                                     monkeypatch):
    from pdsim.campaign import provenance, runner

    path = write_campaign(tmp_path, (2.0, 3.0, 4.0))
    path.write_text(path.read_text().replace("[base]", '[base]\nengine = "native"'))
    real = provenance.append_event
    calls = []

    def filling(output_dir, event, **fields):
        calls.append(event)
        if event == "run_end" and calls.count("run_end") >= 2:  # the disk fills after the first run
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(Path(output_dir) / "events.jsonl"))
        return real(output_dir, event, **fields)

    monkeypatch.setattr(runner.provenance, "append_event", filling)
    assert cli.main(["-q", "campaign", "run", str(path), "--workers", "1"]) == cli.EXIT_IO
    err = capsys.readouterr().err
    assert "events.jsonl" in err and "No space left on device" in err and "Traceback" not in err
    done = [s for s in statuses(path).values() if s == "complete"]
    assert len(done) >= 1  # what finished is kept
