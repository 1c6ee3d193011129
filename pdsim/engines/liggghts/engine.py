"""The LIGGGHTS engine: a profile (the command), a rendered deck, its run, its samples.

Three separate steps, as in ASE's file-I/O calculators: :func:`pdsim.engines.liggghts.deck.render`
turns the model into deck text and :meth:`pdsim.rundir.layout.RunDir.prepare`
writes it, :func:`execute` launches LIGGGHTS in the run directory and watches
its screen output for progress, :func:`~.output.read_series` parses the samples
into the common :class:`~pdsim.rundir.timeseries.TimeSeries`. A run is complete
only when LIGGGHTS exits 0 *and* printed the deck's sentinel. Nothing outside
this engine reads LIGGGHTS's formats (:mod:`.output`).
"""

from __future__ import annotations

import errno
import hashlib
import logging
import os
import re
import shlex
import shutil
import signal
import subprocess
import threading
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from pdsim.engines.liggghts import deck
from pdsim.engines.liggghts.output import ENGINE_NAME, loop_times, read_frames, read_series, settle_measure
from pdsim.engines.registry import EngineOutput, ProgressFn
from pdsim.errors import ConfigError, EngineNotFound, ReadError, RunFailed
from pdsim.model import build, settling
from pdsim.model.build import Setup
from pdsim.rundir.layout import RunDir
from pdsim.signals import kill_with_parent

log = logging.getLogger(__name__)

INSTALL_HINT = "install it with: apt-get install -y --no-install-recommends liggghts (or set PDSIM_LIGGGHTS)"
BINARY_ENV, LAUNCHER_ENV = "PDSIM_LIGGGHTS", "PDSIM_LIGGGHTS_LAUNCHER"
_THERMO = re.compile(r"^\s*(\d+)(\s+[-+0-9.eE]+){1,6}\s*$")
_VERSION = re.compile(r"^LIGGGHTS \(Version .*\)\s*$", re.M)

_live: set[subprocess.Popen] = set()
"""LIGGGHTS processes this process is running (several at once under crossval's threads)."""
_live_lock = threading.Lock()


def binary(explicit: str | None = None) -> Path:
    """The LIGGGHTS executable: ``explicit``, else $PDSIM_LIGGGHTS, else ``liggghts`` on the PATH."""
    explicit = explicit or os.environ.get(BINARY_ENV)
    if explicit:
        path = Path(explicit)
        if not path.is_absolute() and shutil.which(explicit):
            path = Path(shutil.which(explicit))
        if not (path.is_file() and os.access(path, os.X_OK)):
            raise EngineNotFound(f"the LIGGGHTS binary {explicit} is not an executable file; {INSTALL_HINT}")
        return path
    found = shutil.which("liggghts")
    if not found:
        raise EngineNotFound(f"the LIGGGHTS binary 'liggghts' is not on the PATH; {INSTALL_HINT}")
    return Path(found)


@lru_cache(maxsize=None)
def binary_version(exe: str) -> str:
    """The banner the binary prints of itself (``LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled ...)``)."""
    try:
        # -log none: otherwise LIGGGHTS leaves a log.liggghts in the current directory
        out = subprocess.run([exe, "-log", "none", "-h"], capture_output=True, text=True, timeout=30,
                             stdin=subprocess.DEVNULL)
    except (OSError, subprocess.SubprocessError) as err:
        raise EngineNotFound(f"cannot ask {exe} for its version ({err}); {INSTALL_HINT}") from err
    match = _VERSION.search(out.stdout)
    if not match:
        raise EngineNotFound(f"{exe} -h did not print a LIGGGHTS version banner: is it LIGGGHTS?")
    return match.group(0).strip()


@dataclass(frozen=True)
class Profile:
    """How to launch LIGGGHTS: the binary and an optional launcher (``mpirun -np 4``).

    From the arguments, else $PDSIM_LIGGGHTS and $PDSIM_LIGGGHTS_LAUNCHER, else
    ``liggghts`` on the PATH with no launcher. A campaign file sets both in its
    ``[liggghts]`` table.
    """

    binary: str | None = None
    launcher: str | None = None

    @property
    def launcher_argv(self) -> list[str]:
        text = self.launcher if self.launcher is not None else os.environ.get(LAUNCHER_ENV, "")
        try:
            return shlex.split(text)
        except ValueError as err:
            where = "liggghts.launcher" if self.launcher is not None else LAUNCHER_ENV
            raise ConfigError(where, f"cannot be split into words ({err})") from err

    def executable(self) -> Path:
        return binary(self.binary)

    def check(self) -> None:
        """The binary and the launcher's program exist (before anything is launched)."""
        self.executable()
        argv = self.launcher_argv
        if argv and not shutil.which(argv[0]):
            raise EngineNotFound(f"the LIGGGHTS launcher {argv[0]!r} (from {shlex.join(argv)!r}) is not on the "
                                 "PATH; for MPI: apt-get install -y --no-install-recommends openmpi-bin")

    def environment(self) -> dict | None:
        """The launched process's environment: pdsim's, and under a launcher run as root, OpenMPI's
        consent to run as root (it refuses otherwise, and containers run as root); None: unchanged."""
        if not self.launcher_argv or os.geteuid() != 0:
            return None
        return {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}

    def argv(self, deck_name: str, log_name: str) -> list[str]:
        exe = self.executable()
        cmd = [*self.launcher_argv, str(exe), "-in", deck_name, "-log", log_name]
        # Into a pipe LIGGGHTS's stdio is block-buffered: its thermo lines (the progress) would
        # arrive in 4 kB bursts, often only at the end. stdbuf makes them line-buffered.
        stdbuf = shutil.which("stdbuf")
        return [stdbuf, "-oL", *cmd] if stdbuf else cmd


class LiggghtsEngine:
    """The reference engine: Debian's LIGGGHTS 3.8.0 on a Jinja-rendered deck."""

    name = ENGINE_NAME
    stops_early = True
    """With a stop rule the drive goes in chunks fed on LIGGGHTS's standard input (:class:`Chunks`)."""

    def stop_all(self) -> None:
        stop_all()

    def warm_up(self, say=None, load: bool = True, configs=()) -> None:
        pass  # a binary: nothing to prepare

    def __init__(self, binary: str | None = None, launcher: str | None = None):
        self.profile = Profile(binary, launcher)

    def check(self) -> None:
        self.profile.check()

    version_runs_a_program = True
    """Its version is asked of the binary, by running it: read-only commands do not ask."""

    def version(self) -> str:
        return binary_version(str(self.profile.executable()))

    def program(self) -> str:
        """What a run of this engine executes (said before a campaign runs it)."""
        return shlex.join([*self.profile.launcher_argv, str(self.profile.executable())])

    def provenance(self) -> dict:
        return {"liggghts_version": self.version(), "liggghts_binary": str(self.profile.executable()),
                "liggghts_launcher": self.profile.launcher_argv}

    def inputs_digest(self, setup: Setup) -> str:
        """Hash of the rendered deck and meshes, comments and blank lines left out."""
        return inputs_digest(deck.render(setup))

    def run(self, setup: Setup, run_dir: RunDir, progress: ProgressFn | None = None, stop=None,
            frames=None) -> EngineOutput:
        """``stop``: a :class:`~pdsim.analysis.adaptive.StopRule`; the drive then goes in chunks of whole
        periods and ends where the rule says (:class:`Chunks`). ``frames``: a
        :class:`~pdsim.rundir.frames.Recorder`; LIGGGHTS dumps the spheres on its steps."""
        cmd = self.profile.argv(deck.DECK_NAME, run_dir.log.name)
        setup = build.without_settling_if_empty(setup)
        chunks = None if stop is None else Chunks(setup, run_dir, stop)
        schedule = None if frames is None else frames.schedule
        if setup.settle_auto:
            settle = Settle(setup, run_dir, frames, chunks)
            run_dir.prepare(deck.render(setup, part="head"))  # the drive goes in the tail, once settled
        else:
            settle = None
            run_dir.prepare(deck.render(setup, schedule, None if chunks is None else chunks.first_steps,
                                        measure=True))
        try:
            wall = execute(run_dir, setup.time.total_steps, progress, cmd, self.profile.environment(), chunks, settle)
            if settle is not None:
                setup = settle.setup
            series = read_series(run_dir, setup, None if chunks is None else chunks.samples)
            if frames is not None:
                read_frames(run_dir, frames, None if chunks is None else chunks.last_step)
        except (RunFailed, ReadError) as err:
            if disk_full(run_dir.path):
                # LIGGGHTS does not say why its output stopped: a full disk is the likeliest, and ours to name
                raise OSError(errno.ENOSPC, "No space left on device: LIGGGHTS could not write its output "
                              f"(the run directory is kept; {err})", str(run_dir.path)) from err
            raise
        except OSError as err:  # pdsim's own copy of the screen output, on the same disk
            if err.filename is None:
                err.filename = str(run_dir.stdout)
            raise
        loops = [s for s, _ in loop_times(run_dir)]
        # settling, then the drive (an adaptive drive's chunks summed), as the native engine has them
        return EngineOutput(series, wall, {"loop_s": loops[:1] + ([sum(loops[1:])] if loops[1:] else [])})


class Settle:
    """An automatic settling (``settle_s = "auto"``) in windows of :data:`pdsim.model.settling.CHECK_S`: the deck
    prints the bed's state after each (:func:`~pdsim.engines.liggghts.deck.settle_line`) and reads on from its
    standard input; :meth:`answer` sends the next window, or, once the bed has settled (or at the cap), the
    rest of the deck, rendered with the settling measured (:func:`pdsim.model.build.settled`)."""

    def __init__(self, setup: Setup, run_dir: RunDir, frames=None, chunks: "Chunks | None" = None):
        self.setup, self.run_dir, self.frames, self.chunks = setup, run_dir, frames, chunks
        self.every = settling.check_steps(setup.time.steps_per_sample, setup.time.dt_s)
        self.watch = settling.Watch(self.every * setup.time.dt_s)
        self.lines: list = []
        self.done = 0
        self.settled = False

    def answer(self, fields: list[str]) -> tuple[str, bool]:
        """What to send after a window ended with ``fields``, and whether to close the input after it."""
        if self.settled:
            raise ReadError(self.run_dir.stdout, "a settling line after the drive was sent")
        cap = self.setup.time.settle_steps
        try:
            step = int(float(fields[0]))
        except (IndexError, ValueError) as err:
            raise ReadError(self.run_dir.stdout, f"malformed settling line {fields!r}") from err
        expected = min(self.done + self.every, cap)
        if step != expected:
            raise ReadError(self.run_dir.stdout, f"a window of settling ended at step {step}, expected {expected}")
        self.done = step
        self.lines.append((deck.SETTLE_MARKER, fields))
        bed = settle_measure(self.lines, self.setup, self.run_dir.stdout)
        if not self.watch.add(bed) and step < cap:
            return deck.next_settle_chunk(min(self.every, cap - step)), False
        self.settled = True
        self.setup = build.settled(self.setup, {"settle_steps": step + build.lid_placing_steps(self.setup)})
        if self.frames is not None:
            self.frames.start_at(self.setup.time)
        if self.chunks is not None:
            self.chunks.setup = self.setup
        tail = deck.render(self.setup, None if self.frames is None else self.frames.schedule,
                           None if self.chunks is None else self.chunks.first_steps, part="tail")[deck.DECK_NAME]
        return tail, self.chunks is None

    def note(self, close: bool) -> str:
        if not self.settled:
            return f"pdsim: settling, {self.done} steps: on"
        return f"pdsim: settled at step {self.done}: the drive" + (" (input closed)" if close else "")


class Chunks:
    """An adaptive run's drive in chunks of whole periods: after each, the samples so far go to the stop
    rule, which says whether to stop or how far to go on, as for the native engine. The deck runs the
    first chunk and then reads LIGGGHTS commands from its standard input: :meth:`answer` is what to send
    on each chunk's marker, None to close the input and let the deck finish."""

    def __init__(self, setup: Setup, run_dir: RunDir, stop):
        self.setup, self.run_dir, self.stop = setup, run_dir, stop
        self.goal = min(stop.first_periods, setup.time.drive_periods)
        self.done = 0
        """Drive periods run so far."""

    @property
    def first_steps(self) -> int:
        return self.goal * self.setup.time.steps_per_period

    @property
    def samples(self) -> int:
        return self.done * self.setup.time.samples_per_period

    @property
    def last_step(self) -> int:
        """The step the drive has reached."""
        return self.setup.time.settle_steps + self.done * self.setup.time.steps_per_period

    def answer(self, fields: list[str]) -> str | None:
        grid = self.setup.time
        try:
            step = int(fields[0])
        except (IndexError, ValueError) as err:
            raise ReadError(self.run_dir.stdout, f"malformed chunk line {fields!r}") from err
        expected = grid.settle_steps + self.goal * grid.steps_per_period
        if step != expected:
            raise ReadError(self.run_dir.stdout, f"a chunk ended at step {step}, expected {expected}")
        self.done = self.goal
        if self.goal >= grid.drive_periods:
            return None
        asked = self.stop(read_series(self.run_dir, self.setup, self.samples))
        if asked is None:
            return None
        self.goal = min(max(asked, self.goal + 1), grid.drive_periods)
        return deck.next_chunk((self.goal - self.done) * grid.steps_per_period,
                               audit=deck.auditing(self.setup, True) is not None)

    def note(self, answer: str | None) -> str:
        return f"pdsim: {self.done} drive periods: " + ("stop" if answer is None else f"on to {self.goal}")


FULL_BELOW_BYTES = 1 << 20
"""Free space below which a failed run is taken to have filled its disk."""


def disk_full(path: Path) -> bool:
    """Whether the file system of ``path`` has (almost) no space left for an unprivileged writer."""
    try:
        stats = os.statvfs(path)
    except OSError:
        return False
    return stats.f_bavail * stats.f_frsize < FULL_BELOW_BYTES


UNDIGESTED = ("processors",)
"""Deck commands left out of the digest: how the domain is cut among MPI processes decides, like the
launcher, only the order of floating-point sums, not the model (and serially it is no cut at all)."""


def inputs_digest(files: dict[str, str]) -> str:
    """SHA-256 of deck files without LIGGGHTS comments (``#`` to the end of a line), blank lines and
    the :data:`UNDIGESTED` commands.

    The deck has no '#' inside quotes, so cutting at the first '#' is exact here.
    """
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode() + b"\0")
        for line in files[name].splitlines():
            text = line.partition("#")[0].strip()
            if text and text.split()[0] not in UNDIGESTED:
                h.update(" ".join(text.split()).encode() + b"\n")
    return h.hexdigest()[:16]


def execute(run_dir: RunDir, total_steps: int, progress: ProgressFn | None, cmd: list[str],
            env: dict | None = None, chunks: Chunks | None = None, settle: Settle | None = None) -> float:
    """Run ``cmd`` (LIGGGHTS on ``run_dir``'s deck) in ``run_dir``; return the wall time in seconds.

    ``env``: the process's environment (None: pdsim's own). ``chunks``: an adaptive deck's, fed its
    next chunks on the standard input as it asks (:class:`Chunks`); ``settle``: an automatic settling's
    deck, fed its windows and then its drive (:class:`Settle`).

    LIGGGHTS runs in its own process group, so an interrupt stops it and any
    MPI helpers it started; the run directory is kept either way.
    """
    log.info("launching %s in %s", shlex.join(cmd), run_dir.path)
    start = time.monotonic()
    with open(run_dir.stdout, "w") as screen:
        proc = subprocess.Popen(
            cmd,
            cwd=run_dir.path,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL if chunks is None and settle is None else subprocess.PIPE,
            env=env,
            text=True,
            encoding="utf-8",
            errors="replace",
            bufsize=1,
            start_new_session=True,  # its own process group: a Ctrl-C at the terminal reaches pdsim only
            preexec_fn=kill_with_parent,  # and it dies with pdsim, however pdsim dies
        )
        with _live_lock:
            _live.add(proc)
        try:
            for line in proc.stdout:
                screen.write(line)
                if settle is not None and line.startswith(deck.SETTLE_MARKER + " "):
                    screen.flush()
                    text, close = settle.answer(line.split()[1:])
                    screen.write(settle.note(close) + "\n")
                    _send(proc, text)
                    if close:
                        _send(proc, None)
                    continue
                if chunks is not None and line.startswith(deck.CHUNK_MARKER + " "):
                    screen.flush()
                    answer = chunks.answer(line.split()[1:])
                    screen.write(chunks.note(answer) + "\n")
                    _send(proc, answer)
                    continue
                match = _THERMO.match(line)
                if match:
                    screen.flush()  # so that stdout.txt can be followed while the run goes on
                    if progress is not None:
                        progress(int(match.group(1)), total_steps, time.monotonic() - start)
            proc.wait()
        except BaseException as stop:
            _stop(proc)
            screen.write(f"\npdsim: LIGGGHTS was stopped ({type(stop).__name__}: {stop}) before the end\n")
            raise
        finally:
            with _live_lock:
                _live.discard(proc)
            proc.stdout.close()
            if proc.stdin is not None and not proc.stdin.closed:
                try:
                    proc.stdin.close()
                except BrokenPipeError:
                    pass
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


def _send(proc: subprocess.Popen, answer: str | None) -> None:
    """The next chunk to an adaptive deck, or the end of its input (it then finishes). A LIGGGHTS that
    has died cannot read: its exit status and log say why, below."""
    try:
        if answer is None:
            proc.stdin.close()
        else:
            proc.stdin.write(answer)
            proc.stdin.flush()
    except BrokenPipeError:
        pass


def stop_all() -> None:
    """Stop every LIGGGHTS this process is running (from any thread): their runs then fail as stopped."""
    with _live_lock:
        procs = list(_live)
    for proc in procs:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass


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
