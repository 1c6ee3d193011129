"""Campaign throughput: how much of a campaign of many short native runs is spent outside the engines.

Runs one campaign of ``--runs`` short native runs (q1d, 160 Hz, ``--periods`` periods each) with
``--workers`` workers, for each pdsim given with ``--pdsim`` (a checkout to put first on the path;
default this one), interleaved ``--repeats`` times. For each: the campaign's wall time, the
engines' own wall time summed over the runs (``engine_wall_s`` of each run's provenance: settle and
drive, not compilation, analysis or files), and the share outside the engines,
1 - sum(engine) / (workers x wall).

    .venv/bin/python benchmarks/bench_campaign.py [--runs 16] [--periods 400] [--workers 2]
        [--pdsim /path/to/old/checkout ...]

writes benchmarks/results/campaign.json and prints a table.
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

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results" / "campaign.json"

CAMPAIGN = """
description = "throughput benchmark"
output = "out"
[base]
engine = "native"
confinement = "q1d"
frequency_hz = 160
periods = {periods}
transient = 10
[sweep]
accel_g = [{accels}]
"""


def _one(pdsim_root: Path, runs: int, periods: int, workers: int) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench-campaign-") as tmp:
        path = Path(tmp) / "c.toml"
        accels = ", ".join(f"{2.0 + 0.25 * k:g}" for k in range(runs))
        path.write_text(CAMPAIGN.format(periods=periods, accels=accels))
        env = dict(os.environ, PYTHONPATH=str(pdsim_root))
        start = time.monotonic()
        subprocess.run([sys.executable, "-m", "pdsim.cli", "-q", "campaign", "run", str(path), "--workers",
                        str(workers)], cwd=tmp, env=env, check=True, stdout=subprocess.DEVNULL)
        wall = time.monotonic() - start
        engine = 0.0
        pids = set()
        for prov in (Path(tmp) / "out" / "runs").glob("*/provenance.json"):
            data = json.loads(prov.read_text())
            engine += data["engine_wall_s"]
            pids.add(data["pid"])
    return {"wall_s": wall, "engine_s": engine, "outside_share": 1 - engine / (workers * wall),
            "worker_processes": len(pids)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--periods", type=int, default=400)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--pdsim", action="append", type=Path, help="another pdsim checkout to compare")
    args = ap.parse_args(argv)
    roots = [ROOT] + [p.resolve() for p in (args.pdsim or [])]
    samples = {str(r): [] for r in roots}
    for rep in range(args.repeats):
        for root in roots:
            samples[str(root)].append(_one(root, args.runs, args.periods, args.workers))
            s = samples[str(root)][-1]
            print(f"repeat {rep + 1}, {root}: {s['wall_s']:.1f} s wall, {s['engine_s']:.1f} s in engines, "
                  f"{100 * s['outside_share']:.1f} % outside, {s['worker_processes']} worker processes", flush=True)
    out = {"date_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()), "runs": args.runs,
           "periods": args.periods, "workers": args.workers, "repeats": args.repeats, "load_1min": os.getloadavg()[0],
           "cases": {}}
    for root, runs in samples.items():
        out["cases"][root] = {
            "median_wall_s": statistics.median(r["wall_s"] for r in runs),
            "median_engine_s": statistics.median(r["engine_s"] for r in runs),
            "median_outside_share": statistics.median(r["outside_share"] for r in runs),
            "worker_processes": runs[-1]["worker_processes"], "repeats": runs,
        }
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=2) + "\n")
    print(f"\n{'pdsim':<40} {'wall s':>8} {'engines s':>10} {'outside':>8} {'workers':>8}")
    for root, c in out["cases"].items():
        print(f"{root:<40} {c['median_wall_s']:8.1f} {c['median_engine_s']:10.1f} "
              f"{100 * c['median_outside_share']:7.1f}% {c['worker_processes']:8d}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
