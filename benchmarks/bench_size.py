"""What a bigger damper costs: a 3d box of 2,000 and of 20,000 spheres, LIGGGHTS serially and on
two processes (``mpirun -np 2``), the native engine beside them.

The boxes are the paper's 3d box widened so the bed keeps its depth (about 9 layers), and the primary
system grows with the bed (M, K and C times N/250), so that m_p/M and f_0 stay the paper's and the
drive reaches its A_gamma/g (3.4 g at 160 Hz). Each run settles for 0.01 s and is driven for
``--periods`` periods; the figure is the cost of a drive step (LIGGGHTS's own loop time of the drive;
the native engine's wall time of the drive, compilation excluded), median over ``--repeats`` runs,
the cases interleaved. The machine is shared (2 cores): the ratios are what to read.

    .venv/bin/python benchmarks/bench_size.py [--sizes 2000 20000] [--repeats 3] [--periods 2]

writes benchmarks/results/size.json and prints a table.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from pdsim import engines, model
from pdsim.model.config import RunConfig
from pdsim.engines.native import engine as native
from pdsim.rundir.layout import RunDir, write_json

from _record import header

RESULTS = Path(__file__).parent / "results" / "size.json"
PAPER_N, PAPER_BOX_M = 250, 0.0366
CASES = (("liggghts", ""), ("liggghts", "mpirun -np 2"), ("native", None))


def config_for(n: int, periods: int) -> RunConfig:
    scale = n / PAPER_N
    # same depth: the footprint grows with N (the paper's 250 spheres fill ~12 layers of 6 x 6 diameters)
    width = PAPER_BOX_M * scale ** 0.5
    base = RunConfig(confinement="3d", frequency_hz=160.0, accel_g=3.4)
    p = base.primary
    return RunConfig(confinement="3d", frequency_hz=160.0, accel_g=3.4, particles=n, box_m=(width, width),
                     periods=periods, transient=0, samples_per_period=20, settle_s=0.01,
                     primary={"mass_kg": p.mass_kg * scale, "stiffness_N_m": p.stiffness_N_m * scale,
                              "damping_N_s_m": p.damping_N_s_m * scale, "gravity_m_s2": p.gravity_m_s2})


def label(name: str, launcher: str | None) -> str:
    return f"{name} {launcher}".strip() if launcher else ("liggghts serial" if name == "liggghts" else name)


def us_per_step(config: RunConfig, name: str, launcher: str | None, workdir: Path) -> float:
    """Drive microseconds per step of one run: the engine's own loop time of the drive phase."""
    eng = engines.get(name, launcher=launcher) if name == "liggghts" else engines.get(name)
    setup = model.setup(config)
    run_dir = RunDir(workdir)
    out = eng.run(setup, run_dir)
    return 1e6 * out.timings["loop_s"][-1] / setup.time.drive_steps


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2000, 20000])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--periods", type=int, default=2)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    native.compile_seconds()
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.sizes:
            config = config_for(n, args.periods)
            for repeat in range(args.repeats):
                for name, launcher in CASES:
                    key = (n, label(name, launcher))
                    start = time.monotonic()
                    cost = us_per_step(config, name, launcher, Path(tmp) / f"{n}-{repeat}-{key[1].replace(' ', '_')}")
                    rows.setdefault(key, []).append(cost)
                    print(f"N={n:6d} {key[1]:<22} repeat {repeat + 1}: {cost:10.1f} us/step "
                          f"({time.monotonic() - start:.0f} s with set-up and settling)", flush=True)
    table = []
    for n in args.sizes:
        serial = statistics.median(rows[(n, "liggghts serial")])
        for name, launcher in CASES:
            costs = rows[(n, label(name, launcher))]
            med = statistics.median(costs)
            table.append({"spheres": n, "engine": label(name, launcher), "us_per_step_median": med,
                          "us_per_step_all": costs, "us_per_sphere_step": med / n,
                          "speed_vs_liggghts_serial": serial / med,
                          "seconds_per_period_160hz": med * 1e-6 * model.setup(config_for(n, 1)).time.steps_per_period,
                          "hours_per_13_12_s": med * 1e-6 * 13.12 / model.setup(config_for(n, 1)).time.dt_s / 3600})
    print(f"\n{'spheres':>8} {'engine':<22} {'us/step':>10} {'us/sphere-step':>15} {'x serial':>9} {'s/period':>9} {'h per 13.12 s':>14}")
    for r in table:
        print(f"{r['spheres']:8d} {r['engine']:<22} {r['us_per_step_median']:10.1f} {r['us_per_sphere_step']:15.3f} "
              f"{r['speed_vs_liggghts_serial']:9.2f} {r['seconds_per_period_160hz']:9.2f} {r['hours_per_13_12_s']:14.1f}")
    write_json(args.out, {
        **header("bench_size.py"),
        "liggghts": engines.get("liggghts").version(), "native": engines.get("native").version(),
        "periods": args.periods, "repeats": args.repeats, "rows": table,
    })
    print(f"written: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
