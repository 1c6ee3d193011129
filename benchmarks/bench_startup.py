"""How fast the front door answers: ``pdsim --help``, ``pdsim run --help``, ``pdsim campaign --help``,
``pdsim --version`` and ``import pdsim``, this checkout against an earlier commit, side by side.

The earlier commit is exported (``git archive``) into a scratch directory and run by the same
Python with ``PYTHONPATH`` pointing at it, so both read the same installed libraries. Each command
is a fresh process; the two versions alternate, ``--repeats`` times after one warm-up each; the
figure is the median wall time, and the ratio is earlier / now. The machine is shared (2 cores):
read the medians and ratios.

    .venv/bin/python benchmarks/bench_startup.py [--before 1cadc72] [--repeats 9]

writes benchmarks/results/startup.json and prints a table.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _record import export, header

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).parent / "results" / "startup.json"
COMMANDS = {
    "pdsim --help": ["-m", "{cli}", "--help"],
    "pdsim run --help": ["-m", "{cli}", "run", "--help"],
    "pdsim campaign --help": ["-m", "{cli}", "campaign", "--help"],
    "pdsim --version": ["-m", "{cli}", "--version"],
    "import pdsim; pdsim.RunConfig": ["-c", "import pdsim; pdsim.RunConfig"],
}


def wall(args: list[str], path: Path) -> float:
    env = {**os.environ, "PYTHONPATH": str(path)}
    start = time.perf_counter()
    subprocess.run([sys.executable, *args], env=env, cwd=path, check=False, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", default="1cadc72", help="the earlier commit (default 1cadc72, the flat package)")
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        before = export(args.before, Path(tmp))
        versions = {"before": before, "now": ROOT}
        rows = []
        for label, template in COMMANDS.items():
            # both versions answer to ``python -m pdsim.cli`` (a module then, a package now)
            argv = {name: [a.format(cli="pdsim.cli") for a in template] for name in versions}
            times = {name: [] for name in versions}
            for name, path in versions.items():
                wall(argv[name], path)  # warm-up: the disk cache, Python's bytecode
            for _ in range(args.repeats):
                for name, path in versions.items():
                    times[name].append(wall(argv[name], path))
            med = {name: statistics.median(t) for name, t in times.items()}
            rows.append({"command": label, "before_s": med["before"], "now_s": med["now"],
                         "ratio": med["before"] / med["now"], "before_all_s": times["before"],
                         "now_all_s": times["now"]})
            print(f"{label:<32} before {med['before']:6.3f} s   now {med['now']:6.3f} s   {med['before'] / med['now']:5.1f}x",
                  flush=True)
    RESULTS.parent.mkdir(exist_ok=True)
    record = {**header("startup"), "before": args.before, "repeats": args.repeats, "rows": rows}
    RESULTS.write_text(json.dumps(record, indent=2) + "\n")
    print(f"wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
