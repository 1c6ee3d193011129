"""Surfaces that sampled themselves against the grids they replace: the paper's 3d damper and the glass damper.

For each damper, the adaptive surface (`pdsim design fit --adaptive`, docs/design.md) and the grid surface are
read; their predicted resonance peaks at the same level and band are compared (value, error, runs spent);
the adaptive surface's prediction is checked against the direct runs' committed measurements at that level
(the `check.csv` of the grid's check, its measured columns, as `pdsim design check` compares after reading
its campaign); and one figure shows the peak's error against the runs for both, the grid's as a star.

    .venv/bin/python docs/studies/adaptive_surfaces.py      # about 2 minutes on 2 cores

Writes docs/results/design/adaptive_summary.csv, adaptive_error_vs_runs.png and, for each damper,
<name>_adaptive_check/ (check.csv, peaks.csv, check.png).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[2]
DESIGN = ROOT / "docs" / "results" / "design"
DAMPERS = {
    "paper3d": {"grid": "paper3d_surface.json", "table": "design_paper3d_surface", "adaptive": "paper3d_adaptive.json", "grid_runs": 98,
                "level": 2e-4, "band": (11.0, 19.0), "checks": ["paper3d_adaptive_check_steady", "paper3d_check"]},
    "glass": {"grid": "glass_surface.json", "table": "design_glass_surface", "adaptive": "glass_adaptive.json", "grid_runs": 96,
              "level": 5e-5, "band": (25.0, 42.0), "checks": ["glass_check_long", "glass_check"]},
}
MEASURED = ["amplitude_m", "frequency_hz", "measured_accel_g", "measured_accel_g_err", "harmonics_share",
            "steady_note"]


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def measured_rows(name: str, level: float) -> pd.DataFrame:
    """The direct runs' pooled measurements at ``level``: the long, or four-seed, runs first where a frequency
    was run both ways (the short runs at the glass damper's top had not reached their steady state; the paper's
    3d damper's two seeds understate their errors, docs/design.md)."""
    frames = []
    for folder in DAMPERS[name]["checks"]:
        table = pd.read_csv(DESIGN / folder / "check.csv", keep_default_na=False, na_values=[""])
        frames.append(table[[c for c in MEASURED if c in table.columns]])
    rows = pd.concat(frames).drop_duplicates(["amplitude_m", "frequency_hz"], keep="first")
    rows = rows[(rows["amplitude_m"] - level).abs() < 1e-12 * level + 1e-15].sort_values("frequency_hz")
    rows["steady_note"] = rows["steady_note"].astype(object).fillna("")
    return rows.reset_index(drop=True)


def grid_by_todays_rule(name: str, damper: dict, primary, spec: dict) -> tuple[int, str]:
    """The grid's own committed runs pooled by today's one pooling rule (pdsim.campaign.table.pooled_rows):
    how many of its points have a number, and its peak or why there is none. The shipped grid surfaces were
    fitted before the rule asked for four steady seeds or converged runs."""
    from pdsim.campaign.table import pooled_rows
    from pdsim.design import response, surrogate
    from pdsim.errors import ConfigError

    table = pd.read_csv(ROOT / "docs" / "results" / "tables" / f"{spec['table']}.csv")
    runs = [{k: (None if isinstance(v, float) and v != v else v) for k, v in r.items()}
            for r in table[table["row"] == "run"].to_dict("records")]
    pooled = pd.DataFrame(pooled_rows(runs))
    points = len(surrogate.usable(pooled))
    try:
        top = response.peak(surrogate.fit(pooled, damper), primary, spec["band"], spec["level"])
    except ConfigError as err:
        return points, f"no peak: {err.reason}"
    return points, f"{top.z_m * 1e3:.5g} ± {top.z_err_m * 1e3:.2g} mm"


def main() -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pdsim.design import check, response, surrogate

    summary = []
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for k, (name, spec) in enumerate(DAMPERS.items()):
        path = DESIGN / spec["adaptive"]
        if not path.exists():
            say(f"{name}: no {path.relative_to(ROOT)} yet; skipped")
            continue
        adaptive = surrogate.load(path)
        grid = surrogate.load(DESIGN / spec["grid"])
        primary = response.primary_of(grid.damper["primary"])
        peaks = {label: response.peak(s, primary, spec["band"], spec["level"]) for label, s in
                 (("grid", grid), ("adaptive", adaptive))}
        g, a = peaks["grid"], peaks["adaptive"]
        combined = math.hypot(g.z_err_m, a.z_err_m)
        record = adaptive.made["adaptive"]
        row = {"damper": name, "level_m": spec["level"], "band_hz": f"{spec['band'][0]:g}-{spec['band'][1]:g}",
               "grid_runs": spec["grid_runs"], "grid_points": len(grid.accel_g), "grid_peak_z_m": g.z_m,
               "grid_peak_z_err_m": g.z_err_m, "grid_peak_hz": g.frequency_hz,
               "grid_relative_error": g.z_err_m / g.z_m, "adaptive_runs": adaptive.made["runs"],
               "adaptive_points": len(adaptive.accel_g), "adaptive_rounds": len(record["rounds"]),
               "adaptive_stop": record["stop"]["reason"], "adaptive_peak_z_m": a.z_m,
               "adaptive_peak_z_err_m": a.z_err_m, "adaptive_peak_hz": a.frequency_hz,
               "adaptive_relative_error": a.z_err_m / a.z_m, "target": record["target"]["peak_error"],
               "peaks_differ_m": a.z_m - g.z_m, "peaks_agree_3sigma": abs(a.z_m - g.z_m) <= 3 * combined}
        say(f"{name}: grid {g.z_m * 1e3:.5g} ± {g.z_err_m * 1e3:.2g} mm ({spec['grid_runs']} runs), adaptive "
            f"{a.z_m * 1e3:.5g} ± {a.z_err_m * 1e3:.2g} mm ({adaptive.made['runs']} runs, {record['stop']['reason']})")
        row["grid_points_by_todays_rule"], row["grid_peak_by_todays_rule"] = grid_by_todays_rule(
            name, grid.damper, primary, spec)
        say(f"  the grid's runs by today's pooling rule: {row['grid_points_by_todays_rule']} points, "
            f"{row['grid_peak_by_todays_rule']}")
        out = DESIGN / f"{name}_adaptive_check"
        out.mkdir(exist_ok=True)
        check.write(adaptive, measured_rows(name, spec["level"]), out, say)
        points = pd.read_csv(out / "check.csv")
        tops = pd.read_csv(out / "peaks.csv")
        row.update(check_points=len(points), check_agree=int(points["agree"].fillna(False).astype(bool).sum()),
                   measured_peak_z_m=tops["measured_peak_z_m"].iloc[0],
                   measured_peak_z_err_m=tops["measured_peak_z_err_m"].iloc[0],
                   measured_peak_hz=tops["measured_peak_hz"].iloc[0],
                   predicted_at_measured_peak_z_m=tops["predicted_peak_z_m"].iloc[0],
                   predicted_at_measured_peak_z_err_m=tops["predicted_peak_z_err_m"].iloc[0],
                   measured_peak_agree=bool(tops["peak_z_agree"].iloc[0]))
        summary.append(row)
        rounds = [r for r in record["rounds"] if r.get("peak_error") is not None]
        ax.plot([r["runs"] for r in rounds], [r["peak_error"] for r in rounds], "o-", color=f"C{k}", ms=4,
                label=f"{name}: adaptive ({record['stop']['reason']})")
        ax.plot([spec["grid_runs"]], [g.z_err_m / g.z_m], "*", color=f"C{k}", ms=12,
                label=f"{name}: the grid ({len(grid.accel_g)} points, pooled by the older rule)")
        ax.axhline(record["target"]["peak_error"], color=f"C{k}", ls=":", lw=1)
    ax.set_xlabel("runs spent")
    ax.set_ylabel("relative error of the predicted resonance peak")
    ax.set_yscale("log")
    ax.set_title("Surfaces sampled for the peak vs a fixed grid (dotted: target = the grid's error)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(DESIGN / "adaptive_error_vs_runs.png", dpi=120)
    pd.DataFrame(summary).to_csv(DESIGN / "adaptive_summary.csv", index=False)
    say(json.dumps(summary, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
