"""What a bigger damper costs: a 3d box of 2,000, 20,000 and more spheres, LIGGGHTS serially and on two
processes (``mpirun -np 2``), the native engine on one thread and on two beside them.

The boxes are the paper's 3d box widened so the bed keeps its depth (about 9 layers), and the primary
system grows with the bed (M, K and C times N/250), so that m_p/M and f_0 stay the paper's and the
drive reaches its A_gamma/g (3.4 g at 160 Hz). Each run settles for ``--settle-s`` and is driven for
``--periods`` periods; the figure is the cost of a drive step (LIGGGHTS's own loop time of the drive;
the native engine's wall time of the drive, compilation excluded), median over ``--repeats`` runs,
the cases interleaved. The default settling (0.01 s) leaves the spheres falling from their lattice, a
bed in flight with few contacts; ``--settle-s 0.12`` lets it come to rest first, a bed in contact,
where the contacts' arithmetic costs most. The machine is shared (2 cores): the ratios are what to read.

The native rows of two threads take the blocked path at every size (the engine itself takes it from
``BLOCKED_MIN_SPHERES`` on), so the table shows where it pays. Each native run is a fresh process, so
its peak resident memory is its own: the table gives it, and the
memory per sphere above the peak of a run of the smallest bed asked for. ``--native-only`` sizes run the
native engine alone (LIGGGHTS at 100,000 spheres would take hours).

    .venv/bin/python benchmarks/bench_size.py [--sizes 2000 20000] [--native-only 100000] [--repeats 3]
        [--periods 2] [--settle-s 0.01] [--threads 1 2]

writes benchmarks/results/size.json (``--out``) and prints a table. About 12 minutes with the defaults.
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
from _record import header, run_child  # noqa: E402

RESULTS = Path(__file__).parent / "results" / "size.json"
ROOT = Path(__file__).resolve().parent.parent
PAPER_N, PAPER_BOX_M = 250, 0.0366
LIGGGHTS_CASES = (("liggghts serial", ""), ("liggghts mpirun -np 2", "mpirun -np 2"))


def config_for(n: int, periods: int, settle_s: float = 0.01):
    from pdsim.model.config import RunConfig

    scale = n / PAPER_N
    # same depth: the footprint grows with N (the paper's 250 spheres fill ~12 layers of 6 x 6 diameters)
    width = PAPER_BOX_M * scale ** 0.5
    base = RunConfig(confinement="3d", frequency_hz=160.0, accel_g=3.4)
    p = base.primary
    return RunConfig(confinement="3d", frequency_hz=160.0, accel_g=3.4, particles=n, box_m=(width, width),
                     periods=periods, transient=0, samples_per_period=20, settle_s=settle_s,
                     primary={"mass_kg": p.mass_kg * scale, "stiffness_N_m": p.stiffness_N_m * scale,
                              "damping_N_s_m": p.damping_N_s_m * scale, "gravity_m_s2": p.gravity_m_s2})


def us_per_step(config, engine, workdir: Path) -> float:
    """Drive microseconds per step of one run: the engine's own loop time of the drive phase."""
    from pdsim import model
    from pdsim.rundir.layout import RunDir

    setup = model.setup(config)
    out = engine.run(setup, RunDir(workdir))
    return 1e6 * out.timings["loop_s"][-1] / setup.time.drive_steps


def native_child(n: int, periods: int, settle_s: float, threads: int) -> None:
    """In the child process: one native run, its cost per drive step as JSON on stdout."""
    from pdsim import engines
    from pdsim.engines.native import engine as native

    # on several threads the blocked path at every size, so the table shows where it pays
    # (the engine takes it from BLOCKED_MIN_SPHERES spheres on)
    native.BLOCKED_MIN_SPHERES = 1 if threads > 1 else native.BLOCKED_MIN_SPHERES
    engine = engines.get("native", threads=threads)
    config = config_for(n, periods, settle_s)
    engine.warm_up(configs=[config])  # compiling is not the run's cost
    with tempfile.TemporaryDirectory() as tmp:
        print(json.dumps({"us_per_step": us_per_step(config, engine, Path(tmp) / "run")}))


def native_case(n: int, periods: int, settle_s: float, threads: int) -> tuple[float, float]:
    """A native run in a fresh process: its cost per drive step (us) and its peak memory (MB)."""
    code = (f"import sys; sys.path.insert(0, {str(Path(__file__).resolve().parent)!r}); import bench_size; "
            f"bench_size.native_child({n}, {periods}, {settle_s!r}, {threads})")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    status, out, err, peak_mb = run_child([sys.executable, "-c", code], env=env, cwd=ROOT)
    if status != 0:
        raise SystemExit(f"the native run of {n} spheres on {threads} threads failed:\n{err[-2000:]}")
    return json.loads(out.strip().splitlines()[-1])["us_per_step"], peak_mb


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2000, 20000])
    parser.add_argument("--native-only", type=int, nargs="*", default=[100000], metavar="SIZE",
                        help="sizes run by the native engine alone (default 100000)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--periods", type=int, default=2)
    parser.add_argument("--settle-s", type=float, default=0.01, help="settling before the drive (default 0.01 s, "
                        "a bed in flight; 0.12 s: a bed at rest)")
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="native thread counts (default 1 2)")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    from pdsim import engines
    from pdsim.engines.native import engine as native
    from pdsim.model import build
    from pdsim.rundir.layout import write_json

    native.warm_up(print, blocked=True)
    cases = {n: ([c for c, _ in LIGGGHTS_CASES] if n in args.sizes else [])
             + [f"native {t} thread{'s' if t > 1 else ''}" for t in args.threads]
             for n in sorted(set(args.sizes) | set(args.native_only))}
    costs: dict[tuple[int, str], list[float]] = {}
    peaks: dict[tuple[int, str], list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n, names in cases.items():
            config = config_for(n, args.periods, args.settle_s)
            for repeat in range(args.repeats):
                for name in names:
                    start = time.monotonic()
                    if name.startswith("liggghts"):
                        launcher = dict(LIGGGHTS_CASES)[name]
                        engine = engines.get("liggghts", launcher=launcher or None)
                        cost = us_per_step(config, engine, Path(tmp) / f"{n}-{repeat}-{name.replace(' ', '_')}")
                    else:
                        cost, peak = native_case(n, args.periods, args.settle_s, int(name.split()[1]))
                        peaks.setdefault((n, name), []).append(peak)
                    costs.setdefault((n, name), []).append(cost)
                    print(f"N={n:6d} {name:<22} repeat {repeat + 1}: {cost:10.1f} us/step "
                          f"({time.monotonic() - start:.0f} s with set-up and settling)", flush=True)
    smallest = min(cases)
    base_peak = {name: statistics.median(peaks[(smallest, name)]) for name in cases[smallest] if (smallest, name) in peaks}
    table = []
    for n, names in cases.items():
        grid = build.setup(config_for(n, 1, args.settle_s)).time
        reference = statistics.median(costs[(n, "liggghts mpirun -np 2")]) if n in args.sizes else None
        for name in names:
            med = statistics.median(costs[(n, name)])
            row = {"spheres": n, "engine": name, "us_per_step_median": med, "us_per_step_all": costs[(n, name)],
                   "us_per_sphere_step": med / n,
                   "speed_vs_liggghts_np2": None if reference is None else reference / med,
                   "seconds_per_period_160hz": med * 1e-6 * grid.steps_per_period,
                   "hours_per_13_12_s": med * 1e-6 * 13.12 / grid.dt_s / 3600}
            if (n, name) in peaks:
                peak = statistics.median(peaks[(n, name)])
                row["peak_mb"] = peak
                row["kb_per_sphere_above_smallest"] = (None if n == smallest
                                                       else 1024 * (peak - base_peak[name]) / (n - smallest))
            table.append(row)
    print(f"\n{'spheres':>8} {'engine':<22} {'us/step':>10} {'us/sphere-step':>15} {'x LIGGGHTS -np 2':>17} "
          f"{'h per 13.12 s':>14} {'peak MB':>8} {'kB/sphere':>10}")
    for r in table:
        speed = "" if r["speed_vs_liggghts_np2"] is None else f"{r['speed_vs_liggghts_np2']:.2f}"
        per = r.get("kb_per_sphere_above_smallest")
        print(f"{r['spheres']:8d} {r['engine']:<22} {r['us_per_step_median']:10.1f} {r['us_per_sphere_step']:15.4f} "
              f"{speed:>17} {r['hours_per_13_12_s']:14.2f} {r.get('peak_mb', float('nan')):8.0f} "
              f"{'' if per is None else f'{per:.2f}':>10}")
    write_json(args.out, {
        **header("bench_size.py"),
        "liggghts": engines.get("liggghts").version() if args.sizes else None,
        "native": engines.get("native").version(),
        "periods": args.periods, "repeats": args.repeats, "settle_s": args.settle_s, "rows": table,
    })
    print(f"written: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
