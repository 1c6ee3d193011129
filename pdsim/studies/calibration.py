"""Are the error bars honest? Error estimators judged against the spread of independent seeds.

``python -m pdsim.calibration CAMPAIGN.toml [--out DIR]`` takes the finished runs
of a campaign, groups them by state point (everything but the seed), and for
each error estimator computes, over the seeds of a point, the z-scores
z_i = (x_i - mean) / sigma_i of m/m_p and eta/(m_p/M). Honest errors give a
z spread (sqrt(sum z^2 / (n - 1)), :func:`pdsim.analysis.statistics.pool`) near 1 and about 68 % of |z| < 1. It
writes a table (CSV) and a figure (PNG) and prints both.

The estimators differ only in how the per-period influence series of
:mod:`pdsim.analysis.statistics` is grouped before its statistical inefficiency is
estimated; ``blocks`` is the old fixed-blocks error, for comparison.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from pdsim import analysis
from pdsim.analysis import statistics
from pdsim.campaign import spec
from pdsim.campaign.keys import canonical_json, normalise
from pdsim.campaign.record import COMPLETE
from pdsim.campaign.runner import plan, survey
from pdsim.run import load


def _errors(F: np.ndarray, G: np.ndarray, config) -> dict:
    """{estimator: (m/m_p error, eta/(m_p/M) error)} of one run."""
    first = config.transient
    Fm, Gm = F[first:].mean(), G[first:].mean()
    mp, ratio = config.particles_mass_kg, config.mass_ratio
    eta = math.tan(np.angle(Gm) + math.pi - np.angle(Fm))
    h_m = statistics.influence_m(F, G, Fm, Gm)[first:] / mp
    h_eta = statistics.influence_eta(F, G, Fm, Gm, eta)[first:] / ratio
    out = {}
    for name, (bin_periods, use_g) in statistics.ESTIMATORS.items():
        out[name] = tuple(statistics.binned_error(h, bin_periods, use_g) for h in (h_m, h_eta))
    return out


def study(paths: list[Path]) -> pd.DataFrame:
    """One row per finished run: its state point, values and the error of every estimator."""
    rows = []
    for path in paths:
        campaign, points = spec.load(path)
        planned = plan(campaign, points, run_programs=False)  # inspecting: runs no program the file names
        inspections = survey(planned)
        for p in planned:
            if inspections[p.key].status != COMPLETE or not inspections[p.key].result.valid:
                continue
            config, series, result = load(p.record.path)
            F, G = analysis.period_fundamentals(series, config)
            point = {k: v for k, v in config.to_dict().items() if k != "seed"}
            row = {"point": canonical_json(normalise(point)), "confinement": config.confinement,
                   "frequency_hz": config.frequency_hz, "accel_g": config.accel_g, "seed": config.seed,
                   "periods": config.periods, "m_over_mp": result.m_over_mp,
                   "eta_over_mass_ratio": result.eta_over_mass_ratio}
            for name, (m_err, eta_err) in _errors(F, G, config).items():
                row[f"m_err_{name}"], row[f"eta_err_{name}"] = m_err, eta_err
            rows.append(row)
    return pd.DataFrame(rows)


def calibration(frame: pd.DataFrame) -> pd.DataFrame:
    """Per state point and estimator: z spread and share within 1 sigma, for m and eta."""
    out = []
    for _, group in frame.groupby("point", sort=False):
        first = group.iloc[0]
        for name in statistics.ESTIMATORS:
            row = {"confinement": first["confinement"], "frequency_hz": first["frequency_hz"],
                   "accel_g": first["accel_g"], "periods": first["periods"], "seeds": len(group), "estimator": name}
            for q, col in (("m", "m_over_mp"), ("eta", "eta_over_mass_ratio")):
                values, errors = group[col].to_numpy(), group[f"{q}_err_{name}"].to_numpy()
                z = (values - values.mean()) / errors
                row[f"{q}_seed_sd"] = float(values.std(ddof=1))
                row[f"{q}_median_err"] = float(np.median(errors))
                row[f"{q}_z_spread"] = statistics.pool(values, errors).scatter
                row[f"{q}_within_1sigma"] = float(np.mean(np.abs(z) < 1.0))
            out.append(row)
    return pd.DataFrame(out)


def figure(table: pd.DataFrame, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = list(dict.fromkeys(zip(table["confinement"], table["accel_g"], table["periods"])))
    names = list(statistics.ESTIMATORS)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    width = 0.8 / max(1, len(points))
    for ax, q, label in ((axes[0], "m", "m/m_p"), (axes[1], "eta", "η/(m_p/M)")):
        for k, (conf, accel, periods) in enumerate(points):
            rows = table[(table["confinement"] == conf) & (table["accel_g"] == accel)
                         & (table["periods"] == periods)].set_index("estimator")
            x = np.arange(len(names)) + (k - (len(points) - 1) / 2) * width
            ax.bar(x, [rows.loc[n, f"{q}_z_spread"] for n in names], width,
                   label=f"{conf}, {accel:g} g, {periods} periods")
        ax.set_yscale("log")  # a bimodal point (3d, 10 g) reaches 20; calibrated ones sit near 1
        ax.axhspan(0.65, 1.35, color="0.85", zorder=0)
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xticks(np.arange(len(names)), names, rotation=30, ha="right", fontsize=8)
        ax.set_title(f"{label}: spread of z over seeds")
    axes[0].set_ylabel("std of (x_i - mean) / σ_i")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(4, len(labels)), fontsize=7)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pdsim.studies.calibration", description=__doc__.splitlines()[0])
    parser.add_argument("campaigns", nargs="+", type=Path)
    parser.add_argument("--out", type=Path, default=Path("docs/results"), help="results directory: the tables go "
                        "into its tables/, the figure into its figures/ (default docs/results)")
    args = parser.parse_args(argv)
    frame = study(args.campaigns)
    if frame.empty:
        print("no finished runs", file=sys.stderr)
        return 1
    table = calibration(frame)
    tables, figures = args.out / "tables", args.out / "figures"
    tables.mkdir(parents=True, exist_ok=True)
    figures.mkdir(parents=True, exist_ok=True)
    frame.to_csv(tables / "calibration_runs.csv", index=False)
    table.to_csv(tables / "calibration.csv", index=False)
    figure(table, figures / "calibration.png")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table[["confinement", "accel_g", "seeds", "estimator", "m_seed_sd", "m_median_err", "m_z_spread",
                     "m_within_1sigma", "eta_seed_sd", "eta_median_err", "eta_z_spread",
                     "eta_within_1sigma"]].round(4).to_string(index=False))
    print(json.dumps({"written": [str(tables / "calibration.csv"), str(figures / "calibration.png")]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
