"""The tiers' guard (tests/engine_guard.py): a test not marked engine that launches one is caught, by any
route, in its own process and in the Python processes it starts, and nothing else is taken for a launch.

A script in a temporary directory stands for the real LIGGGHTS binary (the guard is told it is, as
``$PDSIM_LIGGGHTS`` tells pdsim), so that these tests run nothing of LIGGGHTS."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from tests import engine_guard
from tests.paths import ROOT


@pytest.fixture
def binary(tmp_path, monkeypatch):
    """A stand-in for the real binary, and a report the guard writes to while a probe runs."""
    fake = tmp_path / "bin" / "liggghts"
    fake.parent.mkdir()
    fake.write_text("#!/bin/sh\nexit 0\n")
    fake.chmod(0o755)
    monkeypatch.setattr(engine_guard, "_real_binaries", frozenset({str(fake.resolve())}))
    return fake


class Probe:
    """Forbid launches to ``report`` for a while, then give the running test its own report back."""

    def __init__(self, report):
        self.report = str(report)

    def __enter__(self):
        self.saved = engine_guard._report
        engine_guard.forbid(self.report)
        return self

    def __exit__(self, *exc):
        engine_guard.forbid(self.saved)

    def launches(self) -> list[str]:
        return [what for _pid, what in engine_guard.launches(self.report)]


@pytest.mark.parametrize("how", ["argv", "by name on the PATH", "a shell", "a launcher", "os.system"])
def test_the_binary_is_refused_by_any_route(binary, tmp_path, how):
    env = {**os.environ, "PATH": f"{binary.parent}{os.pathsep}{os.environ['PATH']}"}
    start = {
        "argv": lambda: subprocess.run([str(binary), "-h"]),
        "by name on the PATH": lambda: subprocess.run(["liggghts", "-h"], env=env),
        "a shell": lambda: subprocess.run(f"cd {tmp_path} && liggghts -in deck < /dev/null", shell=True, env=env),
        "a launcher": lambda: subprocess.run(["env", "OMP_NUM_THREADS=1", str(binary), "-in", "deck"]),
        "os.system": lambda: os.system(f"{binary} -h"),
    }[how]
    with Probe(tmp_path / "report") as probe:
        with pytest.raises(engine_guard.EngineLaunchForbidden, match="mark it @pytest.mark.engine"):
            start()
    assert len(probe.launches()) == 1 and probe.launches()[0].startswith("started LIGGGHTS")


def test_what_only_names_it_is_not_a_launch(binary, tmp_path):
    other = tmp_path / "elsewhere" / "liggghts"  # a fake binary of a test: a program of the same name
    other.parent.mkdir()
    other.write_text("#!/bin/sh\nexit 0\n")
    other.chmod(0o755)
    with Probe(tmp_path / "report") as probe:
        subprocess.run([sys.executable, "-c", "pass", "--engine", "liggghts"], check=True)
        subprocess.run([str(other)], check=True)
        subprocess.run(f"echo liggghts > {tmp_path / 'out'}", shell=True, check=True)
    assert probe.launches() == []


def test_the_native_engine_and_numba_are_refused(tmp_path):
    import numba

    from pdsim.engines.native.engine import NativeEngine

    with Probe(tmp_path / "report") as probe:
        with pytest.raises(engine_guard.EngineLaunchForbidden):
            NativeEngine().run(None, None)
        with pytest.raises(engine_guard.EngineLaunchForbidden):
            numba.njit(lambda x: x + 1)(1)  # refused before it compiles
    native, compiled = probe.launches()
    assert native == "ran the native engine (NativeEngine.run)"
    assert compiled.startswith(f"compiled or loaded the numba function {__name__}.") and compiled.endswith("<lambda>")


def test_a_python_child_guards_itself_and_reports_to_the_test(binary, tmp_path):
    report = tmp_path / "report"
    env = {**os.environ, **engine_guard.child_environment(str(report)), "PDSIM_LIGGGHTS": str(binary)}
    child = subprocess.run([sys.executable, "-c", f"import subprocess; subprocess.run([{str(binary)!r}])"],
                           env=env, capture_output=True, text=True)
    assert child.returncode == 1 and "EngineLaunchForbidden" in child.stderr
    (pid, what), = engine_guard.launches(str(report))
    assert pid != os.getpid() and what == f"started LIGGGHTS: {binary}"
    # without the report's variable the same child is not guarded
    del env[engine_guard.REPORT_ENV]
    assert subprocess.run([sys.executable, "-c", f"import subprocess; subprocess.run([{str(binary)!r}])"],
                          env=env).returncode == 0


@pytest.mark.slow
def test_an_unmarked_test_that_launches_fails_and_a_marked_one_runs(binary, tmp_path):
    # a session of its own, with this suite's conftest as a plugin and its pytest settings
    (tmp_path / "test_probe.py").write_text(textwrap.dedent(f"""
        import subprocess
        import pytest

        def test_unmarked():
            subprocess.run([{str(binary)!r}])

        def test_unmarked_catching_the_error():
            try:
                subprocess.run([{str(binary)!r}])
            except Exception:
                pass

        @pytest.mark.engine
        def test_marked():
            subprocess.run([{str(binary)!r}], check=True)

        def test_quiet():
            pass
    """))
    session = [sys.executable, "-m", "pytest", "-p", "tests.conftest", "-c", str(ROOT / "pyproject.toml"),
               "--rootdir", str(tmp_path), "-p", "no:cacheprovider", "-q", "-rA", str(tmp_path / "test_probe.py")]
    env = {k: v for k, v in os.environ.items() if k != engine_guard.REPORT_ENV}
    env["PDSIM_LIGGGHTS"] = str(binary)
    env["PYTHONPATH"] = str(ROOT)
    ran = subprocess.run(session, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert ran.returncode == 1, ran.stdout + ran.stderr
    assert "2 failed, 2 passed" in ran.stdout, ran.stdout
    for name in ("test_unmarked", "test_unmarked_catching_the_error"):
        assert f"test_probe.py::{name} is not marked engine but launched one" in ran.stdout
    assert "PASSED" in ran.stdout and "test_probe.py::test_marked" in ran.stdout
    deselected = subprocess.run([*session, "-m", "not slow"], cwd=ROOT, env=env, capture_output=True, text=True,
                                timeout=300)
    assert "1 deselected" in deselected.stdout, deselected.stdout  # engine implies slow
