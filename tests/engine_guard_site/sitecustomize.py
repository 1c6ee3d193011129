"""Guards a Python process a test started (tests/engine_guard.py): on this directory's way onto the
``PYTHONPATH`` of every process a test that may not launch an engine starts, with ``$PDSIM_ENGINE_GUARD``
naming the test's report file."""

import importlib.machinery
import importlib.util
import os
import sys
from pathlib import Path


def _load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


_here = Path(__file__).resolve().parent
if os.environ.get("PDSIM_ENGINE_GUARD"):
    _guard = _load("_pdsim_engine_guard", _here.parent / "engine_guard.py")
    _guard.install()
    _guard.forbid(os.environ["PDSIM_ENGINE_GUARD"])

# the sitecustomize this one hides, if the interpreter has one
_other = importlib.machinery.PathFinder.find_spec(
    "sitecustomize", [p for p in sys.path if p and Path(p).resolve() != _here])
if _other is not None and _other.origin:
    _load("_pdsim_shadowed_sitecustomize", Path(_other.origin))
