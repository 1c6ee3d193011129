"""What the paper's two studies cost on this machine: Fig. 2 and Fig. 4 at full length, by engine,
time step, seeds and run length, from per-step costs measured here and now.

1. Per-step cost: for each engine, confinement and frequency of the two campaign files, one short
   run at a middle acceleration (160 Hz: 3.4 g, 8 Hz: 4.6 g) with the auto time step; the cost is
   the engine's own timing of its drive phase over its steps (wall clock, so other load on the
   machine inflates it: the load is recorded). A step costs the same whatever the time step, to
   first order, so the paper's dt is costed by its step count.
2. Run length: fixed, the campaign's periods (the paper's 13.12 s); adaptive, the periods a
   ``target_error`` run needs, n x (error / target)^2 from a pilot table of correlation-aware
   errors (``--pilot``, CSV with confinement, frequency_hz, accel_g, m_over_mp_err, n_periods),
   interpolated in log A_gamma/g per confinement and frequency, times 1.125 for the checks'
   overshoot, between ``--min-periods`` (the first check) and the 13.12 s cap. A confinement missing
   from the pilot at a frequency borrows the nearest one's (q2d from 3d), and the table says so.
3. Wall time: every run of the campaign (x seeds), its steps times its per-step cost plus a
   per-run overhead (``--overhead-s``), packed onto ``--workers`` cores longest first.

    .venv/bin/python benchmarks/bench_study.py [--target-error 0.01] [--workers 2]
        [--pilot docs/results/tables/crossval_seeds.csv --pilot runs/.../crossval_8hz_seeds.csv]

writes benchmarks/results/study.json and prints the table.
"""

from __future__ import annotations

import argparse
import heapq
import json
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from pdsim import engines, model
from pdsim.campaign import spec
from pdsim.model.config import RunConfig, paper_periods
from pdsim.rundir.layout import RunDir
from pdsim.model import drive, timestep

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results" / "study.json"
STUDIES = ("fig2_160hz.toml", "fig4_8hz.toml")
MID_ACCEL = {160.0: 3.4, 8.0: 4.6}
OVERSHOOT = 1.125
"""Mean overshoot of an adaptive run: checks come after at most another quarter of its periods."""
NEAREST = {"q2d": ("3d", "q1d"), "3d": ("q2d", "q1d"), "q1d": ("1d", "q2d"), "1d": ("q1d",)}


def per_step_us(engine: str, confinement: str, frequency_hz: float, workdir: Path) -> float:
    periods = 3 if frequency_hz > 50 else 1
    config = RunConfig(engine=engine, confinement=confinement, frequency_hz=frequency_hz,
                       accel_g=MID_ACCEL.get(frequency_hz, 4.0), periods=periods, transient=0, blocks=1,
                       settle_s=0.02)
    setup = model.setup(config)
    run_dir = RunDir(workdir / f"{engine}-{confinement}-{frequency_hz:g}")
    run_dir.claim(True)
    out = engines.get(engine).run(setup, run_dir)
    return 1e6 * out.timings["loop_s"][-1] / setup.time.drive_steps


def needed_periods(pilot: pd.DataFrame, confinement: str, frequency_hz: float, accel_g: float,
                   target: float) -> tuple[float, str]:
    """Periods to reach ``target`` at a point, and the pilot confinement it came from."""
    for source in (confinement,) + NEAREST.get(confinement, ()):
        rows = pilot[(pilot["confinement"] == source) & np.isclose(pilot["frequency_hz"], frequency_hz)]
        rows = rows[np.isfinite(rows["m_over_mp_err"]) & (rows["m_over_mp_err"] > 0)]
        if len(rows):
            need = rows["n_periods"] * (rows["m_over_mp_err"] / target) ** 2
            by_accel = need.groupby(rows["accel_g"]).median().sort_index()
            log_need = np.interp(math.log(accel_g), np.log(by_accel.index.to_numpy(float)),
                                 np.log(by_accel.to_numpy(float)))
            return float(math.exp(log_need)), source
    return math.nan, ""


def makespan(costs: list[float], workers: int) -> float:
    """Longest-first packing of run costs onto ``workers`` (a 4/3-optimal schedule)."""
    loads = [0.0] * workers
    for c in sorted(costs, reverse=True):
        heapq.heappush(loads, heapq.heappop(loads) + c)
    return max(loads)


def check(args, pilots) -> int:
    """Estimate a campaign that has been run, with the costs of the last study.json, against its runs."""
    from pdsim.campaign.runner import plan, survey

    last = json.loads(RESULTS.read_text())
    cost = {tuple(k.split("/")[:2]) + (float(k.split("/")[2]),): v for k, v in last["per_step_us"].items()}
    pilot = pd.concat([pd.read_csv(p) for p in pilots], ignore_index=True)
    pilot = pilot[pilot["row"] == "run"] if "row" in pilot.columns else pilot
    campaign, points = spec.load(args.check)
    planned = plan(campaign, points)
    inspections = survey(planned)
    rows = []
    for p in planned:
        c, result = p.point.config, inspections[p.key].result
        need, _ = needed_periods(pilot, c.confinement, c.frequency_hz, drive.target_accel_g(c), c.target_error or 1.0)
        periods = c.periods if not c.adaptive else int(min(c.planned_periods, max(c.periods, OVERSHOOT * need)))
        est = timestep.total_steps_for(c, periods) * cost[(c.engine, c.confinement, float(c.frequency_hz))] * 1e-6
        rows.append({"confinement": c.confinement, "accel_g": round(drive.target_accel_g(c), 3), "periods_estimated": periods,
                     "periods_run": result.n_periods if result else None, "run_s_estimated": est + args.overhead_s,
                     "engine_s_run": result.wall_s if result else None})
    table = pd.DataFrame(rows)
    print(table.round(2).to_string(index=False))
    print(f"\nestimated {table['run_s_estimated'].sum():.1f} s of runs, "
          f"{makespan(list(table['run_s_estimated']), args.workers):.1f} s on {args.workers} workers; "
          f"the runs took {table['engine_s_run'].sum():.1f} s in the engines")
    out = RESULTS.with_name("study_check.json")
    out.write_text(json.dumps({"date_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
                               "campaign": str(args.check), "runs": rows}, indent=2) + "\n")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target-error", type=float, default=0.01, help="absolute error of m/m_p (0.01)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 4])
    ap.add_argument("--overhead-s", type=float, default=0.5, help="per run outside the engine (bench_campaign)")
    ap.add_argument("--min-periods", type=int, nargs=2, default=[100, 20], metavar=("AT_160HZ", "AT_8HZ"),
                    help="periods an adaptive run analyses at least (its first check), at 160 and 8 Hz")
    ap.add_argument("--pilot", type=Path, action="append", help="CSV of correlation-aware errors")
    ap.add_argument("--engines", nargs="+", default=list(engines.names()))
    ap.add_argument("--check", type=Path, help="a campaign file that has been run: its estimate against the "
                    "wall time its runs took, from the per-step costs of the last study.json")
    args = ap.parse_args(argv)
    pilots = args.pilot or [ROOT / "docs" / "results" / "crossval_seeds.csv"]
    if args.check:
        return check(args, pilots)
    pilot = pd.concat([pd.read_csv(p) for p in pilots], ignore_index=True)
    if "row" in pilot.columns:
        pilot = pilot[pilot["row"] == "run"]
    pilot = pilot[pilot["status"] == "complete"] if "status" in pilot.columns else pilot

    studies = {name: spec.load(ROOT / "campaigns" / name)[1] for name in STUDIES}
    kinds = sorted({(p.config.confinement, float(p.config.frequency_hz)) for pts in studies.values() for p in pts})
    cost: dict[tuple, float] = {}
    with tempfile.TemporaryDirectory(prefix="bench-study-") as tmp:
        for engine in args.engines:
            for confinement, f in kinds:
                cost[(engine, confinement, f)] = per_step_us(engine, confinement, f, Path(tmp))
                print(f"per step: {engine:<8} {confinement:<4} {f:5g} Hz  {cost[(engine, confinement, f)]:7.3f} µs",
                      flush=True)

    rows, borrowed = [], set()
    for name, points in studies.items():
        for engine in args.engines:
            for dt in ("paper", "auto"):
                for length in ("fixed", "adaptive"):
                    run_s, periods_all = [], []
                    for p in points:
                        c = p.config.replace(dt=dt)
                        if length == "fixed":
                            periods = c.periods
                        else:
                            need, source = needed_periods(pilot, c.confinement, c.frequency_hz, drive.target_accel_g(c),
                                                          args.target_error)
                            if source and source != c.confinement:
                                borrowed.add((c.confinement, c.frequency_hz, source))
                            cap = paper_periods(c.frequency_hz, c.transient)
                            least = args.min_periods[0] if c.frequency_hz > 50 else args.min_periods[1]
                            periods = c.periods if math.isnan(need) else int(min(cap, max(least, OVERSHOOT * need)))
                        steps = timestep.total_steps_for(c, periods)
                        run_s.append(steps * cost[(engine, c.confinement, float(c.frequency_hz))] * 1e-6
                                     + args.overhead_s)
                        periods_all.append(periods)
                    for seeds in args.seeds:
                        wall = makespan(run_s * seeds, args.workers)
                        rows.append({"study": name, "engine": engine, "dt": dt, "length": length, "seeds": seeds,
                                     "runs": len(points) * seeds, "mean_periods": float(np.mean(periods_all)),
                                     "cpu_h": sum(run_s) * seeds / 3600, "wall_h": wall / 3600})
    table = pd.DataFrame(rows)
    both = (table.groupby(["engine", "dt", "length", "seeds"], as_index=False)[["cpu_h", "wall_h"]].sum()
            .assign(study="both"))
    out = {
        "date_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()), "load_1min": os.getloadavg()[0],
        "target_error": args.target_error, "workers": args.workers, "overhead_s": args.overhead_s,
        "pilots": [str(p) for p in pilots], "per_step_us": {"/".join(map(str, k)): v for k, v in cost.items()},
        "borrowed": sorted(f"{c} at {f:g} Hz from {s}" for c, f, s in borrowed),
        "estimates": table.to_dict(orient="records"), "both_studies": both.to_dict(orient="records"),
    }
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=2) + "\n")
    pd.set_option("display.width", 200)
    print(table.round(2).to_string(index=False))
    print("\nboth studies:")
    print(both.round(2).to_string(index=False))
    if borrowed:
        print("\nrun lengths borrowed from another confinement's pilot: " + "; ".join(out["borrowed"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
