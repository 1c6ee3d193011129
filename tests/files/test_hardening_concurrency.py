"""Two pdsim processes and one directory: the second is refused while the first holds it,
and the lock itself cannot be turned into a write elsewhere (a symlinked .lock)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pdsim.rundir import layout

LONG = ["run", "--engine", "native", "--confinement", "q1d", "--frequency", "160", "--accel", "3",
        "--periods", "100000", "--transient", "2"]
SHORT = ["run", "--engine", "native", "--confinement", "q1d", "--frequency", "160", "--accel", "6",
         "--periods", "10", "--transient", "2"]


def _pdsim(args, cwd, **kwargs):
    return subprocess.run([sys.executable, "-m", "pdsim.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=120, **kwargs)


def _wait_until_running(path: Path, proc: subprocess.Popen, timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if (path / "config.json").exists() and layout.is_held(path):
            return
        if proc.poll() is not None:
            raise AssertionError(f"the first run ended early: {proc.stderr.read()}")
        time.sleep(0.05)
    raise AssertionError("the first run never started")


@pytest.mark.engine
def test_a_second_run_into_a_directory_being_run_is_refused(tmp_path):
    first = subprocess.Popen([sys.executable, "-m", "pdsim.cli", "-q", *LONG, "--workdir", "W"], cwd=tmp_path,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_until_running(tmp_path / "W", first)
        config_before = (tmp_path / "W" / "config.json").read_text()
        second = _pdsim(["-q", *SHORT, "--workdir", "W"], tmp_path)
        assert second.returncode == 2, second.stderr
        assert "being run by another pdsim process" in second.stderr
        assert "Traceback" not in second.stderr
        # nothing of the second run's was written: the first run's configuration is still there
        assert (tmp_path / "W" / "config.json").read_text() == config_before
        assert json.loads(config_before)["accel_g"] == 3
        crossval = _pdsim(["-q", "crossval", "--confinement", "q1d", "--periods", "4", "--workdir", "W"], tmp_path)
        assert crossval.returncode == 2 and "Traceback" not in crossval.stderr
    finally:
        first.terminate()
        first.communicate(timeout=30)  # and its pipes closed
    # once the first is gone, the directory can be used again (it never finished, so no --overwrite)
    third = _pdsim(["-q", *SHORT, "--workdir", "W"], tmp_path)
    assert third.returncode == 0, third.stderr
    assert json.loads((tmp_path / "W" / "config.json").read_text())["accel_g"] == 6


@pytest.mark.engine
def test_the_python_api_refuses_a_directory_being_run_too(tmp_path):
    from pdsim import RunConfig, simulate
    from pdsim.rundir import WorkdirRefused

    config = RunConfig(confinement="q1d", frequency_hz=160, accel_g=3, periods=2, transient=0, engine="native")
    with layout.hold(tmp_path / "busy") as mine:
        assert mine
        layout.mark(tmp_path / "busy")
        # another process holding it is what matters; in this process the lock is re-entrant
        probe = subprocess.run([sys.executable, "-c", (
            "import sys\nfrom pdsim import RunConfig, simulate\nfrom pdsim.rundir import WorkdirRefused\n"
            "c = RunConfig(confinement='q1d', frequency_hz=160, accel_g=3, periods=2, transient=0, engine='native')\n"
            f"try:\n    simulate(c, {str(tmp_path / 'busy')!r})\nexcept WorkdirRefused as err:\n"
            "    print('refused:', err)\n")], capture_output=True, text=True, timeout=120)
        assert "refused:" in probe.stdout and "being run by another pdsim process" in probe.stdout, probe.stderr
    result = simulate(config, tmp_path / "busy")
    assert result.valid
    with pytest.raises(WorkdirRefused):
        simulate(config, tmp_path / "busy")  # finished: refused without overwrite, as before


def test_a_symlinked_lock_is_not_followed(tmp_path):
    target = tmp_path / "elsewhere"
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    os.symlink(target, run_dir / layout.LOCK)
    with pytest.raises(layout.WorkdirRefused, match="symbolic link"):
        with layout.hold(run_dir):
            pass
    assert not target.exists()
    assert not layout.is_held(run_dir)
    assert not target.exists()


def test_another_thread_of_the_same_process_is_refused_too(tmp_path):
    import threading

    seen = {}
    with layout.hold(tmp_path / "d") as mine:
        assert mine
        with layout.hold(tmp_path / "d") as again:  # re-entrant in this thread
            assert again

        def other():
            with layout.hold(tmp_path / "d") as theirs:
                seen["other"] = theirs

        thread = threading.Thread(target=other)
        thread.start()
        thread.join()
    assert seen["other"] is False
    with layout.hold(tmp_path / "d") as free:
        assert free
