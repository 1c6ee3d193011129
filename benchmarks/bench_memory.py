"""Peak resident memory of `pdsim run` (native engine) as a user runs it: a fresh process each time.

Two runs of the paper's 3d damper (160 Hz, 3.4 g): one of a single analysed period (what the
process costs before any run data: the interpreter and the libraries it imports) and one at the
paper's full length (13.12 s). Each is a child process, its peak read from the kernel
(``wait4``'s rusage), with the heavy libraries it imported. ``--vs DIR`` runs the same commands
with the package of another checkout (e.g. ``git worktree add /tmp/old <commit>``), side by side.

    .venv/bin/python benchmarks/bench_memory.py [--confinement 3d] [--vs OLD_CHECKOUT]

writes benchmarks/results/memory_<confinement>.json and prints the figures. The goal of issue 22:
at most 200 MB at full length.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _record import header, run_child  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"
ROOT = Path(__file__).resolve().parent.parent
GOAL_MB = 200.0
HEAVY = ("numba", "scipy", "pandas", "pyarrow", "pymbar", "matplotlib", "dask", "distributed", "meshio", "jinja2",
         "pydantic")

# the child: `pdsim run` as the console script calls it, and at exit the heavy libraries it holds
CHILD = """
import atexit, json, sys
atexit.register(lambda: print("MODULES " + json.dumps(sorted({m.split('.')[0] for m in sys.modules}
                                                            & set(%r))), file=sys.stderr))
from pdsim.cli.main import main
sys.exit(main(sys.argv[1:]))
""" % (HEAVY,)


def measure(package: Path, argv: list[str]) -> dict:
    """Peak RSS (MB) and wall time of one `pdsim run` in a fresh process using ``package``'s pdsim."""
    env = dict(os.environ, PYTHONPATH=str(package))
    start = time.monotonic()
    # run from the package's own folder: `python -c` puts the working directory first on the path
    code, _, stderr, peak_mb = run_child([sys.executable, "-c", CHILD, *argv], env=env, cwd=package)
    if code != 0:
        raise SystemExit(f"pdsim run failed ({package}):\n{stderr[-2000:]}")
    modules = next((json.loads(line[8:]) for line in stderr.splitlines() if line.startswith("MODULES ")), [])
    return {"peak_mb": peak_mb, "wall_s": time.monotonic() - start, "heavy_modules": modules}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--confinement", default="3d")
    ap.add_argument("--frequency", type=float, default=160.0)
    ap.add_argument("--accel", type=float, default=3.4)
    ap.add_argument("--vs", type=Path, help="another checkout, measured the same way before this one")
    args = ap.parse_args(argv)
    from pdsim.model.config import paper_periods

    transient = 20
    lengths = {"one period (libraries only)": 1, "full length (13.12 s)": paper_periods(args.frequency, transient)}
    packages = {"this checkout": ROOT} | ({"--vs": args.vs.resolve()} if args.vs else {})
    out = header("peak RSS of `pdsim run --engine native`, a fresh process per run") | {
        "confinement": args.confinement, "frequency_hz": args.frequency, "accel_g": args.accel,
        "goal_mb": GOAL_MB, "packages": {label: str(path) for label, path in packages.items()}, "runs": {}}
    for label, package in reversed(list(packages.items())):
        out["runs"][label] = {}
        for what, periods in lengths.items():
            with tempfile.TemporaryDirectory(prefix="bench-memory-") as tmp:
                command = ["run", "--engine", "native", "--confinement", args.confinement, "--frequency",
                           str(args.frequency), "--accel", str(args.accel), "--transient", str(transient),
                           "--periods", str(periods), "--workdir", str(Path(tmp) / "run")]
                figures = measure(package, command)
            out["runs"][label][what] = figures | {"periods": periods}
            print(f"{label:<14} {what:<28} {figures['peak_mb']:6.0f} MB  {figures['wall_s']:6.1f} s  "
                  f"imports {', '.join(figures['heavy_modules'])}", flush=True)
    full = out["runs"]["this checkout"]["full length (13.12 s)"]["peak_mb"]
    out["meets_goal"] = full <= GOAL_MB
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"memory_{args.confinement}.json").write_text(json.dumps(out, indent=2) + "\n")
    print(f"full length: {full:.0f} MB against the goal of {GOAL_MB:.0f} MB: {'met' if out['meets_goal'] else 'missed'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
