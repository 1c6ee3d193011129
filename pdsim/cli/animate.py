"""``pdsim animate RUNDIR``: a short animation of a run with particle output (:mod:`pdsim.studies.animate`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from pdsim.cli.common import whole, writable_file



def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run_dir", metavar="RUNDIR", type=Path, help="a finished run directory with dump/")
    parser.add_argument("--out", type=Path, default=Path("bed.gif"), help="bed.gif (Pillow) or bed.mp4 (ffmpeg); "
                        "default bed.gif")
    parser.add_argument("--periods", type=float, default=3.0, help="the last this many periods of the frames "
                        "(default 3)")
    parser.add_argument("--fps", type=whole, default=20, help="frames per second (default 20)")
    parser.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    from pdsim.progress import Count
    from pdsim.studies.animate import animate

    out = writable_file(args.out, "--out")
    path = animate(args.run_dir, out, args.periods, args.fps, None if args.quiet else Count("animate", "frames"))
    print(f"animation: {path}")
    return 0
