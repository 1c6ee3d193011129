"""Reading the files users bring: only regular files, only what fits in memory, and one clear error
(naming the file and what is wrong) for each kind of file, never a traceback.

A FIFO given as a file would make a read wait forever for a writer, a device (``/dev/zero``) never
ends, a directory is no file at all: each is refused when it is opened, before a byte is read. The
file is opened non-blocking, so that even opening a FIFO returns at once.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from pdsim.errors import DamagedFile

MAX_TEXT_BYTES = 256 * 2**20
"""The largest text file (TOML, JSON, CSV, a dump) read whole: far above any pdsim writes or a user
writes by hand, far below what would take the machine's memory."""


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def open_regular(path: Path, error: type[DamagedFile] = DamagedFile) -> int:
    """A file descriptor of the regular file ``path`` (blocking again once opened); ``error(path,
    reason)`` if it is missing, unreadable or not a regular file."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except FileNotFoundError:
        raise error(path, "no such file") from None
    except OSError as err:
        raise error(path, f"cannot open it ({err.strerror or err})") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise error(path, f"is {_kind(mode)}, not a regular file")
    os.set_blocking(fd, True)
    return fd


def check_regular(path: Path, error: type[DamagedFile] = DamagedFile) -> Path:
    """``path``, checked to be a readable regular file, for a library that opens it itself."""
    os.close(open_regular(path, error))
    return Path(path)


def read_bytes(path: Path, error: type[DamagedFile] = DamagedFile, limit: int = MAX_TEXT_BYTES) -> bytes:
    """The contents of the regular file ``path``, refused above ``limit`` bytes."""
    fd = open_regular(path, error)
    try:
        size = os.fstat(fd).st_size
        if size > limit:
            raise error(path, f"is {size / 2**20:.0f} MiB, more than the {limit / 2**20:.0f} MiB such a file "
                        "can be; is it the right file?")
        with os.fdopen(fd, "rb", closefd=False) as handle:
            # in pieces no larger than the file: a read's buffer is allocated at the size asked for, and
            # the limit (or one far above it) would take that much memory for a small file
            chunks, total = [], 0
            while total <= limit:
                chunk = handle.read(min(limit + 1 - total, max(size, 2**16)))
                if not chunk:
                    break
                chunks.append(chunk)
                total += len(chunk)
            data = b"".join(chunks)
    except OSError as err:
        raise error(path, f"cannot read it ({err.strerror or err})") from None
    finally:
        os.close(fd)
    if len(data) > limit:
        raise error(path, f"is more than the {limit / 2**20:.0f} MiB such a file can be")
    return data


def read_text(path: Path, error: type[DamagedFile] = DamagedFile, limit: int = MAX_TEXT_BYTES) -> str:
    """:func:`read_bytes` as UTF-8 text; a file that is not text is refused."""
    try:
        return read_bytes(path, error, limit).decode("utf-8")
    except UnicodeDecodeError as err:
        raise error(path, f"is not UTF-8 text (byte {err.start}); is it the right file?") from None


def read_toml(path: Path, error: type[DamagedFile] = DamagedFile) -> dict:
    """A TOML file as a table: the one TOML reader of pdsim's inputs."""
    import tomllib

    text = read_text(path, error)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise error(path, f"is not valid TOML ({err})") from None
    except RecursionError:
        raise error(path, "is nested too deeply to be one of pdsim's files") from None


def toml_value(text: str):
    """The value a TOML value's text spells (``0.002``, ``[1, 2]``, ``"q1d"``, ``true``), as a command line
    gives one: read by the same reader as the files. ValueError if the text is none."""
    import tomllib

    return tomllib.loads(f"v = {text}")["v"]  # a TOMLDecodeError is a ValueError


def toml_text(table: dict) -> str:
    """``table`` as the text of a TOML file: the one TOML writer of the files pdsim writes (with
    :func:`pdsim.rundir.layout.atomic_write_text`), read back by :func:`read_toml` as the same table. A
    None, which TOML cannot hold, is left out, as a field left unset."""
    import tomli_w

    return tomli_w.dumps(_without_none(table))


def _without_none(value):
    if isinstance(value, dict):
        return {k: _without_none(v) for k, v in value.items() if v is not None}
    if isinstance(value, (list, tuple)):
        return [_without_none(v) for v in value]
    return value


def read_json(path: Path, error: type[DamagedFile] = DamagedFile):
    """A JSON file's value (NaN and Infinity read as Python writes them: the reader checks its numbers)."""
    import json

    text = read_text(path, error)
    try:
        return json.loads(text)
    except RecursionError:
        raise error(path, "is nested too deeply to be one of pdsim's files") from None
    except ValueError as err:
        raise error(path, f"is not valid JSON ({err})") from None
