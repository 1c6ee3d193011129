"""What particle output (``--dump-every``) costs: the same run with and without it, both engines.

q2d at 160 Hz, 3.4 g (250 spheres), ``--periods`` periods after 2 discarded, 200 samples a period;
particle output every 10 samples (20 frames a period) and every 50 (4 a period). The figure is the
whole run's wall time (``simulate``: engine, analysis and the dump files), median over
``--repeats`` runs, the cases interleaved; plus the size of ``dump/`` per frame. The machine is
shared (2 cores): read the ratios.

    .venv/bin/python benchmarks/bench_dump.py [--repeats 3] [--periods 10]

writes benchmarks/results/dump.json and prints a table.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from pdsim import engines
from pdsim.model.config import RunConfig
from pdsim.engines.native import engine as native
from pdsim.run import simulate
from pdsim.rundir.layout import write_json

from _record import header

RESULTS = Path(__file__).parent / "results" / "dump.json"
EVERY = (None, 50, 10)


def size_mb(path: Path) -> float:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) / 1e6


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--periods", type=int, default=10)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    native.compile_seconds()
    walls: dict = {}
    sizes: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(args.repeats):
            for name in ("native", "liggghts"):
                config = RunConfig(confinement="q2d", frequency_hz=160.0, accel_g=3.4, engine=name,
                                   periods=args.periods, transient=2, settle_s=0.02)
                for every in EVERY:
                    where = Path(tmp) / f"{name}-{every}-{repeat}"
                    start = time.monotonic()
                    simulate(config, where, engine=engines.get(name), dump_every=every)
                    wall = time.monotonic() - start
                    walls.setdefault((name, every), []).append(wall)
                    if every is not None:
                        frames = (args.periods + 2) * config.samples_per_period // every
                        sizes[(name, every)] = (size_mb(where / "dump") / frames, frames)
                    print(f"{name:9s} dump every {str(every):>4s}: {wall:6.2f} s", flush=True)
    rows = []
    for name in ("native", "liggghts"):
        plain = statistics.median(walls[(name, None)])
        for every in EVERY:
            med = statistics.median(walls[(name, every)])
            row = {"engine": name, "dump_every_samples": every, "wall_s_median": med, "wall_s_all": walls[(name, every)],
                   "ratio_to_no_dump": med / plain}
            if every is not None:
                per_frame, frames = sizes[(name, every)]
                row.update({"frames": frames, "mb_per_frame": per_frame,
                            "ms_per_frame": 1e3 * (med - plain) / frames})
            rows.append(row)
    print(f"\n{'engine':9s} {'every':>6s} {'wall s':>8s} {'x plain':>8s} {'frames':>7s} {'ms/frame':>9s} {'MB/frame':>9s}")
    for r in rows:
        print(f"{r['engine']:9s} {str(r['dump_every_samples']):>6s} {r['wall_s_median']:8.2f} {r['ratio_to_no_dump']:8.2f} "
              f"{r.get('frames', ''):>7} {r.get('ms_per_frame', float('nan')):9.1f} {r.get('mb_per_frame', float('nan')):9.3f}")
    write_json(args.out, {
        **header("bench_dump.py"),
        "case": "q2d, 160 Hz, 3.4 g, 250 spheres", "periods": args.periods, "repeats": args.repeats, "rows": rows,
    })
    print(f"written: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
