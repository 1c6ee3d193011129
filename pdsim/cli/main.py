"""The ``pdsim`` command line: a table of commands, each a thin module of :mod:`pdsim.cli`.

Building the parser imports only the module of the command asked for, and each command imports its
heavy libraries (numpy's numerics, scipy, pandas, matplotlib, numba, dask) inside itself, so
``pdsim --help`` and ``pdsim COMMAND --help`` answer at once (ASE's ``ase/cli`` is the model).

Exit status: 0 done; 2 bad input (nothing launched); 3 engine missing;
4 the engine failed (run directory kept); 5 the run finished but is invalid
(a sphere left the box); 6 crossval: the engines disagree; 7 a file or
directory could not be read or written (named in the message); 130
interrupted (Ctrl-C); 143 terminated (SIGTERM), 129 hung up (SIGHUP).
"""

from __future__ import annotations

import argparse
import gc
import importlib
import logging
import os
import sys
import warnings

from pdsim.version import __version__
from pdsim.cli import common
from pdsim.cli.common import (  # noqa: F401
    EXIT_BAD_INPUT, EXIT_BROKEN_PIPE, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_INVALID, EXIT_IO, EXIT_NO_ENGINE)
from pdsim.errors import ConfigError, EngineNotFound, PdsimError
from pdsim.signals import Terminated, sigterm_raises

COMMANDS = (
    # name, module, the module's function that adds the command's options
    ("run", "pdsim.cli.run", "configure"),
    ("crossval", "pdsim.cli.crossval", "configure"),
    ("campaign", "pdsim.cli.campaign", "configure"),
    ("report", "pdsim.cli.paper", "configure_report"),
    ("figure", "pdsim.cli.paper", "configure_figure"),
    ("bundle", "pdsim.cli.paper", "configure_bundle"),
    ("animate", "pdsim.cli.animate", "configure"),
    ("design", "pdsim.cli.design", "configure"),
    ("contact-benchmarks", "pdsim.cli.contact_benchmarks", "configure"),
)
"""Every command of ``pdsim``: adding one is a module with ``configure(parser)`` and a line here."""

HELPS = {
    "run": "one run: apparent mass m and loss factor eta",
    "crossval": "one configuration through two engines, compared",
    "campaign": "many runs from a TOML file: run, status, collect, reanalyse, verify",
    "report": "the paper's figures and an HTML page of its claims tested on campaigns' runs or a bundle",
    "figure": "one of the paper's figures from campaigns' runs or a results bundle",
    "bundle": "the runs behind the report in a few megabytes, so a clone can regenerate it (--from)",
    "animate": "an animation of a run with particle output (--dump-every)",
    "design": "a damper's surfaces of m and eta, and the structure's response predicted from them",
    "contact-benchmarks": "the Chung & Ooi particle-impact suite in both engines, against theory",
}
"""The one-line help of each command for ``pdsim --help``, kept here so that listing the commands
imports none of their modules."""

log = logging.getLogger("pdsim")


def _asked(argv: list[str]) -> str | None:
    """The command named in ``argv`` (its first word that is not an option), if any."""
    names = {name for name, *_ in COMMANDS}
    for word in argv:
        if word == "--":
            return None
        if not word.startswith("-"):
            return word if word in names else None
    return None


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser; with ``argv``, only the command it names gets its options (the others are listed
    with their help), so that nothing else is imported. Without ``argv``, every command in full."""
    parser = argparse.ArgumentParser(prog="pdsim", description="Particle-damper DEM simulations: the apparent "
                                     "mass m and loss factor eta a box of spheres adds to a vibrating structure")
    parser.add_argument("--version", action="version", version=f"pdsim {__version__}")
    noise = parser.add_mutually_exclusive_group()
    noise.add_argument("-v", "--verbose", action="store_true", help="say what is launched and where")
    noise.add_argument("-q", "--quiet", action="store_true", help="warnings and errors only, no progress")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    wanted = None if argv is None else _asked(argv)
    for name, module, configure in COMMANDS:
        command = sub.add_parser(name, help=HELPS[name], description=HELPS[name])
        if argv is None or name == wanted:
            getattr(importlib.import_module(module), configure)(command)
    return parser


def _configure_logging(args: argparse.Namespace) -> None:
    level = logging.INFO if args.verbose else logging.ERROR if args.quiet else logging.WARNING
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("pdsim: %(levelname)s: %(message)s"))
    root = logging.getLogger("pdsim")
    root.handlers[:] = [handler]
    root.setLevel(level)
    root.propagate = False


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        parser = build_parser(argv)
        args = parser.parse_args(argv)
    except ConfigError as err:  # a command's options are built from the schema; a broken one is ours
        print(f"pdsim: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (ImportError, MemoryError) as err:
        return _cannot_load(err)
    _configure_logging(args)
    warnings.simplefilter("default")
    from pdsim.rundir.layout import WorkdirRefused

    try:
        with sigterm_raises():
            return args.func(args)
    except PdsimError as err:
        print(f"pdsim: error: {err}", file=sys.stderr)
        # bad input (nothing launched) 2, a missing engine 3, an engine or a file that failed 4
        return (EXIT_BAD_INPUT if isinstance(err, (ConfigError, WorkdirRefused)) else
                EXIT_NO_ENGINE if isinstance(err, EngineNotFound) else EXIT_FAILED)
    except BrokenPipeError:
        # the reader went away (``pdsim ... | head``): not an error of pdsim's; say nothing more
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except OSError as err:
        where = f"{err.filename}: " if err.filename else ""
        print(f"pdsim: error: {where}{err.strerror or err}", file=sys.stderr)
        return EXIT_IO
    except (ImportError, MemoryError) as err:
        return _cannot_load(err)
    except KeyboardInterrupt:
        print("pdsim: interrupted; what finished is kept, an unfinished run directory has no result",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated as stop:
        print(f"pdsim: terminated by signal {stop.signum}; what finished is kept, an unfinished run directory "
              "has no result", file=sys.stderr)
        return stop.exit_status


def _cannot_load(err: BaseException) -> int:
    """A library that will not load, or memory that will not come: most often a low ``ulimit -v``."""
    import resource

    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    limit = "none" if soft == resource.RLIM_INFINITY else f"{soft / 2**20:.0f} MiB"
    print(f"pdsim: error: cannot load what this command needs ({type(err).__name__}: {str(err)[:300]}); "
          f"the process may be short of memory (its address-space limit, ulimit -v: {limit})", file=sys.stderr)
    return EXIT_IO


def program() -> int:
    """``pdsim`` as a program (its console script, ``python -m pdsim.cli``): :func:`main` in a process that
    ends with the command. What is left is frozen out of the garbage collector before the interpreter
    exits, whose passes there would walk every object the command made (0.4 s of CPU after a native run,
    numba's type system; 2026-12-24)."""
    common.OWN_PROCESS = True
    try:
        return main()
    finally:
        gc.freeze()


if __name__ == "__main__":
    sys.exit(program())
