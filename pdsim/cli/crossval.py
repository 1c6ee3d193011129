"""``pdsim crossval``: one configuration through two engines, compared (:mod:`pdsim.studies.crossval`).

Exit status 0: every quantity agrees; 6: some disagree; otherwise as ``pdsim run``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from pdsim.cli.common import emit_json, human, say, whole

EXIT_DISAGREE = 6
DEFAULTS = {"confinement": "1d", "frequency_hz": 160.0, "accel_g": 3.4}
"""What ``pdsim crossval`` compares unless told otherwise."""


def configure(p: argparse.ArgumentParser) -> None:
    from pdsim import engines
    from pdsim.cli.options import add_config_arguments

    pair = engines.names()[:2]  # the reference engine (the registry lists it first) and the next
    add_config_arguments(p, defaults=DEFAULTS, skip=("engine",))
    p.add_argument("--engines", nargs=2, default=list(pair), metavar=("REFERENCE", "OTHER"),
                   help=f"the two engines (default {' '.join(pair)})")
    p.add_argument("--seeds", type=whole, default=1,
                   help="runs per engine with consecutive seeds; their spread enters the uncertainties (default 1)")
    p.add_argument("--workdir", help="directory for both runs (default runs/crossval-<confinement>-<f>hz-<time>)")
    p.add_argument("--overwrite", action="store_true", help="replace a finished cross-validation in --workdir")
    p.add_argument("--json", action="store_true", help="write the comparison as JSON to stdout, and everything "
                   "else to stderr")
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    from pdsim import engines
    from pdsim.cli.options import config_from_args
    from pdsim.errors import ConfigError
    from pdsim.studies.crossval import RECORD, Interrupted, compare, report, run_both, table
    from pdsim.rundir.layout import write_json

    names = tuple(args.engines)
    for name in names:
        engines.validate_name(name)
    if len(set(names)) != 2:
        raise ConfigError("--engines", f"needs two different engines, got {' '.join(names)}")
    config = config_from_args(args, engine=names[0])
    for text in config.warnings():
        print(f"warning: {text}", file=sys.stderr)
    if args.seeds == 1 and not config.strict_1d:
        print("warning: one seed per engine: the errors are a run's own, which in q1d, q2d and 3d can be 2-3x "
              "too small (the bed keeps a state longer than a run); compare several seeds (--seeds), see "
              "docs/statistics.md", file=sys.stderr)
    if not args.quiet:
        for name in names:
            engines.get(name).warm_up(say, configs=[config])
    workdir = Path(args.workdir) if args.workdir else Path("runs") / time.strftime(
        f"crossval-{config.confinement}-{config.frequency_hz:g}hz-%Y%m%d-%H%M%S"
    )
    try:
        results, accel_errors = run_both(config, workdir, args.seeds, names, overwrite=args.overwrite)
    except Interrupted as stop:
        lines = [f"pdsim crossval: interrupted; {len(stop.finished)} of {2 * args.seeds} runs had finished"
                 + (":" if stop.finished else "; no comparison")]
        for engine, seed, result in stop.finished:
            lines.append(f"  {engine} seed {seed}: m/m_p = {result.m_over_mp:.4f} ± {result.m_over_mp_err:.4f} "
                         f"in {result.workdir}")
        if stop.finished:
            lines.append("  no comparison was written (crossval.json needs every run); the finished runs are kept")
        print("\n".join(lines), file=sys.stderr)
        raise stop.cause from None
    rows = compare(results, accel_errors, names)
    record = report(config, results, rows)
    write_json(workdir / RECORD, record)
    print(table(config, results, rows), file=human(args.json))
    if args.json:
        emit_json(record)
    return 0 if record["agree"] else EXIT_DISAGREE
