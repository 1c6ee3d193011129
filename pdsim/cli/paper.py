"""``pdsim report CAMPAIGN...`` and ``pdsim figure NAME CAMPAIGN...``.

A CAMPAIGN is a campaign file (its runs are surveyed as ``campaign collect`` does) or a table written
by ``campaign collect``, beside the campaign's ``runs/``. Nothing is run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pdsim.errors import ReadError

SOURCES_HELP = "campaign files (.toml) or their collected tables (.csv, .parquet)"


def _refuse_replacing(out: Path, names: list[str], overwrite: bool) -> None:
    """A finished report (or figure) is never replaced unless asked, as a finished run is not."""
    from datetime import datetime, timezone

    from pdsim.rundir.layout import WorkdirRefused

    if overwrite:
        return
    for name in names:
        path = out / name
        if path.exists():
            when = datetime.fromtimestamp(path.stat().st_mtime, timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
            raise WorkdirRefused(f"--out {out} holds {name} of {when}; give --overwrite to replace it, or "
                                 "another directory")


def cmd_report(args: argparse.Namespace) -> int:
    from pdsim.studies.paper import report, study

    _refuse_replacing(Path(args.out), ["report.html", "claims.md"], args.overwrite)
    loaded = study.load(args.campaigns)
    page, files, skipped, verdicts = report.write(loaded, Path(args.out))
    for line in skipped:
        print(f"not drawn: {line}")
    counts = {}
    for v in verdicts:
        counts[v.verdict] = counts.get(v.verdict, 0) + 1
    print(f"{len(loaded.runs)} runs from {len(loaded.sources)} campaign(s); {len(files)} figure files; claims: "
          + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())))
    print(f"report: {page}")
    return 0


def cmd_figure(args: argparse.Namespace) -> int:
    from pdsim.studies.paper import figures, study

    _refuse_replacing(Path(args.out), [f"{args.name}.png", f"{args.name}.pdf"], args.overwrite)
    loaded = study.load(args.campaigns)
    try:
        paths = figures.FIGURES[args.name](loaded, Path(args.out))
    except ValueError as err:
        raise ReadError(Path(args.campaigns[0]), str(err)) from err
    for path in paths:
        print(f"figure: {path}")
    return 0




def configure_report(report: argparse.ArgumentParser) -> None:
    report.add_argument("campaigns", nargs="+", type=Path, help=SOURCES_HELP)
    report.add_argument("--out", default="report", help="directory of report.html, claims.md and the figures "
                        "(default report/ here; the shipped report is docs/results/report)")
    report.add_argument("--overwrite", action="store_true", help="replace a report already in --out")
    report.set_defaults(func=cmd_report)


def configure_figure(figure: argparse.ArgumentParser) -> None:
    from pdsim.studies.paper import FIGURE_NAMES

    figure.add_argument("name", choices=FIGURE_NAMES)
    figure.add_argument("campaigns", nargs="+", type=Path, help=SOURCES_HELP)
    figure.add_argument("--out", default="report", help="directory of <name>.png and <name>.pdf (default report/)")
    figure.add_argument("--overwrite", action="store_true", help="replace the figure already in --out")
    figure.set_defaults(func=cmd_figure)
