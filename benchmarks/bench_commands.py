"""How long the two slowest commands that read shipped results take, and how long each stays silent:
``pdsim report --from docs/results/bundle`` and ``pdsim design predict`` of the glass damper's surface at
35 frequencies (docs/design.md's command line), this checkout against an earlier commit, side by side.

The earlier commit is exported (``git archive``) into a scratch directory and run by the same Python with
``PYTHONPATH`` pointing at it, so both read the same installed libraries and the same inputs (this
checkout's bundle and surface). Each command is a fresh process; the versions alternate, ``--repeats``
times; the figures are the medians of the wall time, of the CPU time (user + system, the child's own,
from ``wait4``) and of the longest silence: the longest wait for a line on standard error, from the start
to the first line, between lines or from the last line to the end. The machine is shared (2 cores): read
the medians and the ratios, and the CPU times, which the other jobs change less than the wall times.

    .venv/bin/python benchmarks/bench_commands.py [--before 7e21e24] [--repeats 3] [--only report|predict] [--workers N]

writes benchmarks/results/commands.json and prints a table.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from _record import export, header

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).parent / "results" / "commands.json"
BUNDLE = ROOT / "docs" / "results" / "bundle"
SURFACE = ROOT / "docs" / "results" / "design" / "glass_surface.json"
COMMANDS = {
    "report": ["report", "--from", str(BUNDLE), "--out", "{out}", "--overwrite"],
    "predict": ["design", "predict", str(SURFACE), "--base-amplitude", "5e-5", "--from", "25", "--to", "42",
                "--points", "35", "--out", "{out}", "--overwrite"],
}


def measure(argv: list[str], path: Path) -> dict:
    """One run of ``pdsim ARGV`` from the code at ``path``: wall and CPU seconds, the longest silence on
    stderr (s) and how many lines it wrote there."""
    env = {**os.environ, "PYTHONPATH": str(path)}
    start = time.perf_counter()
    child = subprocess.Popen([sys.executable, "-m", "pdsim.cli", *argv], env=env, cwd=path,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    times = []

    def read() -> None:
        for _ in child.stderr:
            times.append(time.perf_counter())

    reader = threading.Thread(target=read)
    reader.start()
    _, status, usage = os.wait4(child.pid, 0)
    end = time.perf_counter()
    reader.join()
    code = os.waitstatus_to_exitcode(status)
    if code != 0:
        raise SystemExit(f"pdsim {' '.join(argv)} from {path} exited {code}")
    marks = [start, *times, end]
    return {"wall_s": end - start, "cpu_s": usage.ru_utime + usage.ru_stime,
            "silent_s": max(b - a for a, b in zip(marks, marks[1:])), "lines": len(times)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", default="7e21e24", help="the earlier commit (default 7e21e24, before the "
                        "commands said what they do)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--only", choices=sorted(COMMANDS), help="one of the commands")
    parser.add_argument("--out", type=Path, default=RESULTS, help=f"the JSON written (default {RESULTS.name})")
    parser.add_argument("--workers", type=int, help="pdsim report --workers N for this checkout (default: its own "
                        "default, the cores; the earlier commit has no such option)")
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        before = export(args.before, Path(tmp) / "before")
        versions = {"before": before, "now": ROOT}
        for label, template in COMMANDS.items():
            if args.only and label != args.only:
                continue
            runs = {name: [] for name in versions}
            for k in range(args.repeats):
                for name, path in versions.items():
                    out = Path(tmp) / f"{label}-{name}"
                    mine = label == "report" and name == "now" and args.workers
                    extra = ["--workers", str(args.workers)] if mine else []
                    runs[name].append(measure([a.format(out=out) for a in template] + extra, path))
                    print(f"{label} {name} #{k + 1}: " + ", ".join(f"{key} {value:.2f}" if isinstance(value, float)
                                                              else f"{key} {value}"
                                                              for key, value in runs[name][-1].items()), flush=True)
            med = {name: {key: statistics.median(r[key] for r in found) for key in ("wall_s", "cpu_s", "silent_s")}
                   for name, found in runs.items()}
            rows.append({"command": "pdsim " + " ".join(a.replace(str(ROOT) + "/", "") for a in template),
                         "before": med["before"], "now": med["now"],
                         "wall_ratio": med["before"]["wall_s"] / med["now"]["wall_s"],
                         "cpu_ratio": med["before"]["cpu_s"] / med["now"]["cpu_s"], "runs": runs})
            print(f"{label:<8} wall {med['before']['wall_s']:6.2f} -> {med['now']['wall_s']:6.2f} s, "
                  f"CPU {med['before']['cpu_s']:6.2f} -> {med['now']['cpu_s']:6.2f} s, longest silence "
                  f"{med['before']['silent_s']:6.2f} -> {med['now']['silent_s']:6.2f} s (medians of {args.repeats})",
                  flush=True)
    args.out.parent.mkdir(exist_ok=True)
    record = {**header("commands"), "before": args.before, "repeats": args.repeats, "report_workers": args.workers,
              "rows": rows,
              "load_after": os.getloadavg()[0]}
    args.out.write_text(json.dumps(record, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
