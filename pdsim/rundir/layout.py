"""The layout of a run directory, the same for every engine, and atomic writes.

    <run>/config.json        the full parameters (written first)
    <run>/in.pdsim, *.stl    the rendered deck (LIGGGHTS engine)
    <run>/log.liggghts       LIGGGHTS's log;  <run>/stdout.txt its screen output
    <run>/samples.txt        LIGGGHTS's raw samples (its fix print)
    <run>/native.log         the native engine's account of the run
    <run>/timeseries.npz     the time series, the same for every engine
    <run>/periods.npz        the fundamentals of F and gamma in every period (the error analysis)
    <run>/result.json        the analysis, written last: its presence marks a finished run
    <run>/dump/              particle output for ParaView and OVITO (``--dump-every``; :mod:`pdsim.rundir.dump`)
    <run>/.pdsim-run         written first: this directory is pdsim's (see :meth:`RunDir.claim`)
    <run>/.lock              held (flock) by the process running it: one run per directory at a time

Every file pdsim writes goes through a temporary file and a rename, so a
killed run never leaves a half-written file under a final name.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import shutil
import tempfile
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from pdsim.errors import PdsimError


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename: all of it or nothing.

    An OSError (a full disk, a read-only file system) names ``path`` and leaves no temporary file.
    """
    atomic_write(path, lambda handle: handle.write(data))


def atomic_write(path: Path, write) -> None:
    """:func:`atomic_write_bytes` for a writer: ``write(handle)`` writes the contents into the open
    temporary file, so a large file need not be held in memory first."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as err:
        raise OSError(err.errno, err.strerror, str(err.filename or path)) from err
    try:
        os.fchmod(fd, 0o644)  # mkstemp makes files private; results are for others on the machine too
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException as err:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(err, OSError) and not err.filename:
            raise OSError(err.errno, err.strerror, str(path)) from err
        raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def append_line(path: Path, line: str) -> None:
    """``line`` (ending in a newline) at the end of ``path``, made if missing, in one O_APPEND write, so that
    lines written at once by several processes never interleave."""
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line.encode())
    finally:
        os.close(fd)


def tail_of(path: Path, lines: int = 25) -> str:
    """The last ``lines`` lines of a text file, for a message ("" when it cannot be read)."""
    try:
        return "\n".join(Path(path).read_text(errors="replace").splitlines()[-lines:])
    except OSError:
        return ""


def publish_new(path: Path, data: bytes, what: str) -> None:
    """Write ``data`` to ``path`` all at once, only if nothing is there: the temporary file is linked to its
    name, which fails if another process made it meanwhile (O_EXCL for a rename), and a symbolic link at
    the name is never followed. ``what``: how the refusal names the option (``--out``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o644)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        try:
            os.link(tmp, path, follow_symlinks=False)
        except FileExistsError:
            raise WorkdirRefused(f"{what} {path} exists (another process wrote it meanwhile, or it was there "
                                 "already); give --overwrite to replace it") from None
    finally:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass


def write_json(path: Path, data) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


MARKER = ".pdsim-run"
"""Marks a directory as pdsim's; below its first line, the names of the input files an engine wrote
there (each engine names its own inputs), so that an overwrite or a rerun removes exactly those."""
RAW_DUMP = "frames.liggghts"
"""LIGGGHTS's own particle dump (``--dump-every``), read and rewritten into ``dump/`` by :mod:`pdsim.rundir.dump`."""
OUTPUTS = ("log.liggghts", "stdout.txt", "samples.txt", "native.log", "log.cite", RAW_DUMP, "timeseries.npz",
           "periods.npz", "result.json", "dump", ".dump.tmp")
"""Everything a run writes after its configuration: removed before an engine starts, so that nothing
of an earlier attempt can be read back as this run's."""
OUTPUT_PATTERNS = ("restart_forced_liggghts_*.data",)
"""Outputs named by the engine as it goes: LIGGGHTS writes a restart file when a signal stops it."""
EARLIER_INPUTS = ("in.pdsim", "floor.stl", "walls.stl")
"""Inputs of run directories made before their marker listed them (the LIGGGHTS deck and meshes)."""


def own_files(path: Path) -> tuple[str, ...]:
    """The one list of what pdsim wrote in the run directory ``path``: its configuration, the inputs
    its marker lists, and :data:`OUTPUTS`. ``--overwrite`` removes these and nothing else."""
    return ("config.json", *recorded_inputs(path), *OUTPUTS, *patterned_outputs(path))


def patterned_outputs(path: Path) -> tuple[str, ...]:
    """The files of ``path`` that match :data:`OUTPUT_PATTERNS`."""
    path = Path(path)
    return tuple(sorted({p.name for pattern in OUTPUT_PATTERNS for p in path.glob(pattern)})) if path.is_dir() else ()


def recorded_inputs(path: Path) -> tuple[str, ...]:
    try:
        lines = (Path(path) / MARKER).read_text().splitlines()[1:]
    except OSError:
        return ()
    names = tuple(n for n in (line.strip() for line in lines) if n and "/" not in n and n not in (".", ".."))
    return names or EARLIER_INPUTS


ARRAYS = {"timeseries.npz": ("header.npy",), "periods.npz": ("force.npy", "accel.npy")}
"""The archives a finished run holds and the arrays each must contain."""


def damaged_archive(path: Path) -> str:
    """Why the archive at ``path`` is not whole ('' if it is): missing, not a zip archive (truncated or
    emptied: its directory is at its end), or without its arrays. Reads only the archive's directory."""
    import zipfile

    path = Path(path)
    if not path.is_file():
        return f"{path.name} is missing"
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
    except (zipfile.BadZipFile, OSError, ValueError) as err:
        return f"{path.name} is damaged ({err})"
    lacking = [n for n in ARRAYS.get(path.name, ()) if n not in names]
    return f"{path.name} is damaged (no {', '.join(lacking)})" if lacking else ""


class WorkdirRefused(PdsimError):
    """The run directory cannot be used as asked (bad input: nothing was launched)."""


LOCK = ".lock"
"""Held with flock by the process running in the directory. The kernel releases it when its holder
dies, even by SIGKILL, so a killed run never stays 'running'."""

_held: dict[str, tuple[int, int, int]] = {}
"""Locks this process holds: path -> (file descriptor, depth, holding thread). Re-entrant within a
thread, so that a campaign worker holding its run's directory can call :func:`pdsim.run.simulate`,
which takes it too; another thread of the process is refused, as another process is."""
_held_guard = threading.Lock()


def _open_lock(path: Path, flags: int) -> int:
    try:
        return os.open(Path(path) / LOCK, flags | os.O_NOFOLLOW, 0o644)
    except OSError as err:
        if err.errno == errno.ELOOP:
            raise WorkdirRefused(f"{Path(path) / LOCK} is a symbolic link; pdsim does not follow it "
                                 "(remove it)") from None
        raise


@contextmanager
def hold(path: Path):
    """Hold the directory's lock for the body; yields False (and holds nothing) if another process, or
    another thread of this one, holds it. The lock file is opened without following a symbolic link
    (one could point anywhere)."""
    key = str(Path(path).resolve())
    me = threading.get_ident()
    with _held_guard:
        entry = _held.get(key)
        if entry is not None and entry[2] == me:
            _held[key] = (entry[0], entry[1] + 1, me)
    if entry is not None:
        if entry[2] != me:
            yield False
            return
        try:
            yield True
        finally:
            with _held_guard:
                fd, depth, _ = _held[key]
                _held[key] = (fd, depth - 1, me)
        return
    Path(path).mkdir(parents=True, exist_ok=True)
    fd = _open_lock(path, os.O_RDWR | os.O_CREAT)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            yield False
            return
        with _held_guard:
            _held[key] = (fd, 1, me)
        try:
            yield True
        finally:
            with _held_guard:
                del _held[key]
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def _held_here(path: Path) -> bool:
    """Whether this thread holds the directory's lock."""
    entry = _held.get(str(Path(path).resolve()))
    return entry is not None and entry[2] == threading.get_ident()


def is_held(path: Path) -> bool:
    """Whether some process (this one included) holds the directory's lock. Writes nothing and creates
    nothing, so it works on read-only storage."""
    if str(Path(path).resolve()) in _held:
        return True
    try:
        fd = _open_lock(path, os.O_RDONLY)
    except (FileNotFoundError, NotADirectoryError, WorkdirRefused):
        return False
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    finally:
        os.close(fd)


def _entries_if_ours(path: Path, flag: str, known: tuple[str, ...] = ()) -> list[str]:
    """The names in ``path`` (not its lock, which whoever holds the directory makes before claiming it);
    refuses a file, and a non-empty directory that is neither marked as pdsim's nor holds one of
    ``known``: pdsim never writes among, or deletes, files it did not write."""
    if path.exists() and not path.is_dir():
        raise WorkdirRefused(f"{flag} {path} is a file, not a directory")
    entries = sorted(p.name for p in path.iterdir() if p.name != LOCK) if path.is_dir() else []
    if entries and MARKER not in entries and not any(name in entries for name in known):
        shown = ", ".join(entries[:4]) + (", ..." if len(entries) > 4 else "")
        raise WorkdirRefused(f"{flag} {path} is not empty ({shown}) and is not a pdsim directory; give a new "
                             "or empty directory (pdsim never writes among or deletes files it did not write)")
    return entries


def claim_directory(path: Path, finished: str, overwrite: bool, own: tuple[str, ...],
                    flag: str = "--workdir", how_to_overwrite: str = "give --overwrite") -> None:
    """Make ``path`` pdsim's, or refuse, before anything is written or launched.

    A new or empty directory is taken and marked. A directory pdsim marked before is taken
    again if what it holds did not finish; a finished one (its ``finished`` file exists) only
    with ``overwrite``, which removes ``own_files`` and nothing else. A file, a directory another
    process is running, or a directory of someone else's files is refused. ``own``: the names
    pdsim wrote there.
    """
    path = Path(path)
    if MARKER in _entries_if_ours(path, flag) and is_held(path) and not _held_here(path):
        raise WorkdirRefused(f"{flag} {path} is being run by another pdsim process; wait for it to finish, "
                             "or use another directory")
    done = path / finished
    if done.exists():
        if not overwrite:
            when = datetime.fromtimestamp(done.stat().st_mtime, timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
            raise WorkdirRefused(f"{flag} {path} holds a finished result ({finished} of {when}); "
                                 f"{how_to_overwrite} to replace it, or use another directory")
        for name in own:
            _remove(path / name)
    mark(path)


KNOWN_AS_PDSIMS = ("runs", "events.jsonl")
"""What a campaign's output held before its directory was marked: such a directory is pdsim's."""


def claim_parent(path: Path, flag: str) -> None:
    """Make ``path`` pdsim's to hold run directories (the seeds of ``--seeds``, a campaign's output), or
    refuse before anything is written: a new or empty directory is taken and marked; one pdsim marked,
    or a campaign output made before marks, is taken again; a directory of someone else's files is
    refused."""
    _entries_if_ours(Path(path), flag, KNOWN_AS_PDSIMS)
    mark(path)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


MARK = "this directory is pdsim's\n"


def refuse_finished(out: Path, names, overwrite: bool, flag: str = "--out") -> None:
    """A finished output (a report, a figure, a prediction) is never replaced unless asked, as a finished
    run is not; whatever wrote it."""
    if overwrite:
        return
    for name in names:
        path = Path(out) / name
        if os.path.lexists(path):
            when = datetime.fromtimestamp(path.lstat().st_mtime, timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
            raise WorkdirRefused(f"{flag} {out} holds {name} of {when}; give --overwrite to replace it, or "
                                 "another directory")


@contextmanager
def claim_output(path: Path, flag: str, names: tuple[str, ...], overwrite: bool, known: tuple[str, ...] = (),
                 resumes: bool = False):
    """Hold the output directory ``path`` of one command (a prediction, a report, a bundle, an optimiser's
    study) for the body, or refuse before anything is written.

    A second pdsim writing into the same directory is refused: the directory itself is locked (flock
    on the directory, so nothing is added to it; the kernel releases it when its holder dies). Any of
    ``names``, the files the command writes, already there is refused unless ``overwrite``, whoever
    wrote it; for a command that ``resumes`` (an optimiser), only in a directory that is not pdsim's
    (not marked, holding none of ``known``). Other files are left alone. A new or empty directory is
    marked as pdsim's."""
    path = Path(path)
    if os.path.lexists(path) and not path.is_dir():
        raise WorkdirRefused(f"{flag} {path} is a file, not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    except OSError as err:
        raise OSError(err.errno, err.strerror, str(path)) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise WorkdirRefused(f"{flag} {path} is being written by another pdsim process; wait for it to "
                                 "finish, or give another directory") from None
        entries = sorted(p.name for p in path.iterdir())
        ours = MARKER in entries or any(name in entries for name in known)
        if not (resumes and ours):
            refuse_finished(path, names, overwrite, flag)
        if not entries:
            mark(path)
        yield path
    finally:
        os.close(fd)


def mark(path: Path, inputs: tuple[str, ...] | None = None) -> None:
    """Create the directory if needed and mark it as pdsim's; ``inputs``: the engine's input files
    it now holds (recorded in the marker)."""
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    if inputs is not None:
        atomic_write_text(path / MARKER, MARK + "".join(f"{name}\n" for name in inputs))
    elif not (path / MARKER).exists():
        atomic_write_text(path / MARKER, MARK)


@dataclass(frozen=True)
class RunDir:
    """Paths inside one run directory."""

    path: Path

    def __post_init__(self):
        object.__setattr__(self, "path", Path(self.path).resolve())

    @property
    def config(self) -> Path:
        return self.path / "config.json"

    @property
    def log(self) -> Path:
        return self.path / "log.liggghts"

    @property
    def stdout(self) -> Path:
        return self.path / "stdout.txt"

    @property
    def samples(self) -> Path:
        return self.path / "samples.txt"

    @property
    def native_log(self) -> Path:
        return self.path / "native.log"

    @property
    def timeseries(self) -> Path:
        return self.path / "timeseries.npz"

    @property
    def periods(self) -> Path:
        return self.path / "periods.npz"

    @property
    def dump(self) -> Path:
        return self.path / "dump"

    @property
    def dump_work(self) -> Path:
        """Where the particle output is assembled before it is renamed to :attr:`dump`."""
        return self.path / ".dump.tmp"

    @property
    def raw_dump(self) -> Path:
        return self.path / RAW_DUMP

    @property
    def result(self) -> Path:
        return self.path / "result.json"

    @property
    def marker(self) -> Path:
        return self.path / MARKER

    def claim(self, overwrite: bool = False, flag: str = "--workdir", how_to_overwrite: str = "give --overwrite"
              ) -> None:
        """Make this directory the run's, or refuse (see :func:`claim_directory`); ``flag`` and
        ``how_to_overwrite`` say it in the caller's words (the command line's, or Python's)."""
        claim_directory(self.path, self.result.name, overwrite, own_files(self.path), flag, how_to_overwrite)

    def mark(self) -> None:
        """Mark this directory as pdsim's (for directories pdsim made itself, such as a campaign's)."""
        mark(self.path)

    def prepare(self, files: dict[str, str]) -> None:
        """Create the directory and write the input files; clear outputs of an earlier attempt.

        Stale outputs are removed so that nothing from a previous, possibly
        different run can be read back as this run's.
        """
        # an earlier attempt's outputs, and its engine's inputs (another engine's, perhaps), would sit
        # beside this run's result
        for name in (*recorded_inputs(self.path), *OUTPUTS, *patterned_outputs(self.path)):
            _remove(self.path / name)
        mark(self.path, tuple(files))
        for name, text in files.items():
            atomic_write_text(self.path / name, text)

    def tail(self, lines: int = 25) -> str:
        """Last lines of the engine's screen output (or log), for error messages."""
        for candidate in (self.stdout, self.log, self.native_log):
            if candidate.exists():
                return tail_of(candidate, lines)
        return ""
