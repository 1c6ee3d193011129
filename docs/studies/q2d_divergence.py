"""Where do the two engines part in the 250-sphere q2d slot?

Runs the same q2d configuration (coupled drive, 160 Hz, 6 g, the full 250 spheres) through both
engines with dense sampling and reports, per sample, the largest difference of the observables both
engines record: box position, lowest and highest sphere, floor and wall forces. A model difference
shows as a jump of the difference well above rounding before chaos has amplified it; pure chaos as a
smooth exponential growth from ~1e-15 m. Writes q2d_divergence.png and .json beside this file.

    .venv/bin/python docs/studies/q2d_divergence.py [--periods 4] [--accel 6]
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from pdsim.model.config import RunConfig
from pdsim.run import simulate
from pdsim.rundir.timeseries import TimeSeries

HERE = Path(__file__).parent
COLUMNS = ("z_m", "z_low_m", "z_high_m", "fp_floor_N", "fp_wall_N")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--periods", type=int, default=4)
    parser.add_argument("--accel", type=float, default=6.0)
    parser.add_argument("--confinement", default="q2d")
    parser.add_argument("--particles", type=int, default=None)
    parser.add_argument("--settle", type=float, default=0.002,
                        help="settling time, s: short, so that both engines enter the drive in the same state")
    args = parser.parse_args(argv)
    base = dict(confinement=args.confinement, frequency_hz=160.0, accel_g=args.accel, periods=args.periods,
                transient=0, samples_per_period=1000, particles=args.particles, settle_s=args.settle)
    series = {}
    with tempfile.TemporaryDirectory() as tmp:
        for engine in ("liggghts", "native"):
            config = RunConfig(**base, engine=engine)
            simulate(config, Path(tmp) / engine)
            series[engine] = TimeSeries.load(Path(tmp) / engine / "timeseries.npz")
    t = series["liggghts"].column("t_s")
    diffs = {c: np.abs(series["native"].column(c) - series["liggghts"].column(c)) for c in COLUMNS}
    report = {"config": base, "first_sample_over": {},
              "liggghts_max_abs": {c: float(np.abs(series["liggghts"].column(c)).max()) for c in
                                   ("fp_floor_N", "fp_wall_N")}}
    for c, d in diffs.items():
        tol = 1e-9 if c.endswith("_m") else 1e-4
        over = np.flatnonzero(d > tol)
        report["first_sample_over"][c] = {
            "tolerance": tol, "sample": int(over[0]) if over.size else None,
            "t_s": float(t[over[0]]) if over.size else None,
            "max_before": float(d[: over[0]].max()) if over.size and over[0] > 0 else float(d.max()),
        }
    # how the position differences grow: log10 of the largest so far, per period
    spp = 1000
    report["log10_max_position_difference_per_period"] = [
        float(np.log10(max(1e-300, max(diffs[c][k * spp:(k + 1) * spp].max() for c in ("z_low_m", "z_high_m")))))
        for k in range(args.periods)]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.5))
    for c in COLUMNS:
        ax.semilogy(t * 1e3, np.maximum(diffs[c], 1e-18), lw=0.7, label=c)
    ax.axhline(1e-9, color="k", lw=0.6, ls="--")
    ax.set_xlabel("t since the drive started (ms)")
    ax.set_ylabel("|native - LIGGGHTS|")
    ax.set_title(f"{args.confinement}, {args.particles or 'all'} spheres, 160 Hz, {args.accel:g} g")
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    stem = HERE / f"{args.confinement}_divergence"
    fig.savefig(stem.with_suffix(".png"), dpi=120)
    stem.with_suffix(".json").write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
