"""What produced a run: code version and commit, engine version, host, times, command.

``provenance.json`` in each run directory is written when the run starts
(status 'running') and rewritten when it ends ('complete', 'failed' or
'interrupted'). The campaign keeps one JSON line per event in
``<output>/events.jsonl`` (time, event, key, status, error, commit, dirty
flag), as signac-flow does.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from datetime import datetime, timezone
from functools import lru_cache
from pathlib import Path

from pdsim.rundir.layout import append_line
from pdsim.version import __version__

CODE_PATHS = ("pdsim", "templates", "pyproject.toml")
"""What 'dirty' looks at: the code and templates that make the numbers, not notes or outputs."""


def utc_now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def _git(root: Path, *args: str) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout if out.returncode == 0 else None


@lru_cache(maxsize=1)
def code_state() -> dict:
    """pdsim's version, git commit and whether its code differs from that commit (None outside git)."""
    root = Path(__file__).resolve().parent.parent.parent
    commit = _git(root, "rev-parse", "HEAD")
    status = _git(root, "status", "--porcelain", "--", *CODE_PATHS) if commit else None
    return {
        "pdsim_version": __version__,
        "git_commit": commit.strip() if commit else None,
        "git_dirty": bool(status.strip()) if status is not None else None,
    }


def started(state: dict, key: str, command: dict | None, engine) -> dict:
    """``command``: the campaign command that asked for the run, ``{"argv": [...], "cwd": ...}``;
    ``engine``: the engine that runs it (None if it could not be had), whose own account is recorded."""
    env = {k: v for k, v in os.environ.items() if k.startswith("PDSIM_")}
    return {
        "key": key,
        "status": "running",
        "engine": state["engine"],
        "engine_version": state["engine_version"],
        **(engine.provenance() if engine is not None else {}),
        "inputs_digest": state["inputs_digest"],
        **code_state(),
        "python": sys.version.split()[0],
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "cwd": os.getcwd(),
        "command": command,
        "process_command": sys.argv,
        "environment": env,
        "start_utc": utc_now(),
        "start_unix_s": time.time(),
    }


def ended(record: dict, status: str, error: str = "", log_tail: str = "", end_unix_s: float | None = None,
          **extra) -> dict:
    end = time.time() if end_unix_s is None else end_unix_s
    end_utc = datetime.fromtimestamp(end, timezone.utc).isoformat(timespec="milliseconds")
    out = dict(record, status=status, end_utc=end_utc, wall_s=end - record["start_unix_s"], **extra)
    if error:
        out["error"] = error
    if log_tail:
        out["log_tail"] = log_tail
    return out


def append_event(output_dir: Path, event: str, **fields) -> None:
    """One line in events.jsonl, written with a single O_APPEND write so concurrent lines never interleave."""
    state = code_state()
    line = json.dumps(
        {"time_utc": utc_now(), "event": event, **fields, "host": socket.gethostname(),
         "git_commit": state["git_commit"], "git_dirty": state["git_dirty"]},
        sort_keys=True,
    ) + "\n"
    output_dir = Path(output_dir)
    output_dir.mkdir(parents=True, exist_ok=True)
    append_line(output_dir / "events.jsonl", line)
