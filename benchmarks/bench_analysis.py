"""What a run's analysis costs after the engine: reading the series back, the fundamentals, m and eta.

Makes one native q1d run (160 Hz, 4 g, ``--periods`` analysed periods; 4000 by default, as
bench_campaign's runs) and then, for this checkout and each ``--vs`` checkout in turn, in a fresh
process each time: ``TimeSeries.load`` and ``analyse`` (what ``pdsim run`` does after the engine,
``period_fundamentals`` included), ``--repeats`` times inside the process after one warm-up, and the
first call alone (which pays the imports). CPU medians.

    .venv/bin/python benchmarks/bench_analysis.py [--periods 4000] [--repeats 5] [--vs OLD_CHECKOUT ...]

writes benchmarks/results/analysis.json and prints the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _record import header  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "analysis.json"

CHILD = r"""
import json, statistics, sys, time
from pathlib import Path
from pdsim import analysis, run
from pdsim.rundir.timeseries import TimeSeries
t0 = time.process_time()  # the interpreter and pdsim's modules (analysis's own imports come on its first call)
work, repeats = Path(sys.argv[1]), int(sys.argv[2])
config = run.load_config(work)

def once():
    a = time.process_time()
    series = TimeSeries.load(work / "timeseries.npz")
    b = time.process_time()
    periods = analysis.period_fundamentals(series, config)
    result = analysis.analyse(series, config, periods=periods)
    return b - a, time.process_time() - b, result

load_s, analyse_s, result = once()
first = {"start_s": t0, "load_s": load_s, "analyse_s": analyse_s}
loads, analyses = [], []
for _ in range(repeats):
    l, a, result = once()
    loads.append(l)
    analyses.append(a)
print(json.dumps({"first_call": first, "load_s": statistics.median(loads), "analyse_s": statistics.median(analyses),
                  "m_over_mp": result.m_over_mp, "m_over_mp_err": result.m_over_mp_err}))
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=int, default=4000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--vs", type=Path, action="append", default=[], help="another checkout to measure the same way")
    args = ap.parse_args(argv)
    packages = [ROOT] + [p.resolve() for p in args.vs]
    out = header("a run's analysis after the engine: TimeSeries.load + period_fundamentals + analyse") | {
        "periods": args.periods, "repeats": args.repeats, "cases": {}}
    with tempfile.TemporaryDirectory(prefix="bench-analysis-") as tmp:
        work = Path(tmp) / "run"
        print(f"making a q1d run of {args.periods} periods (about {args.periods / 300:.0f} s)", flush=True)
        from pdsim.cli.main import main as pdsim

        code = pdsim(["--quiet", "run", "--engine", "native", "--confinement", "q1d", "--frequency", "160", "--accel", "4",
                      "--periods", str(args.periods), "--workdir", str(work)])
        if code != 0:
            raise SystemExit(f"the run failed (exit {code})")
        for package in packages:
            env = dict(os.environ, PYTHONPATH=str(package))
            # run from the package's folder: `python -c` puts the working directory first on the path
            child = subprocess.run([sys.executable, "-c", CHILD, str(work), str(args.repeats)], env=env,
                                   cwd=package, capture_output=True, text=True)
            if child.returncode != 0:
                raise SystemExit(f"analysis failed with {package}:\n{child.stderr[-2000:]}")
            figures = json.loads(child.stdout.strip().splitlines()[-1])
            out["cases"][str(package)] = figures
            first = figures["first_call"]
            print(f"{str(package):<30} load {figures['load_s']:.3f} s  analyse {figures['analyse_s']:.3f} s  "
                  f"(first call: start {first['start_s']:.2f} s, load {first['load_s']:.3f} s, analyse "
                  f"{first['analyse_s']:.3f} s)  m/m_p {figures['m_over_mp']:.6f} ± {figures['m_over_mp_err']:.6f}",
                  flush=True)
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
