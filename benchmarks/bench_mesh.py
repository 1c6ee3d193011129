"""What a mesh cavity and grains of several sizes cost the native engine, side by side in one run.

Three comparisons, each bed a fresh process, the cases alternating, ``--repeats`` times:

* the shipped STL pocket (36 spheres, hexagonal_prism_mm.stl at mesh_scale 0.001, 40 Hz, 4 g, 0.4 s of
  settling, 20 + ``--pocket-periods`` periods): whole ``pdsim run`` processes of the native engine
  against LIGGGHTS, wall and CPU seconds (user + system, LIGGGHTS's process included);
* the 250-sphere bed (160 Hz, 4 g, 0.1 s of settling, 5 + ``--periods`` periods) in the 384-sided
  cylinder's 770 triangles against the analytic cylinder;
* that bed of radii uniform over 2.5-3.5 mm against the paper's 3 mm, the same count, in the open box
  and in a mesh cavity (the pocket at twice its size); and the 3 mm bed given as one class of grains
  (the same bed through the code for several classes: that code's own cost).

The per-step figures are the engine's CPU seconds over its steps (settling and drive: a whole run's
engine, in the child's thread), and the drive's kernel CPU over its steps; the kernels are loaded before
the clock starts. ``--vs DIR`` runs the native beds with the pdsim of another checkout too (the code
before a change). Medians of the repeats; ratios are of the medians.

    .venv/bin/python benchmarks/bench_mesh.py [--repeats 5] [--vs OLD_CHECKOUT]    # about 15 minutes
    .venv/bin/python benchmarks/bench_mesh.py --skip-pocket --cases box "box mixed" ... --out FILE

writes benchmarks/results/mesh.json (or ``--out``) and prints the figures and whether each goal is met.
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
import _cases  # noqa: E402
import _record  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "benchmarks" / "results" / "mesh.json"
STEP_CASES = ("cylinder", "cylinder mesh", "box", "box mixed", "box as classes", "pocket x2", "pocket x2 mixed",
              "pocket x2 as classes")
GOALS = {
    "pocket: LIGGGHTS over native, whole runs (wall)": ("pocket_wall_speedup", ">=", 3.0),
    "mesh cylinder over analytic cylinder, per step of a whole run": ("cylinder mesh/cylinder", "<=", 2.0),
    # per drive step: an automatic settling lasts as long as each bed needs (0.45 s for the mixed bed in the
    # box, 0.1 s for one size), and a bed at rest costs more per step than one in flight
    "mixed over one size, per drive step, open box": ("box mixed/box, drive", "<=", 1.2),
    "mixed over one size, per drive step, mesh cavity": ("pocket x2 mixed/pocket x2, drive", "<=", 1.2),
}


def one(case: str, periods: int) -> dict:
    """Runs the named bed in this process with the pdsim on the path; its engine's costs."""
    from pdsim import model
    from pdsim.engines.native import engine
    from pdsim.model.config import RunConfig
    from pdsim.rundir.layout import RunDir

    config = RunConfig(engine="native", periods=periods, **_cases.CASES[case])
    setup = model.setup(config)
    engine.compile_seconds(not setup.spheres.single)  # loaded (or compiled) before the clock starts
    with tempfile.TemporaryDirectory() as tmp:
        start_cpu, start = time.thread_time(), time.monotonic()
        out = engine.run(setup, RunDir(Path(tmp)), None)
        cpu, wall = time.thread_time() - start_cpu, time.monotonic() - start
    drive_steps = setup.time.drive_steps
    steps = out.series.meta["settle_steps"] + drive_steps  # as settled (an automatic settling ends when measured)
    return {"case": case, "spheres": setup.spheres.count, "steps": steps, "drive_steps": drive_steps,
            "settle_s": out.series.meta["settle_time_s"],
            "cpu_s": cpu, "wall_s": wall, "drive_cpu_s": out.timings["drive_cpu_s"],
            "us_per_step": cpu / steps * 1e6, "drive_us_per_step": out.timings["drive_cpu_s"] / drive_steps * 1e6}


EXIT_INVALID = 5
"""``pdsim run``'s status for a run that finished but whose checks call it invalid (a bed judged not quite
settled after the fixed 0.4 s, as LIGGGHTS's pocket can be): a whole run all the same."""


def _child(argv, pythonpath: Path, finished=(0,)) -> tuple[dict | None, float, float, int]:
    """A child process of this Python with ``pythonpath`` first on the path: its JSON answer (the last
    line of its output, if any), wall and CPU seconds (a LIGGGHTS binary it ran included), exit status."""
    with tempfile.TemporaryDirectory() as away:
        # run from elsewhere: ``python -m`` puts the working directory before PYTHONPATH, and a checkout's
        # own folder would then import its pdsim whatever ``pythonpath`` says
        code, text, err, wall, cpu = _record.run_timed([sys.executable, *argv], cwd=away,
                                                       env={**os.environ, "PYTHONPATH": str(pythonpath)})
    if code not in finished:
        raise SystemExit(f"{argv} failed ({code}): {err[-2000:]}")
    last = text.strip().splitlines()[-1] if text.strip() else ""
    return (json.loads(last) if last.startswith("{") else None), wall, cpu, code


def pocket_run(engine: str, pythonpath: Path, periods: int) -> dict:
    """A whole ``pdsim run`` of the shipped pocket: wall and CPU seconds of the process."""
    with tempfile.TemporaryDirectory() as tmp:
        argv = ["-m", "pdsim.cli", "run", "--confinement", "3d", "--particles", "36", "--frequency", "40",
                "--accel", "4", "--settle", "0.4", "--transient", "20", "--periods", str(periods),
                "--set", "enclosure.shape=mesh", "--set", f"enclosure.mesh_file={_cases.POCKET_STL}",
                "--set", "enclosure.mesh_scale=0.001", "--engine", engine, "--workdir", str(Path(tmp) / "run")]
        _, wall, cpu, code = _child(argv, pythonpath, finished=(0, EXIT_INVALID))
    return {"wall_s": wall, "cpu_s": cpu, "exit_status": code}


def _median(rows, key):
    return statistics.median(r[key] for r in rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--periods", type=int, default=20, help="analysed periods of the 250-sphere beds")
    ap.add_argument("--pocket-periods", type=int, default=40, help="analysed periods of the pocket's runs")
    ap.add_argument("--vs", type=Path, help="another checkout whose native engine runs the same beds")
    ap.add_argument("--skip-pocket", action="store_true", help="only the per-step comparisons")
    ap.add_argument("--cases", nargs="+", default=STEP_CASES, choices=STEP_CASES, metavar="CASE",
                    help="the per-step beds (default: all)")
    ap.add_argument("--out", type=Path, default=OUT, help=f"the results file (default {OUT.relative_to(ROOT)})")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(one(args.one, args.periods)))
        return 0
    codes = {"now": ROOT, **({"vs": args.vs.resolve()} if args.vs else {})}
    out = {**_record.header("mesh"), "repeats": args.repeats, "periods": args.periods,
           "pocket_periods": args.pocket_periods, "checkouts": {k: str(v) for k, v in codes.items()},
           "pocket": {}, "per_step": {}}
    me = str(Path(__file__).resolve())
    for code, path in codes.items():  # compile or load every kernel variant once, outside the clock
        for case in ("box", "box mixed"):
            _child([me, "--one", case, "--periods", "1"], path)
    for repeat in range(args.repeats):
        if not args.skip_pocket:
            runs = [("liggghts", "now")] + [("native", code) for code in codes]
            for engine, code in runs:
                row = pocket_run(engine, codes[code], args.pocket_periods)
                out["pocket"].setdefault(f"{engine} {code}", []).append(row)
                print(f"[{repeat + 1}] pocket, {engine} ({code}): {row['wall_s']:.2f} s wall, {row['cpu_s']:.2f} s CPU",
                      flush=True)
        for case in args.cases:
            for code, path in codes.items():
                row, *_ = _child([me, "--one", case, "--periods", str(args.periods)], path)
                out["per_step"].setdefault(f"{case} {code}", []).append(row)
                print(f"[{repeat + 1}] {case} ({code}): {row['us_per_step']:.2f} us per step, "
                      f"{row['drive_us_per_step']:.2f} us per drive step", flush=True)
    figures = {}
    for name, rows in out["per_step"].items():
        figures[name] = {"us_per_step": _median(rows, "us_per_step"),
                         "drive_us_per_step": _median(rows, "drive_us_per_step")}
    ratios = {}
    for code in codes:
        for a, b in (("cylinder mesh", "cylinder"), ("box mixed", "box"), ("box as classes", "box"),
                     ("pocket x2 mixed", "pocket x2"), ("pocket x2 as classes", "pocket x2")):
            if f"{a} {code}" not in figures or f"{b} {code}" not in figures:
                continue
            ratios[f"{a}/{b} {code}"] = figures[f"{a} {code}"]["us_per_step"] / figures[f"{b} {code}"]["us_per_step"]
            ratios[f"{a}/{b} {code}, drive"] = (figures[f"{a} {code}"]["drive_us_per_step"]
                                                / figures[f"{b} {code}"]["drive_us_per_step"])
        if out["pocket"]:
            lig = out["pocket"]["liggghts now"]
            nat = out["pocket"][f"native {code}"]
            ratios[f"pocket_wall_speedup {code}"] = _median(lig, "wall_s") / _median(nat, "wall_s")
            ratios[f"pocket_cpu_speedup {code}"] = _median(lig, "cpu_s") / _median(nat, "cpu_s")
    if "vs" in codes:
        # this code against the other, bed by bed: below 1 is faster
        for case in args.cases:
            for key in ("us_per_step", "drive_us_per_step"):
                ratios[f"{case}: now/vs, {key}"] = figures[f"{case} now"][key] / figures[f"{case} vs"][key]
    out["medians"] = figures
    out["pocket_medians"] = {k: {"wall_s": _median(v, "wall_s"), "cpu_s": _median(v, "cpu_s")}
                             for k, v in out["pocket"].items()}
    out["ratios"] = ratios
    out["goals"] = {}
    for goal, (key, sense, bound) in GOALS.items():
        value = ratios.get(key.replace(",", " now,") if "," in key else f"{key} now")
        if value is None:
            continue
        met = value >= bound if sense == ">=" else value <= bound
        out["goals"][goal] = {"value": value, "bound": f"{sense} {bound}", "met": met}
    out["load_after"] = os.getloadavg()[0]
    args.out.parent.mkdir(exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    for name, value in ratios.items():
        print(f"{name:<45} {value:6.2f}")
    for goal, g in out["goals"].items():
        print(f"{goal:<55} {g['value']:6.2f} ({g['bound']}): {'met' if g['met'] else 'missed'}")
    print(f"-> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
