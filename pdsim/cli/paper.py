"""``pdsim report``, ``pdsim figure NAME`` and ``pdsim bundle``.

The report and the figures read campaigns (a campaign file, its runs surveyed as ``campaign collect``
does, or a table ``campaign collect`` wrote beside the campaign's ``runs/``) or a results bundle
(``--from``, :mod:`pdsim.studies.paper.bundle`). ``bundle`` writes one from campaigns. Nothing is run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pdsim.errors import ReadError

SOURCES_HELP = "campaign files (.toml) or their collected tables (.csv, .parquet)"


def _figure_files(names) -> tuple[str, ...]:
    return tuple(f"{name}.{kind}" for name in names for kind in ("png", "pdf"))


def _workers(asked: int | None) -> int:
    """Processes drawing the report's figures: as asked, or the cores this process may use (at most 4)."""
    if asked is not None:
        return asked
    from pdsim.campaign.runner import available_cores

    return min(4, available_cores())


def _load(args: argparse.Namespace, say=None):
    """The study the command was pointed at: its campaigns, the bundle of ``--from``, or that bundle grown
    by the campaigns given beside it. ``say`` is told what is read before it is read."""
    from pdsim.errors import ConfigError
    from pdsim.studies.paper import study

    say = say or (lambda text: None)
    if not args.campaigns and not args.bundle:
        raise ConfigError("campaigns", "give campaign files or tables, or --from BUNDLE, or both")
    loaded = None
    if args.bundle:
        from pdsim.studies.paper import bundle

        say(f"reading the results bundle {args.bundle} (its runs, their configurations checked, and extracts)")
        loaded = bundle.read(args.bundle)
    if args.campaigns:
        say(f"reading {len(args.campaigns)} campaign(s)")
        more = study.load(args.campaigns, tables=getattr(args, "tables", None),
                          run_programs=getattr(args, "run_programs", False))
        loaded = more if loaded is None else study.combine(loaded, more)
    return loaded


def cmd_report(args: argparse.Namespace) -> int:
    from pdsim.cli.common import say
    from pdsim.errors import ConfigError

    if args.workers is not None and args.workers < 1:
        raise ConfigError("--workers", f"must be at least 1, got {args.workers}")
    from pdsim.progress import Steps

    with Steps((lambda text: None) if args.quiet else (lambda text: say(f"report: {text}"))) as progress:
        progress("loading the analysis and matplotlib")
        from pdsim.studies.paper import report

        from pdsim.rundir.layout import claim_output
        from pdsim.studies.paper import FIGURE_NAMES

        with claim_output(Path(args.out), "--out", ("report.html", "claims.md"), args.overwrite,
                          _figure_files(FIGURE_NAMES)):
            loaded = _load(args, progress)
            page, files, skipped, verdicts = report.write(loaded, Path(args.out), progress, _workers(args.workers),
                                                          (".png", ".pdf") if args.pdf else (".png",))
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
    from pdsim.cli.common import say
    from pdsim.progress import Steps

    with Steps((lambda text: None) if args.quiet else (lambda text: say(f"figure: {text}"))) as progress:
        progress("loading the analysis and matplotlib")
        from pdsim.studies.paper import gallery

        from pdsim.rundir.layout import claim_output
        from pdsim.studies.paper import FIGURE_NAMES

        with claim_output(Path(args.out), "--out", _figure_files([args.name]), args.overwrite,
                          ("report.html", *_figure_files(FIGURE_NAMES))):
            loaded = _load(args, progress)
            progress(f"drawing {args.name} as PNG and PDF")
            try:
                paths = gallery.draw(args.name, loaded, Path(args.out))
            except ValueError as err:
                raise ReadError(Path(args.bundle or args.campaigns[0]), str(err)) from err
    for path in paths:
        print(f"figure: {path}")
    return 0


def cmd_bundle(args: argparse.Namespace) -> int:
    from pdsim.studies.paper import bundle

    from pdsim.rundir.layout import claim_output

    out = Path(args.out)
    with claim_output(out, "--out", tuple(bundle.FILES), args.overwrite):
        return _bundle(args, out)


def _bundle(args: argparse.Namespace, out: Path) -> int:
    import sys
    import tempfile

    from pdsim.campaign import spec
    from pdsim.campaign.runner import say_programs
    from pdsim.studies.paper import bundle, report

    for path in args.campaigns:
        if path.suffix == ".toml" and path.exists():
            say_programs(*spec.load(path))  # the plan asks the engines their versions, as a run does
    print(f"bundle: reading {len(args.campaigns)} campaign(s)" + (f" beside the bundle {args.bundle}" if args.bundle
                                                                 else ""), file=sys.stderr, flush=True)
    args.run_programs = True
    loaded = _load(args)
    with tempfile.TemporaryDirectory(prefix="pdsim-bundle-") as scratch:
        # drawing the report records the extracts it reads: the bundle holds those
        print(f"bundle: drawing the report from {len(loaded.runs)} runs to find the extracts it reads",
              file=sys.stderr, flush=True)
        def said(text: str) -> None:
            if not getattr(args, "quiet", False):
                print(f"bundle: report: {text}", file=sys.stderr, flush=True)

        _, _, _, found = report.write(loaded, Path(scratch), said, _workers(None))
        summary = bundle.write(loaded, out)
    packed = bundle.read(out)
    again = report.verdicts(packed)
    if again != found or _own_verdict(packed) != _own_verdict(loaded):
        raise ReadError(out, "the bundle read back gives other verdicts than its campaigns: not written faithfully")
    print(f"{summary['runs']} runs ({summary['from run directories']} from their run directories, "
          f"{summary['from tables']} from collected tables); extracts: {', '.join(summary['extracts']) or 'none'}; "
          f"{summary['bytes'] / 1e6:.1f} MB; read back: the same verdicts")
    print(f"bundle: {out}")
    return 0


def _own_verdict(loaded):
    from pdsim.studies.paper import columns

    own = columns.section(loaded)
    return None if own is None else own.verdict


def _sources(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("campaigns", nargs="*", type=Path, help=SOURCES_HELP)
    parser.add_argument("--from", dest="bundle", type=Path, metavar="BUNDLE",
                        help="a results bundle (e.g. docs/results/bundle, written by pdsim bundle); with campaigns "
                             "beside it, their runs are added to its")


def configure_report(report: argparse.ArgumentParser) -> None:
    _sources(report)
    report.add_argument("--out", default="report", help="directory of report.html, claims.md and the figures "
                        "(default report/ here; the shipped report is docs/results/report)")
    report.add_argument("--overwrite", action="store_true", help="replace a report already in --out")
    report.add_argument("--pdf", action="store_true", help="each figure also as <name>.pdf, for print (a third "
                        "more drawing; the page shows the PNGs)")
    report.add_argument("--workers", type=int, metavar="N", help="processes drawing the figures while the claims "
                        "are tested (default: the cores, at most 4; 1 draws them here, one after the other)")
    report.set_defaults(func=cmd_report)


def configure_figure(figure: argparse.ArgumentParser) -> None:
    from pdsim.studies.paper import FIGURE_NAMES

    figure.add_argument("name", choices=FIGURE_NAMES)
    _sources(figure)
    figure.add_argument("--out", default="report", help="directory of <name>.png and <name>.pdf (default report/)")
    figure.add_argument("--overwrite", action="store_true", help="replace the figure already in --out")
    figure.set_defaults(func=cmd_figure)


def configure_bundle(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("campaigns", nargs="+", type=Path, help=SOURCES_HELP)
    parser.add_argument("--from", dest="bundle", type=Path, metavar="BUNDLE",
                        help="a results bundle to grow: its runs and the campaigns' together (the campaigns' runs "
                             "are added; a run in both is the bundle's)")
    parser.add_argument("--out", required=True, type=Path, help="the bundle's directory (e.g. docs/results/bundle)")
    parser.add_argument("--tables", type=Path, default=None,
                        help="collected tables (<campaign>.csv) standing in for runs whose directories are gone, "
                             "matched by key (e.g. docs/results/tables)")
    parser.add_argument("--overwrite", action="store_true", help="replace a bundle already in --out")
    parser.set_defaults(func=cmd_bundle)
