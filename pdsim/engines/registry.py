"""The registry of engines: the one place that knows their names.

An engine is anything with the :class:`Engine` interface (compare ASE's
calculators and their profiles): a name, an availability check with an
install hint, its version asked of the binary or library itself, the digest
of what it consumes, and ``run(setup, run_dir, progress)``. Adding an engine
is one new module and one line in :data:`_REGISTRY`; nothing else in pdsim
names an engine.
"""

from __future__ import annotations

import ast
import importlib
import os
from functools import lru_cache
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Protocol

from pdsim.errors import ConfigError
from pdsim.model.config import DEFAULT_ENGINE

_REGISTRY = {
    "liggghts": "pdsim.engines.liggghts.engine:LiggghtsEngine",
    "native": "pdsim.engines.native.engine:NativeEngine",
}
"""name -> 'module:class'; imported only when asked for (numba takes a second to import)."""

DEFAULT = DEFAULT_ENGINE
"""The reference engine (the first of :func:`names`): what a run uses unless told otherwise."""

ProgressFn = Callable[[int, int, float], None]
"""Called with (steps done, steps in all, wall seconds so far)."""


@dataclass(frozen=True)
class EngineOutput:
    """What a run of an engine hands back: the series, its wall time, and engine facts for the record."""

    series: "object"
    """The :class:`~pdsim.rundir.timeseries.TimeSeries` of the drive."""
    wall_s: float
    timings: dict = field(default_factory=dict)


class Engine(Protocol):
    name: str
    stops_early: bool
    """Whether ``run`` takes a ``stop`` rule and can end a run early (``target_error``)."""

    def stop_all(self) -> None:
        """Stop every run of this engine that this process has going (from any thread): they fail as stopped."""

    def warm_up(self, say=None, load: bool = True, configs=()) -> None:
        """Prepare what the first run would otherwise wait for (compiling); ``say(text)`` is told first
        when that takes long, so that nothing waits silently. ``load=False``: the runs go to other
        processes, so only make sure the compiled code exists, without loading it here. ``configs``:
        the runs to come, when what they need depends on them."""

    def check(self) -> None:
        """Raise :class:`~pdsim.errors.EngineNotFound` with an install hint if the engine cannot run here."""

    def version(self) -> str:
        """The engine's version, asked of the binary or library itself (part of a run's identity).

        An engine whose version is found by running a program says so with a class attribute
        ``version_runs_a_program = True`` and names it with ``program()``: commands that only inspect
        (campaign status, collect, the report) then never ask (:func:`version_without_running`)."""

    def provenance(self) -> dict:
        """What a run record should say about the engine (command line, library versions)."""

    def inputs_digest(self, setup) -> str:
        """Hash of what the engine consumes for ``setup``: equal digests compute the same numbers."""

    def run(self, setup, run_dir, progress: ProgressFn | None = None, stop=None, frames=None) -> EngineOutput:
        """Run ``setup`` in ``run_dir`` (a :class:`~pdsim.rundir.layout.RunDir`).

        ``frames``: a :class:`~pdsim.rundir.frames.Recorder`, handed the spheres on its schedule's steps
        (particle output); the run computes the same numbers with or without it.

        ``stop`` (engines that :attr:`stops_early` only): a :class:`~pdsim.analysis.adaptive.StopRule`. The engine
        hands it the series of the drive so far at ``stop.first_periods`` drive periods and then
        wherever it asks next, and ends the run at a period boundary when it says so.
        """


def names() -> tuple[str, ...]:
    """The engines' names, the reference first."""
    return tuple(_REGISTRY)


def validate_name(name: str) -> str:
    if name not in _REGISTRY:
        raise ConfigError("engine", f"unknown {name!r}; choose one of {', '.join(_REGISTRY)}")
    return name


def check_supported(config) -> None:
    """Refuse, as bad input naming the field, what ``config`` asks of its engine that the engine cannot do,
    or of this machine that it does not have (memory)."""
    from pdsim.model import resources

    validate_name(config.engine)
    resources.check_memory(config.n_particles)
    if config.adaptive and not engine_class(config.engine).stops_early:
        able = [n for n in names() if engine_class(n).stops_early]
        raise ConfigError("target_error", f"the {config.engine} engine runs to its end and cannot stop at a "
                          f"target error; use engine {' or '.join(able)}, or fixed periods")


def version_without_running(engine: Engine) -> str | None:
    """The engine's version if it can be told without running a program, else None."""
    if getattr(engine, "version_runs_a_program", False):
        return None
    return engine.version()


def program(engine: Engine) -> str | None:
    """The program a run of ``engine`` executes, if any."""
    describe = getattr(engine, "program", None)
    return describe() if describe is not None else None


def engine_class(name: str) -> type:
    module, _, cls = _REGISTRY[validate_name(name)].partition(":")
    try:
        return getattr(importlib.import_module(module), cls)
    except OSError as err:
        # a shared library the engine needs would not load (numba's LLVM under a low ulimit -v, most often):
        # a library that cannot be imported, not a file of the user's
        raise ImportError(f"the {name} engine cannot load: {err}") from err


_instances: dict[tuple, Engine] = {}


def get(name: str, **profile) -> Engine:
    """The engine called ``name``, one instance per profile per process (versions are asked once).

    ``profile``: engine-specific settings, e.g. ``binary`` and ``launcher`` for LIGGGHTS.
    """
    validate_name(name)
    key = (name, tuple(sorted((k, str(v)) for k, v in profile.items() if v is not None)))
    if key not in _instances:
        _instances[key] = engine_class(name)(**{k: v for k, v in profile.items() if v is not None})
    return _instances[key]


def code_digest(paths: list[Path]) -> str:
    """Hash of Python modules' syntax trees without docstrings: comments and docstrings do not count.

    What a module computes is its AST; a reworded comment or docstring leaves it
    unchanged, a changed operation or constant does not.
    """
    import hashlib

    h = hashlib.sha256()
    for path in paths:
        h.update(Path(path).name.encode())
        h.update(_tree_text(str(path), *_stamp(path)).encode())
    return h.hexdigest()[:16]


def _stamp(path) -> tuple[int, int]:
    stat = os.stat(path)
    return stat.st_mtime_ns, stat.st_size


@lru_cache(maxsize=64)
def _tree_text(path: str, mtime_ns: int, size: int) -> str:
    """A module's syntax tree as text, once per version of the file: planning asks the native engine's
    version for every run, and parsing its modules anew cost 0.26 s a run."""
    return ast.dump(_Unsaid().visit(ast.parse(Path(path).read_text())), annotate_fields=False)


class _Unsaid(ast.NodeTransformer):
    """Drops every bare string statement (docstrings of modules, classes, functions and attributes)."""

    def visit_Expr(self, node):
        if isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            return None
        return node

    def generic_visit(self, node):
        super().generic_visit(node)
        if getattr(node, "body", None) == []:
            node.body = [ast.Pass()]
        return node
