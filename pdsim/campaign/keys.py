"""A run's identity: the hash of its normalised state point, as in signac.

The state point is the run's full configuration (``RunConfig.to_dict()``)
together with the digest of the deck templates and the engine's name and
version. Numbers are normalised to floats before hashing, so ``160`` and
``160.0`` are the same run; keys are sorted and the JSON is compact, so the
key does not depend on the order or spelling of the campaign file.

Every field of RunConfig is hashed, defaults included: a changed default or a
new field gives new keys (the runs are redone) rather than silently reusing
runs made with other parameters.
"""

from __future__ import annotations

import hashlib
import json
from functools import lru_cache

from ..config import RunConfig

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


def state_point(config: RunConfig, template_digest: str, engine_version: str) -> dict:
    """Everything that defines a run, normalised: what ``state.json`` holds and the key hashes."""
    return normalise(
        {
            "config": config.to_dict(),
            "template_digest": template_digest,
            "engine": config.engine,
            "engine_version": engine_version,
        }
    )


def run_key(state: dict) -> str:
    return hashlib.sha256(canonical_json(normalise(state)).encode()).hexdigest()[:KEY_LENGTH]


@lru_cache(maxsize=None)
def engine_version(engine: str) -> str:
    """The version string that goes into the key of a run of ``engine`` (asked once per process)."""
    if engine == "liggghts":
        from .. import liggghts

        return liggghts.version()
    if engine == "native":
        return f"pdsim-native {native_digest()}; numba {numba_version()}"
    raise ValueError(f"unknown engine {engine!r}")


def native_digest() -> str:
    """Hash of the native engine's source: its code is to it what the deck templates are to LIGGGHTS."""
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent / "native"
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:KEY_LENGTH]


def numba_version() -> str:
    from importlib import metadata

    try:
        return metadata.version("numba")
    except metadata.PackageNotFoundError:
        return "not installed"
