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
    import subprocess
    import tempfile

    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        child = subprocess.Popen(argv, env=env, cwd=cwd, stdout=out, stderr=err, text=True)
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return child.returncode, out.read(), err.read(), usage.ru_maxrss / 1024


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
