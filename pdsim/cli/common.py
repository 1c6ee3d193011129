"""What every command shares: exit statuses, argparse types, where output goes."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from pdsim.errors import ConfigError

EXIT_BAD_INPUT, EXIT_NO_ENGINE, EXIT_FAILED, EXIT_INVALID, EXIT_IO = 2, 3, 4, 5, 7
EXIT_INTERRUPTED, EXIT_BROKEN_PIPE = 130, 141
"""Every status a command returns is one of these, of ``campaign``'s and ``crossval``'s, or 128 + a
signal's number (:class:`pdsim.signals.Terminated`); docs/cli.md's table lists them all
(tests/cli/test_exit_statuses.py)."""


OWN_PROCESS = False
"""True in the ``pdsim`` program (:func:`pdsim.cli.main.program`), whose process ends with its command."""


def long_lived() -> None:
    """The objects made so far (imports, loaded kernels) last as long as the process: leave them out of the
    garbage collector's passes, whose full passes walk every object, numba's type system's among them
    (0.1-0.2 s of CPU in a 15-sphere run of 2 s). Only in pdsim's own process: a caller's, a test's,
    keeps collecting what it made."""
    if OWN_PROCESS:
        import gc

        gc.freeze()


def whole(text: str) -> int:
    """An argparse type: a whole number (argparse's own message names the option)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None


def writable_file(path: Path, flag: str) -> Path:
    """``path`` if a file can be written there (its directory exists and is writable), else bad input."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(flag, f"{path} is a directory; give a file name")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ConfigError(flag, f"the directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise ConfigError(flag, f"the directory {parent} is not writable")
    return path


def human(as_json: bool):
    """Where text for people goes: stdout, or stderr when stdout carries JSON (``--json``), so that
    ``pdsim ... --json | python -m json.tool`` reads nothing but the record."""
    return sys.stderr if as_json else sys.stdout


def say(text: str) -> None:
    """A note for people while something takes time (stderr, so that it never mixes with results)."""
    print(f"pdsim: {text}", file=sys.stderr, flush=True)


def emit_json(record) -> None:
    """The machine-readable record: one JSON document, the only thing on stdout."""
    print(json.dumps(record, sort_keys=True), flush=True)
