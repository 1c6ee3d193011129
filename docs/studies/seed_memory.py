"""How long does a seed remember its packing? m/m_p of each seed in consecutive windows of a long run.

    .venv/bin/python docs/studies/seed_memory.py campaigns/calibration_q1d_10k.toml [--window 2000]

Prints each seed's m/m_p per window (from the per-period fundamentals of Eqs. 9-10), the correlation
across seeds between windows, and the spread across seeds against the spread within a seed;
writes docs/results/tables/<campaign>_memory.json.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from pdsim.studies.paper import study  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("campaign", type=Path)
    parser.add_argument("--window", type=int, default=2000, help="periods per window (default 2000)")
    args = parser.parse_args()
    runs = study.load([args.campaign]).runs.sort_values("seed")
    table = []
    for run in runs.itertuples():
        p = np.load(Path(run.run_dir) / "periods.npz")
        force, accel = p["force"][int(run.transient_periods):], p["accel"][int(run.transient_periods):]
        edges = range(0, force.size - args.window + 1, args.window)
        table.append([(abs(force[a:a + args.window].mean()) / abs(accel[a:a + args.window].mean()) - run.mass_kg)
                      / run.mp_kg for a in edges])
    w = np.array(table)
    corr_next = [float(np.corrcoef(w[:, i], w[:, i + 1])[0, 1]) for i in range(w.shape[1] - 1)]
    corr_first_last = float(np.corrcoef(w[:, 0], w[:, -1])[0, 1])
    record = {
        "campaign": str(args.campaign), "window_periods": args.window, "seeds": int(w.shape[0]),
        "m_over_mp_by_seed_and_window": w.round(4).tolist(),
        "corr_next_window": corr_next,
        "corr_first_last": corr_first_last,
        "sd_across_seeds_per_window": w.std(axis=0, ddof=1).round(4).tolist(),
        "mean_sd_within_seed": float(w.std(axis=1, ddof=1).mean()),
        "median_run_error_of_the_whole_run": float(runs["m_over_mp_err"].median()),
    }
    for seed, row in zip(runs["seed"], w):
        print(f"seed {seed:3d}: " + " ".join(f"{v:.3f}" for v in row))
    print(json.dumps({k: v for k, v in record.items() if k != "m_over_mp_by_seed_and_window"}, indent=1))
    out = ROOT / "docs" / "results" / "tables" / f"{args.campaign.stem}_memory.json"
    out.write_text(json.dumps(record, indent=1) + "\n")
    print(f"record: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
