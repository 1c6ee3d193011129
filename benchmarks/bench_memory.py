"""Peak resident memory of a native run at the paper's full length (13.12 s), against the same
process before the run (interpreter, numpy, pandas, numba, scipy, pymbar and the kernels loaded).

    .venv/bin/python benchmarks/bench_memory.py [--confinement 3d] [--frequency 160] [--accel 3.4]

writes benchmarks/results/memory_<confinement>.json and prints the figures.
"""

from __future__ import annotations

import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--confinement", default="3d")
    ap.add_argument("--frequency", type=float, default=160.0)
    ap.add_argument("--accel", type=float, default=3.4)
    args = ap.parse_args(argv)
    from pdsim import analysis  # noqa: F401  (everything a run imports, before the baseline)
    from pdsim.analysis import statistics  # noqa: F401  (everything a run imports, before the baseline)
    from pdsim.model.config import RunConfig, paper_periods
    from pdsim.engines.native import engine
    from pdsim.run import simulate

    engine.compile_seconds()
    transient = 20
    periods = paper_periods(args.frequency, transient)
    config = RunConfig(engine="native", confinement=args.confinement, frequency_hz=args.frequency,
                       accel_g=args.accel, transient=transient, periods=periods)
    baseline = _peak_mb()
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="bench-memory-") as tmp:
        result = simulate(config, Path(tmp) / "run")
    peak = _peak_mb()
    out = {"date_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()), "confinement": args.confinement,
           "frequency_hz": args.frequency, "accel_g": args.accel, "periods": periods, "samples":
           (transient + periods) * config.samples_per_period, "particles": result.particles,
           "baseline_mb": baseline, "peak_mb": peak, "run_mb": peak - baseline, "wall_s": time.monotonic() - start}
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / f"memory_{args.confinement}.json").write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
