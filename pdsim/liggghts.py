"""The LIGGGHTS engine: find the binary, run a rendered deck, read its samples.

Three separate steps, as in ASE's file-I/O calculators: the run directory is
written by :mod:`pdsim.rundir`, :func:`execute` launches LIGGGHTS in it and
watches its screen output for progress, :func:`read_series` parses the
samples into the common :class:`~pdsim.timeseries.TimeSeries`. A run is
complete only when LIGGGHTS exits 0 *and* printed the deck's sentinel.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path
from typing import Callable

import numpy as np

from . import deck
from .config import RunConfig
from .errors import EngineNotFound, ReadError, RunFailed
from .rundir import RunDir
from .timeseries import SAMPLE_FIELDS, TimeSeries, from_samples

INSTALL_HINT = "install it with: apt-get install -y --no-install-recommends liggghts (or set PDSIM_LIGGGHTS)"
_THERMO = re.compile(r"^\s*(\d+)(\s+[-+0-9.eE]+){1,2}\s*$")

ProgressFn = Callable[[int, int, float], None]
"""Called with (steps done, steps in all, wall seconds so far)."""


def binary() -> Path:
    """The LIGGGHTS executable: $PDSIM_LIGGGHTS, else ``liggghts`` on the PATH."""
    explicit = os.environ.get("PDSIM_LIGGGHTS")
    if explicit:
        path = Path(explicit)
        if not (path.is_file() and os.access(path, os.X_OK)):
            raise EngineNotFound(f"PDSIM_LIGGGHTS={explicit} is not an executable file; {INSTALL_HINT}")
        return path
    found = shutil.which("liggghts")
    if not found:
        raise EngineNotFound(f"the LIGGGHTS binary 'liggghts' is not on the PATH; {INSTALL_HINT}")
    return Path(found)


def version() -> str:
    """The LIGGGHTS version, from the Debian package if there is one."""
    try:
        out = subprocess.run(
            ["dpkg-query", "-W", "-f=${Version}", "liggghts"], capture_output=True, text=True, timeout=10
        )
        if out.returncode == 0 and out.stdout:
            return "LIGGGHTS " + out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return "LIGGGHTS (unknown version)"


def execute(run_dir: RunDir, total_steps: int, progress: ProgressFn | None = None, exe: Path | None = None) -> float:
    """Run LIGGGHTS on ``run_dir``'s deck; return the wall time in seconds.

    LIGGGHTS runs in its own process group, so an interrupt stops it and any
    MPI helpers it started; the run directory is kept either way.
    """
    exe = exe or binary()
    cmd = [str(exe), "-in", deck.DECK_NAME, "-log", run_dir.log.name]
    # Into a pipe LIGGGHTS's stdio is block-buffered: its thermo lines (the progress) would
    # arrive in 4 kB bursts, often only at the end. stdbuf makes them line-buffered.
    stdbuf = shutil.which("stdbuf")
    if stdbuf:
        cmd = [stdbuf, "-oL", *cmd]
    start = time.monotonic()
    with open(run_dir.stdout, "w") as screen:
        proc = subprocess.Popen(
            cmd,
            cwd=run_dir.path,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            text=True,
            encoding="utf-8",
            errors="replace",
            bufsize=1,
            start_new_session=True,
        )
        try:
            for line in proc.stdout:
                screen.write(line)
                if progress is None:
                    continue
                match = _THERMO.match(line)
                if match:
                    progress(int(match.group(1)), total_steps, time.monotonic() - start)
            proc.wait()
        except BaseException:
            _stop(proc)
            raise
        finally:
            proc.stdout.close()
    wall = time.monotonic() - start
    tail = run_dir.tail()
    if proc.returncode != 0:
        raise RunFailed(f"LIGGGHTS exited with status {proc.returncode}", run_dir.path, tail)
    error = next((l for l in tail.splitlines() if l.startswith("ERROR")), None)
    if error:
        raise RunFailed(f"LIGGGHTS reported {error}", run_dir.path, tail)
    if deck.SENTINEL not in run_dir.stdout.read_text(errors="replace"):
        raise RunFailed("LIGGGHTS stopped before the end of the deck (no completion mark)", run_dir.path, tail)
    return wall


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=5)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait()


def _markers(run_dir: RunDir, names: tuple[str, ...]) -> dict[str, list[str]]:
    """Fields after the first line of each of ``names`` the deck printed, from one read of stdout."""
    found: dict[str, list[str]] = {}
    for line in run_dir.stdout.read_text(errors="replace").splitlines():
        name, _, rest = line.partition(" ")
        if name in names and name not in found:
            found[name] = rest.split()
    for name in names:
        if name not in found:
            raise ReadError(run_dir.stdout, f"no {name} line: the run never got there")
    return found


_LOOP = re.compile(r"^Loop time of ([-+0-9.eE]+) on \d+ procs for (\d+) steps")


def loop_times(run_dir: RunDir) -> list[tuple[float, int]]:
    """(seconds, steps) of each ``run`` the engine timed, in order: settling, then the drive.

    The engine's own loop timer excludes start-up and set-up, so seconds/steps is the cost
    of a time step itself.
    """
    found = []
    for line in run_dir.stdout.read_text(errors="replace").splitlines():
        match = _LOOP.match(line)
        if match:
            found.append((float(match.group(1)), int(match.group(2))))
    return found


def _drive_start(fields: list[str], run_dir: RunDir) -> tuple[int, float, float]:
    try:
        return int(fields[0]), float(fields[1]), float(fields[2])
    except (IndexError, ValueError) as err:
        raise ReadError(run_dir.stdout, f"malformed drive-start line {fields!r}") from err


def read_samples(path: Path, expected_rows: int) -> np.ndarray:
    """The raw sample table (rows x fields); any malformed or missing row is an error."""
    path = Path(path)
    if not path.exists():
        raise ReadError(path, "file does not exist")
    rows = []
    with open(path) as handle:
        for number, line in enumerate(handle, start=1):
            if line.startswith("#") or not line.strip():
                continue
            fields = line.split()
            if len(fields) != len(SAMPLE_FIELDS) or not line.endswith("\n"):
                raise ReadError(
                    path, f"line {number} has {len(fields)} fields, expected {len(SAMPLE_FIELDS)} (truncated?)"
                )
            try:
                rows.append([float(f) for f in fields])
            except ValueError as err:
                raise ReadError(path, f"line {number} is not numeric: {line.strip()!r}") from err
    if len(rows) != expected_rows:
        raise ReadError(path, f"{len(rows)} samples, expected {expected_rows} (the run stopped early?)")
    return np.array(rows, dtype=float)


def read_series(run_dir: RunDir, config: RunConfig) -> TimeSeries:
    """Parse the samples of a finished run into the common time series."""
    k = config.steps_per_sample
    n = config.drive_steps // k
    raw = read_samples(run_dir.samples, n)
    markers = _markers(run_dir, ("PDSIM_DRIVE_START", "PDSIM_SETTLED"))
    step0, z0, zdot0 = _drive_start(markers["PDSIM_DRIVE_START"], run_dir)
    steps = raw[:, 0].astype(np.int64)
    expected = step0 + k * np.arange(1, n + 1)
    if not np.array_equal(steps, expected):
        bad = int(np.flatnonzero(steps != expected)[0])
        raise ReadError(run_dir.samples, f"sample {bad + 1} is at step {steps[bad]}, expected {expected[bad]}")
    settle_ke = float(markers["PDSIM_SETTLED"][0])
    return from_samples(
        config, dict(zip(SAMPLE_FIELDS, raw.T)), z0=z0, zdot0=zdot0, engine="liggghts",
        extra_meta={"settle_ke_J": settle_ke},
    )


def run_engine(config: RunConfig, run_dir: RunDir, progress: ProgressFn | None = None) -> tuple[TimeSeries, float]:
    """The engine contract: render, write, execute, read. Returns the series and the wall time."""
    exe = binary()
    run_dir.prepare(deck.render(config))
    wall = execute(run_dir, config.total_steps, progress, exe)
    return read_series(run_dir, config), wall

