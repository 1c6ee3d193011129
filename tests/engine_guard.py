"""The guard that holds a test to its tier: a test not marked ``engine`` that launches an engine fails.

A test launches an engine when, in its own process or in any Python process it starts (a CLI run, a
campaign's workers):

- the real LIGGGHTS binary is started, by any route (pdsim's runner, its version check ``liggghts -h``,
  an MPI launcher naming it): seen by an audit hook (:func:`sys.addaudithook`) on process creation;
- the native engine runs (``NativeEngine.run``), or a numba function is compiled or loaded from numba's
  cache (the native engine's kernels are pdsim's only numba code): seen by wrapping those two after
  their modules are imported.

A numba function is compiled or loaded once per process and signature: in the fast tier, where no
engine test has run before, that is every call of a kernel; in the full suite a kernel an earlier engine
test loaded runs unseen, and only ``NativeEngine.run`` and LIGGGHTS are seen every time.

Every launch is appended to the report file named by ``$PDSIM_ENGINE_GUARD`` and refused with
:class:`EngineLaunchForbidden`; the test fails on the report, whatever its caller did with the error.
Python children are guarded the same way through ``engine_guard_site/sitecustomize.py``, put first on
their ``PYTHONPATH`` (as coverage.py measures subprocesses). This module uses only the standard library
and imports nothing of pdsim: a child loads it before anything else.
"""

from __future__ import annotations

import functools
import importlib.abc
import os
import shlex
import shutil
import sys
import threading
from pathlib import Path

REPORT_ENV = "PDSIM_ENGINE_GUARD"
"""The environment variable naming the report file; set in a test process only while a test runs
that may not launch an engine, and then inherited by every process it starts."""
SITE_DIR = Path(__file__).resolve().parent / "engine_guard_site"
"""The directory that holds only the children's ``sitecustomize.py``."""
LIGGGHTS_ENV = "PDSIM_LIGGGHTS"
"""pdsim's own variable naming the LIGGGHTS binary (pdsim.engines.liggghts.engine.BINARY_ENV)."""
_SPAWN_EVENTS = {"subprocess.Popen", "os.posix_spawn", "os.exec", "os.spawn", "os.system"}


class EngineLaunchForbidden(RuntimeError):
    """Raised where an engine would start in a test that is not marked ``engine``."""


_report: str | None = None
"""The report file while launches are forbidden, else None (they are allowed)."""
_real_binaries: frozenset[str] = frozenset()
_lock = threading.Lock()


def real_liggghts() -> frozenset[str]:
    """The real LIGGGHTS binaries of this machine: the one on the PATH and ``$PDSIM_LIGGGHTS``, resolved."""
    found = {shutil.which("liggghts"), os.environ.get(LIGGGHTS_ENV)}
    return frozenset(os.path.realpath(p) for p in found if p and os.path.isfile(p))


def launches(report: str) -> list[tuple[int, str]]:
    """The launches written to ``report``: (process id, what)."""
    try:
        with open(report, encoding="utf-8") as lines:
            return [(int(pid), what) for pid, _, what in (line.rstrip("\n").partition(" ") for line in lines)]
    except FileNotFoundError:
        return []


def forbid(report: str | None) -> None:
    """Refuse launches from now on and report them to ``report``; ``None``: allow them again."""
    global _report
    _report = report


def _refuse(what: str) -> None:
    if _report is None:
        return
    line = f"{os.getpid()} {what}\n"
    with _lock, open(_report, "a", encoding="utf-8") as out:
        out.write(line)
    raise EngineLaunchForbidden(f"{what}: this test may not launch an engine (mark it @pytest.mark.engine)")


def _is_liggghts(word: str, path_env: str | None, bare: bool) -> bool:
    """Whether ``word`` names the real binary: as a path, or (``bare``: where a program is named) by its name
    on the PATH."""
    if os.sep in word:
        found = word
    elif bare and word:
        found = shutil.which(word, path=path_env)
    else:
        return False
    return bool(found) and os.path.realpath(found) in _real_binaries


_SHELLS = {"sh", "bash", "dash", "zsh", "ksh"}
_SEPARATORS = {";", "&&", "||", "|", "&", "(", ")", "exec", "then", "do", "else"}


def _shell_programs(command: str) -> list[str]:
    """The words of a shell command line that name programs: the first of each command."""
    lexer = shlex.shlex(command, posix=True, punctuation_chars=True)
    lexer.whitespace_split = True
    try:
        words = list(lexer)
    except ValueError:
        return command.split()[:1]
    return [w for before, w in zip([";", *words], words) if before in _SEPARATORS and w not in _SEPARATORS]


def _command(event: str, args: tuple) -> tuple[list[str], list[str], list[str], dict | None]:
    """An event's command line, the words that name the program it starts (its executable and argv[0],
    or what a shell's ``-c`` runs), the other words, and its environment (None: this process's)."""
    if event == "subprocess.Popen":
        executable, argv, _cwd, env = args
        argv = list(argv) if isinstance(argv, (list, tuple)) else [argv]
        heads = [executable]
    elif event == "os.system":
        return [os.fsdecode(args[0])], _shell_programs(os.fsdecode(args[0])), [], None
    elif event == "os.spawn":
        _mode, path, argv, env = args
        argv, heads = list(argv), [path]
    else:  # os.exec, os.posix_spawn
        path, argv, env = args
        argv, heads = list(argv), [path]
    argv = [os.fsdecode(w) for w in argv if isinstance(w, (str, bytes, os.PathLike))]
    programs = [os.fsdecode(w) for w in heads if isinstance(w, (str, bytes, os.PathLike))] + argv[:1]
    others = argv[1:]
    if argv and os.path.basename(argv[0]) in _SHELLS and "-c" in others[:-1]:
        programs += _shell_programs(others[others.index("-c") + 1])
    return argv, programs, others, env


def _audit(event: str, args: tuple) -> None:
    if _report is None or event not in _SPAWN_EVENTS:
        return
    try:
        argv, programs, others, env = _command(event, args)
        path_env = None
        if isinstance(env, dict):
            path_env = env.get("PATH", env.get(b"PATH"))
            path_env = os.fsdecode(path_env) if path_env is not None else None
    except (TypeError, ValueError):
        return
    # a launcher (mpirun, stdbuf, ...) names the binary by its path: pdsim's profile resolves it first
    if any(_is_liggghts(w, path_env, True) for w in programs) or any(_is_liggghts(w, path_env, False) for w in others):
        _refuse("started LIGGGHTS: " + shlex.join(argv))


def _guard_dispatcher(module) -> None:
    dispatcher = module.Dispatcher
    compile_ = dispatcher.compile

    @functools.wraps(compile_)
    def compile(self, sig):
        function = getattr(self, "py_func", None)
        name = f"{function.__module__}.{function.__qualname__}" if function is not None else str(self)
        _refuse(f"compiled or loaded the numba function {name}")
        return compile_(self, sig)

    dispatcher.compile = compile


def _guard_native_engine(module) -> None:
    engine = module.NativeEngine
    run = engine.run

    @functools.wraps(run)
    def guarded_run(self, *args, **kwargs):
        _refuse("ran the native engine (NativeEngine.run)")
        return run(self, *args, **kwargs)

    engine.run = guarded_run


_AFTER_IMPORT = {
    "numba.core.dispatcher": _guard_dispatcher,
    "pdsim.engines.native.engine": _guard_native_engine,
}
"""module -> what to wrap in it once it is imported."""


class _AfterImport(importlib.abc.MetaPathFinder):
    """Finds the modules of :data:`_AFTER_IMPORT` with the other finders and wraps them once executed."""

    def find_spec(self, name, path, target=None):
        if name not in _AFTER_IMPORT:
            return None
        for finder in sys.meta_path:
            if finder is self or not hasattr(finder, "find_spec"):
                continue
            spec = finder.find_spec(name, path, target)
            if spec is not None:
                break
        else:
            return None
        exec_module = spec.loader.exec_module

        def exec_and_wrap(module):
            exec_module(module)
            _AFTER_IMPORT[name](module)

        spec.loader.exec_module = exec_and_wrap
        return spec


_installed = False


def install() -> None:
    """Start watching this process (once; an audit hook cannot be removed, it returns at once while
    launches are allowed)."""
    global _installed, _real_binaries
    if _installed:
        return
    _installed = True
    _real_binaries = real_liggghts()
    for name, wrap in _AFTER_IMPORT.items():
        if name in sys.modules:
            wrap(sys.modules[name])
    sys.meta_path.insert(0, _AfterImport())
    sys.addaudithook(_audit)


def child_environment(report: str) -> dict[str, str]:
    """The variables that make a Python child guard itself and report to ``report``."""
    path = os.environ.get("PYTHONPATH")
    return {REPORT_ENV: report, "PYTHONPATH": str(SITE_DIR) + (os.pathsep + path if path else "")}
