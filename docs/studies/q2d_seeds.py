"""q2d at 160 Hz, 6 g: the engines compared over 36 seeds, and the mean m/m_p per window of periods.

    .venv/bin/python docs/studies/q2d_seeds.py

Reads crossval_seeds.toml and crossval_q2d_6g_more.toml (seeds 1-12, t_c/50), crossval_q2d_6g_24more.toml
(seeds 13-36, both engines, t_c/20) and crossval_q2d_6g_24more_dt50.toml (seeds 13-36, native, t_c/50);
writes docs/results/tables/crossval_q2d_6g_36seeds.json and prints the tables of docs/crossval.md.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from pdsim.analysis import statistics  # noqa: E402
from pdsim.studies.paper import study  # noqa: E402

SETS = {
    # made when 'auto' was t_c/50: their runs no longer match those campaign files, so the tables
    # collected then are read (beside their runs/)
    "seeds 1-12, t_c/50": ["runs/campaigns/crossval_seeds/crossval_seeds.csv",
                           "runs/campaigns/crossval_q2d_6g_more/crossval_q2d_6g_more.csv"],
    "seeds 13-36, t_c/20": ["campaigns/crossval_q2d_6g_24more.toml"],
    "seeds 13-36, t_c/50": ["campaigns/crossval_q2d_6g_24more_dt50.toml"],
}
WINDOWS = [(0, 10), (10, 20), (20, 30), (30, 50), (50, 100), (100, 200), (200, 350)]


def window_m(run_dir: str, mass_kg: float, mp_kg: float, lo: int, hi: int) -> float:
    """m/m_p over drive periods [lo, hi) from the per-period fundamentals of Eqs. (9)-(10)."""
    p = np.load(Path(run_dir) / "periods.npz")
    return (abs(p["force"][lo:hi].mean()) / abs(p["accel"][lo:hi].mean()) - mass_kg) / mp_kg


def main() -> int:
    record = {}
    for name, files in SETS.items():
        runs = study.load([ROOT / f for f in files]).where(
            confinement="q2d", frequency_hz=160.0, target_accel_g=6.0).runs
        for engine, group in runs.groupby("engine"):
            m = statistics.pool(group["m_over_mp"], group["m_over_mp_err"])
            eta = statistics.pool(group["eta_over_mass_ratio"], group["eta_over_mass_ratio_err"])
            windows = {f"{lo}-{hi}": [window_m(r.run_dir, r.mass_kg, r.mp_kg, lo, hi) for r in group.itertuples()]
                       for lo, hi in WINDOWS}
            record[f"{name}, {engine}"] = {
                "seeds": int(len(group)), "dt_s": float(group["dt_s"].iloc[0]),
                "m_over_mp": m.mean, "m_over_mp_seed_err": m.seed_error, "m_over_mp_seed_sd": float(group["m_over_mp"].std()),
                "m_over_mp_scatter": m.scatter, "eta_over_mass_ratio": eta.mean, "eta_over_mass_ratio_seed_err": eta.seed_error,
                "windows": {k: [float(np.mean(v)), float(np.std(v, ddof=1) / math.sqrt(len(v)))] for k, v in windows.items()},
            }
    print("| seeds, dt | engine | seeds | m/m_p | seed sd | η/(m_p/M) |\n| --- | --- | --- | --- | --- | --- |")
    for key, r in record.items():
        name, engine = key.rsplit(", ", 1)
        print(f"| {name} | {engine} | {r['seeds']} | {r['m_over_mp']:.4f} ± {r['m_over_mp_seed_err']:.4f} | "
              f"{r['m_over_mp_seed_sd']:.3f} | {r['eta_over_mass_ratio']:.3f} ± {r['eta_over_mass_ratio_seed_err']:.3f} |")
    for a, b in (("seeds 1-12, t_c/50, native", "seeds 1-12, t_c/50, liggghts"),
                 ("seeds 13-36, t_c/20, native", "seeds 13-36, t_c/20, liggghts"),
                 ("seeds 13-36, t_c/50, native", "seeds 13-36, t_c/20, native")):
        d = record[a]["m_over_mp"] - record[b]["m_over_mp"]
        e = math.hypot(record[a]["m_over_mp_seed_err"], record[b]["m_over_mp_seed_err"])
        record[f"{a} minus {b}"] = [d, e]
        print(f"{a} − {b}: {d:+.4f} ± {e:.4f} ({d / e:+.1f}σ)")
    print("\n| periods | " + " | ".join(k for k, r in record.items() if isinstance(r, dict)) + " |")
    for lo, hi in WINDOWS:
        key = f"{lo}-{hi}"
        print(f"| {key} | " + " | ".join(f"{r['windows'][key][0]:.3f} ± {r['windows'][key][1]:.3f}"
                                         for r in record.values() if isinstance(r, dict)) + " |")
    out = ROOT / "docs" / "results" / "tables" / "crossval_q2d_6g_36seeds.json"
    out.write_text(json.dumps(record, indent=1) + "\n")
    print(f"\nrecord: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
