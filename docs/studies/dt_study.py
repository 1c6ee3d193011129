"""The time-step study: m and eta against dt, each dt judged against the paper's 8.75e-8 s.

    python docs/studies/dt_study.py TABLE.csv [TABLE.csv ...] [--out docs/results]

TABLE: ``pdsim campaign collect`` of campaigns/dt_160hz.toml and dt_8hz.toml (pooled rows over
seeds). For every state point and quantity, each ``contact/N`` time step is compared with the
paper's dt by the agreement rule of ``pdsim crossval`` (:class:`pdsim.crossval.Row`: within three
combined errors, or 1 %, or 0.005). The chosen fraction for ``dt = "auto"`` is the largest dt (the
smallest N) at which every point agrees, and every smaller dt too. Writes dt_study.csv, .md and
.png to ``--out``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from pdsim.studies.compare import POINT, QUANTITIES
from pdsim.studies.crossval import Row

REFERENCE = "paper"


def divisor(dt: str) -> float:
    return float(str(dt).partition("/")[2]) if str(dt).startswith("contact/") else float("nan")


def study(frame: pd.DataFrame) -> pd.DataFrame:
    pooled = frame[(frame["row"] == "pooled") & (frame["status"] == "complete")]
    runs = frame[frame["row"] == "run"].copy()
    runs["dt"] = runs["dt"].astype(str)
    dt_s = runs.groupby(list(POINT) + ["dt"])["dt_s"].first()  # the pooled rows do not carry it
    out = []
    for point, group in pooled.groupby(list(POINT), sort=False):
        by_dt = {str(r["dt"]): r for _, r in group.iterrows()}
        if REFERENCE not in by_dt:
            continue
        ref = by_dt[REFERENCE]
        for dt, other in by_dt.items():
            for label, col in QUANTITIES[:2]:
                row = Row(label, float(ref[col]), float(ref[f"{col}_err"]), float(other[col]),
                          float(other[f"{col}_err"]))
                out.append({**dict(zip(POINT, point)), "dt": dt, "N": divisor(dt), "dt_s": float(dt_s[(*point, dt)]),
                            "quantity": label, "seeds": int(other["seeds"]), "paper": row.reference,
                            "paper_err": row.reference_err, "value": row.other, "value_err": row.other_err,
                            "difference": row.difference, "tolerance": row.tolerance, "agree": row.agree})
    return pd.DataFrame(out)


def trends(table: pd.DataFrame) -> pd.DataFrame:
    """Per point and quantity, a weighted straight line through all time steps, value = a + b dt/t_c
    (t_c from the contact/N runs: N dt), and the shift it predicts at each tested dt against the paper's:
    a systematic time-step error shows as a slope, noise does not."""
    out = []
    for key, rows in table.groupby(list(POINT) + ["quantity"], sort=False):
        fine = rows[rows["dt"] != REFERENCE]
        t_c = float((fine["N"] * fine["dt_s"]).median())
        h = rows["dt_s"].to_numpy(float) / t_c
        y, e = rows["value"].to_numpy(float), rows["value_err"].to_numpy(float)
        w = 1.0 / e**2
        hm, ym = np.average(h, weights=w), np.average(y, weights=w)
        sxx = float(np.sum(w * (h - hm) ** 2))
        b = float(np.sum(w * (h - hm) * (y - ym)) / sxx)
        b_err = float(1.0 / np.sqrt(sxx))
        h_paper = float(rows[rows["dt"] == REFERENCE]["dt_s"].iloc[0]) / t_c
        for n in sorted(fine["N"].unique()):
            out.append({**dict(zip(list(POINT) + ["quantity"], key)), "N": n, "slope": b, "slope_err": b_err,
                        "shift": b * (1.0 / n - h_paper), "shift_err": b_err * (1.0 / n - h_paper)})
    return pd.DataFrame(out)


def chosen(table: pd.DataFrame) -> float:
    """The smallest N whose dt and every smaller one agree with the paper's at every point."""
    ns = sorted(n for n in table["N"].dropna().unique())
    ok = {n: bool(table[table["N"] == n]["agree"].all()) for n in ns}
    for n in ns:
        if all(ok[m] for m in ns if m >= n):
            return n
    return float("nan")


def figure(table: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = table.drop_duplicates(list(POINT))[list(POINT)].values.tolist()
    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for ax, (label, _) in zip(axes, QUANTITIES[:2]):
        for conf, f, accel in points:
            rows = table[(table["confinement"] == conf) & (table["frequency_hz"] == f) & (table["accel_g"] == accel)
                         & (table["quantity"] == label)]
            fine = rows[rows["dt"] != REFERENCE].sort_values("N")
            ref = rows[rows["dt"] == REFERENCE].iloc[0]
            line = ax.errorbar(fine["N"], fine["value"], fine["value_err"], marker="o", capsize=3,
                               label=f"{conf}, {f:g} Hz, {accel:g} g")
            ax.axhspan(ref["value"] - ref["value_err"], ref["value"] + ref["value_err"], color=line[0].get_color(),
                       alpha=0.15)
            bad = fine[~fine["agree"]]
            ax.plot(bad["N"], bad["value"], "x", color="red", ms=10)
        ax.set_ylabel(label)
        ax.set_xscale("log")
    axes[-1].set_xlabel("N of dt = t_contact / N (bands: the paper's dt, ±1σ; red x: disagrees)")
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tables", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, default=Path("docs/results"))
    args = ap.parse_args(argv)
    frame = pd.concat([pd.read_csv(t) for t in args.tables], ignore_index=True)
    # a campaign that does not sweep accel_g has it only as the result's target_accel_g
    frame["accel_g"] = frame["accel_g"].fillna(frame["target_accel_g"]) if "accel_g" in frame else frame["target_accel_g"]
    table = study(frame)
    if table.empty:
        print("no state point has the paper's dt and others with all seeds in", file=sys.stderr)
        return 1
    (args.out / "tables").mkdir(parents=True, exist_ok=True)
    (args.out / "figures").mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out / "tables" / "dt_study.csv", index=False)
    figure(table, args.out / "figures" / "dt_study.png")
    n = chosen(table)
    lines = ["| confinement | f (Hz) | A_γ/g | dt | quantity | seeds | value | paper's dt | difference | tolerance "
             "| agree |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for _, r in table[table["dt"] != REFERENCE].sort_values(list(POINT) + ["quantity", "N"]).iterrows():
        lines.append(f"| {r['confinement']} | {r['frequency_hz']:g} | {r['accel_g']:g} | {r['dt']} | {r['quantity']} "
                     f"| {r['seeds']} | {r['value']:.4f} ± {r['value_err']:.4f} | {r['paper']:.4f} ± "
                     f"{r['paper_err']:.4f} | {r['difference']:+.4f} | {r['tolerance']:.4f} | "
                     f"{'yes' if r['agree'] else '**no**'} |")
    fine = table[table["dt"] != REFERENCE]
    bad = fine[~fine["agree"]]
    where = "; ".join(sorted({f"{r['confinement']} {r['frequency_hz']:g} Hz {r['accel_g']:g} g at {r['dt']}"
                              for _, r in bad.iterrows()}))
    lines.append(f"\n{int(fine['agree'].sum())} of {len(fine)} comparisons agree with the paper's dt"
                 + (f" (not: {where})" if where else "") + "; the largest dt at which every point agrees, and "
                 + "every smaller one too: " + (f"contact/{n:g}." if n == n else "none by this rule alone."))
    slopes = trends(table)
    slopes.to_csv(args.out / "tables" / "dt_trends.csv", index=False)
    lines += ["", "Straight-line fits over all six time steps (value = a + b dt/t_c), and the shift they predict "
              "at t_c/10 against the paper's dt:", "",
              "| confinement | f (Hz) | A_γ/g | quantity | slope b | b / σ_b | shift at t_c/10 |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    first = slopes[slopes["N"] == slopes["N"].min()]
    for _, r in first.iterrows():
        lines.append(f"| {r['confinement']} | {r['frequency_hz']:g} | {r['accel_g']:g} | {r['quantity']} | "
                     f"{r['slope']:+.4f} ± {r['slope_err']:.4f} | {r['slope'] / r['slope_err']:+.1f} | "
                     f"{r['shift']:+.4f} ± {abs(r['shift_err']):.4f} |")
    worst = float((first["slope"] / first["slope_err"]).abs().max())
    lines.append(f"\nThe largest |b / σ_b| is {worst:.1f}: " + ("no point shows a trend with the time step."
                 if worst < 2 else "at least one point shows a trend with the time step."))
    (args.out / "tables" / "dt_study.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
