"""Whole runs of the paper's bed, the native engine against LIGGGHTS, side by side in one run.

A whole run is one fresh ``pdsim run`` process of the paper's operating point, the same configuration for
both engines: 160 Hz, A_gamma/g = 3.4, the coupled drive, dt ``auto``, the paper's 0.1 s of settling, a
99-period transient and 100 analysed periods (the shortest run of the paper's 160 Hz ensembles,
campaigns/fig2_160hz_ensembles.toml), in 3d (250 spheres) and q1d (15 spheres). Its time is everything
the process does: the interpreter's start, the imports, the kernels' load from numba's cache (warmed
before the clock by one untimed run of each bed), settling, drive, writing the series, the analysis.
Wall and CPU seconds (user + system, LIGGGHTS's own process included). The engines alternate, each bed
``--repeats`` times; figures are medians, ratios LIGGGHTS over native of the medians.

``--phases`` also runs each engine's bed once more through the same ``main`` with a clock on its parts
(start-up and imports, the kernels' load, settling, drive, series, analysis), printed and stored beside the
timed runs: where a whole run's time goes.

    .venv/bin/python benchmarks/bench_whole.py [--repeats 5] [--phases] [--vs OLD_CHECKOUT]

writes benchmarks/results/whole.json (or ``--out``) and whether each goal is met.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _record  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "results" / "whole.json"
POINT = ["--frequency", "160", "--accel", "3.4", "--drive", "coupled", "--dt", "auto", "--settle", "0.1",
         "--transient", "99", "--periods", "100", "--seed", "1"]
BEDS = {"3d": 8.0, "q1d": 20.0}
"""Confinement -> the speed-up of whole runs asked of the native engine."""
ENGINES = ("liggghts", "native")


def run_argv(confinement: str, engine: str, workdir: Path) -> list[str]:
    return ["-m", "pdsim.cli", "-q", "run", "--confinement", confinement, *POINT, "--engine", engine,
            "--workdir", str(workdir)]


def timed_run(confinement: str, engine: str, pythonpath: Path) -> dict:
    """One whole ``pdsim run`` process: wall and CPU seconds."""
    with tempfile.TemporaryDirectory() as away:
        # run from elsewhere: ``python -m`` puts the working directory before PYTHONPATH
        code, _, err, wall, cpu = _record.run_timed([sys.executable, *run_argv(confinement, engine, Path(away) / "r")],
                                                    cwd=away, env={**os.environ, "PYTHONPATH": str(pythonpath)})
        if code != 0:
            raise SystemExit(f"{confinement} {engine} failed ({code}): {err[-2000:]}")
    return {"wall_s": wall, "cpu_s": cpu, "load": os.getloadavg()[0]}


def phases(confinement: str, engine: str) -> dict:
    """In this (fresh) process: ``pdsim.cli.main.main`` of the whole run, with a clock on its parts.

    Wraps functions only (the run computes what it computes); seconds since the process started."""
    born = _process_start_s()
    marks: dict[str, float] = {"interpreter": time.monotonic() - born}
    cpu0 = time.process_time()

    def clock(owner, name, label):
        inner = getattr(owner, name)

        def wrapped(*args, **kwargs):
            start, cpu = time.monotonic(), time.process_time()
            try:
                return inner(*args, **kwargs)
            finally:
                marks[label] = marks.get(label, 0.0) + time.monotonic() - start
                marks[label + " (CPU)"] = marks.get(label + " (CPU)", 0.0) + time.process_time() - cpu

        setattr(owner, name, wrapped)

    from pdsim.cli import main as cli_main
    import pdsim.run as run_mod
    from pdsim import analysis
    from pdsim.rundir import timeseries
    from pdsim.engines import registry

    # what a run imports anyway, before its options are parsed: the package, numpy, numba, pydantic
    marks["imports (pdsim, numpy, numba, pydantic)"] = time.monotonic() - born - marks["interpreter"]
    clock(cli_main, "build_parser", "parser (the run's options, pydantic schema)")
    clock(registry, "engine_class", "import the engine")
    clock(run_mod, "_run_held", "the run (engine, series, analysis)")
    clock(timeseries.TimeSeries, "save", "write timeseries.npz")
    clock(analysis, "analyse", "analysis")
    clock(analysis, "period_fundamentals", "period fundamentals")
    if engine == "native":
        from pdsim.engines.native import engine as native

        clock(native, "warm_up", "kernels' load (numba cache)")
        clock(native, "_settle", "native settling")
    else:
        from pdsim.engines.liggghts import engine as liggghts

        clock(liggghts, "execute", "the LIGGGHTS process (deck to exit)")
        clock(liggghts, "read_series", "reading LIGGGHTS's samples")
    program = hasattr(cli_main, "program")  # the code since the program froze its objects out of the collector
    if program:
        from pdsim.cli import common

        common.OWN_PROCESS = True
    with tempfile.TemporaryDirectory() as away:
        code = cli_main.main(run_argv(confinement, engine, Path(away) / "r")[2:])
        log = Path(away) / "r" / ("native.log" if engine == "native" else "log.liggghts")
        text = log.read_text() if log.exists() else ""
    marks["whole process (CPU)"] = time.process_time() - cpu0
    marks["whole process to exit"] = time.monotonic() - born
    marks["exit status"] = code
    if program:
        import gc

        gc.freeze()  # as pdsim.cli.main.program ends
    if engine == "native":
        for line in text.splitlines():
            if line.startswith("drive done in"):
                marks["native drive (log)"] = float(line.split()[3])
                marks["native drive kernel CPU (log)"] = float(line.split("(")[1].split()[0])
    else:
        loops = [float(line.split()[3]) for line in text.splitlines() if line.startswith("Loop time of")]
        marks["LIGGGHTS loops (log)"] = loops
    return marks


def _process_start_s() -> float:
    """This process's start on the monotonic clock (Linux: /proc's start time in clock ticks since boot)."""
    ticks = int(Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()[19])
    uptime = float(Path("/proc/uptime").read_text().split()[0])
    return time.monotonic() - (uptime - ticks / os.sysconf("SC_CLK_TCK"))


def _child_phases(confinement: str, engine: str, pythonpath: Path) -> dict:
    me = str(Path(__file__).resolve())
    with tempfile.TemporaryDirectory() as away:
        code, out, err, wall, cpu = _record.run_timed([sys.executable, me, "--one", confinement, engine], cwd=away,
                                                      env={**os.environ, "PYTHONPATH": str(pythonpath)})
    if code != 0:
        raise SystemExit(f"phases of {confinement} {engine} failed ({code}): {err[-2000:]}")
    return {**json.loads(out.strip().splitlines()[-1]), "child wall": wall, "child CPU (with LIGGGHTS)": cpu}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--beds", nargs="+", default=list(BEDS), choices=list(BEDS))
    ap.add_argument("--phases", action="store_true", help="also each engine's parts, once per bed")
    ap.add_argument("--vs", type=Path, help="another checkout whose native engine runs the same beds")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--one", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(phases(*args.one)))
        return 0
    codes = {"now": ROOT, **({"vs": args.vs.resolve()} if args.vs else {})}
    runs = [("liggghts", "now")] + [("native", code) for code in codes]
    out = {**_record.header("whole"), "repeats": args.repeats, "point": POINT,
           "checkouts": {k: str(v) for k, v in codes.items()}, "runs": {}, "phases": {}}
    for bed in args.beds:  # load or compile every kernel, and LIGGGHTS's pages, outside the clock
        for engine, code in runs:
            timed_run(bed, engine, codes[code])
    for repeat in range(args.repeats):
        for bed in args.beds:
            order = runs if repeat % 2 == 0 else runs[::-1]
            for engine, code in order:
                row = timed_run(bed, engine, codes[code])
                out["runs"].setdefault(f"{bed} {engine} {code}", []).append(row)
                print(f"[{repeat + 1}] {bed} {engine} ({code}): {row['wall_s']:.2f} s wall, {row['cpu_s']:.2f} s CPU,"
                      f" load {row['load']:.2f}", flush=True)
    if args.phases:
        for bed in args.beds:
            for engine, code in runs:
                out["phases"][f"{bed} {engine} {code}"] = _child_phases(bed, engine, codes[code])
    medians = {name: {k: statistics.median(r[k] for r in rows) for k in ("wall_s", "cpu_s")}
               for name, rows in out["runs"].items()}
    ratios, goals = {}, {}
    for bed, bound in BEDS.items():
        if bed not in args.beds:
            continue
        lig = medians[f"{bed} liggghts now"]
        for code in codes:
            nat = medians[f"{bed} native {code}"]
            ratios[f"{bed} {code}"] = {k: lig[k] / nat[k] for k in ("wall_s", "cpu_s")}
        value = ratios[f"{bed} now"]["cpu_s"]
        goals[f"{bed}: LIGGGHTS over native, whole runs (CPU)"] = {"value": value, "bound": f">= {bound}",
                                                                   "met": value >= bound,
                                                                   "wall": ratios[f"{bed} now"]["wall_s"]}
    out.update(medians=medians, ratios=ratios, goals=goals, load_after=os.getloadavg()[0])
    args.out.parent.mkdir(exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    for name, m in medians.items():
        print(f"{name:<24} {m['wall_s']:8.2f} s wall {m['cpu_s']:8.2f} s CPU")
    for name, phase in out["phases"].items():
        print(name)
        for k, v in phase.items():
            print(f"    {k:<48} {v if isinstance(v, list) else round(v, 3)}")
    for goal, g in goals.items():
        print(f"{goal:<50} {g['value']:6.2f}x CPU, {g['wall']:6.2f}x wall ({g['bound']}): "
              f"{'met' if g['met'] else 'missed'}")
    print(f"-> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
