"""A run's identity: the hash of its normalised state point, as in signac.

The state point is what decides the numbers a run computes: the run's full
configuration (``RunConfig.to_dict()``, defaults included), the engine's name
and version (asked of the binary or library itself), and the digest of what
the engine consumes for it (LIGGGHTS: the rendered deck and meshes without
comments; native: the kernel arguments and the kernels' code without comments
and docstrings). The bytes of pdsim's source files are not in it: a comment
or docstring edit keeps every finished run complete, while a changed
default, contact conversion, wall height or kernel re-keys exactly the runs
it changes.

Numbers are normalised to floats before hashing, so ``160`` and ``160.0``
are the same run; keys are sorted and the JSON is compact, so the key does
not depend on the order or spelling of the campaign file.
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

from pdsim import engines, model
from pdsim.model.config import RunConfig

KEY_LENGTH = 16
"""Hex digits kept of the SHA-256: 64 bits, no collision in any plausible campaign."""


def normalise(value):
    """JSON-ready copy with every number a float (-0.0 as 0.0) and tuples as lists."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, float)):
        return float(value) + 0.0
    if isinstance(value, dict):
        return {str(k): normalise(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [normalise(v) for v in value]
    raise TypeError(f"cannot normalise {type(value).__name__} {value!r} for a run key")


def canonical_json(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def state_point(config: RunConfig, engine: engines.Engine | None = None, run_programs: bool = True) -> dict:
    """Everything that defines a run, normalised: what ``state.json`` holds and the key hashes.

    ``run_programs=False``: an engine whose version only a program it runs can tell (LIGGGHTS) gets
    ``engine_version`` None (:func:`pdsim.campaign.runner.plan` then uses the recorded versions)."""
    engine = engine or engines.get(config.engine)
    version = engine.version() if run_programs else engines.version_without_running(engine)
    return normalise(
        {
            "config": config.to_dict(),
            "engine": engine.name,
            "engine_version": version,
            "inputs_digest": engine.inputs_digest(model.setup(config)),
        }
    )


def run_key(state: dict) -> str:
    state = dict(state)
    if isinstance(state.get("config"), dict):
        state["config"] = _by_content(state["config"])
    return hashlib.sha256(canonical_json(normalise(state)).encode()).hexdigest()[:KEY_LENGTH]


def _by_content(config: dict) -> dict:
    """``config`` with the files it names (a mesh cavity, initial positions) named by their content's hash
    instead of their path, so that a run's key is the same wherever the repository (or the user's file)
    lies, and changes with the file."""
    from pdsim.model.config import FILE_FIELDS

    out = config
    for table, field in FILE_FIELDS:
        inner = config.get(table)
        if not isinstance(inner, dict) or not isinstance(inner.get(field), str):
            continue
        out = {**out, table: {**inner, field: _content_of(Path(inner[field]).expanduser())}}
    return out


def _content_of(path) -> str:
    """A file's content hash, read once per state of the file (a campaign keys every run with it)."""
    try:
        stat = path.stat()
    except OSError:
        return "unreadable"  # a key that matches no run made with the file
    return _hashed(str(path), stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=32)
def _hashed(path: str, mtime_ns: int, size: int) -> str:
    try:
        return "sha256:" + hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return "unreadable"


SEED_FIELDS = ("seed",)
"""What tells independent replicas of one state point apart."""


def point_key(config: RunConfig, across: tuple[str, ...] = ()) -> str:
    """The one definition of a state point: the key of a run's normalised configuration without its
    seed (runs that differ in seed alone are replicas, pooled), and without the fields ``across``
    (``("engine",)``: the point two engines are compared at)."""
    data = {k: v for k, v in _by_content(config.to_dict()).items() if k not in (*SEED_FIELDS, *across)}
    return run_key(data)

