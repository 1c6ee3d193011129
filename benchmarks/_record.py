"""What every benchmark's result file says about when and where it was measured."""

from __future__ import annotations

import os
import platform
import sys
from datetime import datetime, timezone
from pathlib import Path


def header(benchmark: str) -> dict:
    """Date (UTC), machine and the load just before measuring (the machines are shared)."""
    return {"benchmark": benchmark, "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": sys.version.split()[0],
                        "load_before": os.getloadavg()[0]}}


def run_child(argv: list[str], env: dict | None = None, cwd=None) -> tuple[int, str, str, float]:
    """Run a child process to its end: its exit code, stdout, stderr and peak resident memory (MB),
    read from the kernel as it is reaped (``wait4``), so the figure is the child's own."""
    code, out, err, usage, _ = _reap(argv, env, cwd)
    return code, out, err, usage.ru_maxrss / 1024


def run_timed(argv: list[str], env: dict | None = None, cwd=None) -> tuple[int, str, str, float, float]:
    """Run a child process to its end: its exit code, stdout, stderr, wall seconds and CPU seconds (user
    and system, its own and those of the children it waited for, such as a LIGGGHTS binary)."""
    code, out, err, usage, wall = _reap(argv, env, cwd)
    return code, out, err, wall, usage.ru_utime + usage.ru_stime


def _reap(argv, env, cwd):
    import subprocess
    import tempfile
    import time

    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        start = time.monotonic()
        child = subprocess.Popen(argv, env=env, cwd=cwd, stdout=out, stderr=err, text=True)
        _, status, usage = os.wait4(child.pid, 0)
        wall = time.monotonic() - start
        child.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return child.returncode, out.read(), err.read(), usage, wall


def export(rev: str, into: Path) -> Path:
    """The package and templates of commit ``rev`` (``git archive``) in ``into``, the templates also where the
    package looks for them, to be run with ``PYTHONPATH=into`` beside this checkout."""
    import subprocess
    import tarfile
    import tempfile

    root = Path(__file__).resolve().parent.parent
    archive = subprocess.run(["git", "archive", rev, "pdsim", "templates"], cwd=root, check=True,
                             capture_output=True).stdout
    with tempfile.NamedTemporaryFile(suffix=".tar") as handle:
        handle.write(archive)
        handle.flush()
        with tarfile.open(handle.name) as tar:
            tar.extractall(into, filter="data")
    (into / "pdsim" / "templates").mkdir(exist_ok=True)
    for template in (into / "templates").glob("*"):
        (into / "pdsim" / "templates" / template.name).write_bytes(template.read_bytes())
    return into
