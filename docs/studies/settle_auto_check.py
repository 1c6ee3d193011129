"""Do the paper's four boxes keep their shipped numbers when the bed settles until measured settled?
(docs/validation.md, "Run health").

Pools the seeds of campaigns/settle_auto_160hz.toml (settle_s = "auto") and of
campaigns/transient_auto_3d_160hz.toml (3d at low A_gamma/g, transient = "auto" too) and those of the shipped
Fig. 2 ensembles (settle_s = 0.1, from the results bundle) at the same points, all by the one pooling rule,
and compares them within their combined errors.

    .venv/bin/pdsim campaign run campaigns/settle_auto_160hz.toml --workers 2          # about 4 minutes
    .venv/bin/pdsim campaign run campaigns/transient_auto_3d_160hz.toml --workers 2    # about 3 minutes
    .venv/bin/python docs/studies/settle_auto_check.py              # writes settle_auto_check.json
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(__file__).with_suffix(".json")
QUANTITIES = ("m_over_mp", "eta_over_mass_ratio")
CAMPAIGNS = ("settle_auto_160hz.toml", "transient_auto_3d_160hz.toml")


def main() -> int:
    import pandas as pd

    from pdsim.analysis import pooling
    from pdsim.campaign.api import Campaign

    tables = []
    for name in CAMPAIGNS:
        table, _ = Campaign.from_file(ROOT / "campaigns" / name).tables()
        tables.append(table[table["status"] == "complete"].assign(campaign=name.removesuffix(".toml")))
    runs = pd.concat(tables, ignore_index=True)
    shipped = pd.read_csv(ROOT / "docs" / "results" / "bundle" / "runs.csv")
    shipped = shipped[(shipped["source"] == "fig2_160hz_ensembles") & (shipped["status"] == "complete")]
    rows = []
    for (campaign, confinement, accel), group in runs.groupby(["campaign", "confinement", "accel_g"]):
        old = shipped[(shipped["confinement"] == confinement) & ((shipped["accel_g"] - accel).abs() < 1e-9)]
        new_pool = pooling.point(group.to_dict("records"), QUANTITIES)
        old_pool = pooling.point(old.to_dict("records"), QUANTITIES)
        row = {"campaign": campaign, "transient": int(group["transient_periods"].iloc[0]),
               "confinement": confinement, "accel_g": float(accel), "seeds_auto": len(group),
               "pooled_auto": len(pooling.pooled_runs(group.to_dict("records"))), "seeds_shipped": len(old),
               "pooled_shipped": len(pooling.pooled_runs(old.to_dict("records"))),
               "settle_time_s": float(group["settle_time_s"].mean()) if "settle_time_s" in group else math.nan}
        for q in QUANTITIES:
            a, b = new_pool.get(q), old_pool.get(q)
            row[f"{q}_auto"], row[f"{q}_auto_err"] = (a.mean, a.error) if a else (math.nan, math.nan)
            row[f"{q}_shipped"], row[f"{q}_shipped_err"] = (b.mean, b.error) if b else (math.nan, math.nan)
            combined = math.hypot(row[f"{q}_auto_err"], row[f"{q}_shipped_err"])
            row[f"{q}_sigmas"] = (row[f"{q}_auto"] - row[f"{q}_shipped"]) / combined if combined > 0 else math.nan
        rows.append(row)
        print(f"{campaign}: {confinement:4s} {accel:5.2f} g: settled {row['settle_time_s']:.3f} s; m/m_p auto "
              f"{row['m_over_mp_auto']:.4f} ± {row['m_over_mp_auto_err']:.4f} ({row['pooled_auto']} seeds) against "
              f"{row['m_over_mp_shipped']:.4f} ± {row['m_over_mp_shipped_err']:.4f} ({row['pooled_shipped']}): "
              f"{row['m_over_mp_sigmas']:+.1f} sigma; eta/(m_p/M) {row['eta_over_mass_ratio_auto']:.3f} against "
              f"{row['eta_over_mass_ratio_shipped']:.3f}: {row['eta_over_mass_ratio_sigmas']:+.1f} sigma", file=sys.stderr)
    OUT.write_text(json.dumps({"date": time.strftime("%Y-%m-%d"), "rows": rows}, indent=1, allow_nan=True) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
