"""The design guide's figure and table (docs/design.md) from the collected table of
campaigns/design_glass.toml: m and eta against the fill level, and what they mean for the structure.

    .venv/bin/pdsim campaign collect campaigns/design_glass.toml --out docs/results/tables/design_glass
    .venv/bin/python docs/studies/design_glass.py

writes docs/results/figures/design_glass.png and docs/results/tables/design_glass.md.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from pdsim import files  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TABLE = ROOT / "docs" / "results" / "tables" / "design_glass.csv"
CAMPAIGN = ROOT / "campaigns" / "design_glass.toml"


def main() -> None:
    base = files.read_toml(CAMPAIGN)["base"]
    M, K, C = (base["primary"][k] for k in ("mass_kg", "stiffness_N_m", "damping_N_s_m"))
    f0 = math.sqrt(K / M) / (2 * math.pi)
    zeta0 = C / (2 * math.sqrt(K * M))
    table = pd.read_csv(TABLE)
    runs = table[table.row == "run"]
    pooled = table[table.row == "pooled"].copy()
    mp = runs.groupby("particles")["mp_kg"].first()
    pooled["mp_kg"] = pooled["particles"].map(mp)
    pooled["m_g"] = 1e3 * pooled["m_over_mp"] * pooled["mp_kg"]
    pooled["m_g_err"] = 1e3 * pooled["m_over_mp_err"] * pooled["mp_kg"]
    pooled["eta_abs"] = pooled["eta_over_mass_ratio"] * pooled["mp_kg"] / M
    pooled["eta_abs_err"] = pooled["eta_over_mass_ratio_err"] * pooled["mp_kg"] / M
    pooled["zeta_added"] = pooled["eta_abs"] / 2
    pooled["shift_pct"] = 100 * (np.sqrt(M / (M + pooled["m_g"] / 1e3)) - 1)
    pooled["rigid_shift_pct"] = 100 * (np.sqrt(M / (M + pooled["mp_kg"])) - 1)

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    for accel, group in pooled.groupby("accel_g"):
        group = group.sort_values("particles")
        axes[0].errorbar(group.particles, group.m_g, group.m_g_err, marker="o", capsize=2, label=f"{accel:g} g")
        axes[1].errorbar(group.particles, 100 * group.eta_abs, 100 * group.eta_abs_err, marker="o", capsize=2,
                         label=f"{accel:g} g")
        axes[2].plot(group.particles, group.shift_pct, marker="o", label=f"{accel:g} g")
    n = np.array(sorted(mp.index))
    axes[0].plot(n, 1e3 * mp.loc[n].to_numpy(), "k--", lw=0.8, label="m_p (rigidly attached)")
    axes[2].plot(n, 100 * (np.sqrt(M / (M + mp.loc[n].to_numpy())) - 1), "k--", lw=0.8, label="m_p rigid")
    axes[1].axhline(200 * zeta0, color="0.5", lw=0.8, ls=":", label=f"primary's own 2ζ₀ = {200 * zeta0:.2f} %")
    axes[0].set_ylabel("apparent mass m (g)")
    axes[1].set_ylabel("loss factor η gained (%)")
    axes[2].set_ylabel("shift of a mode at 100 Hz (%)")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xticks(n, [str(k) for k in n])
        ax.minorticks_off()
        ax.set_xlabel("spheres in the box")
        ax.legend(fontsize=7)
    fig.suptitle(f"5 mm glass spheres, 40 mm box, M = {M:g} kg, f₀ = {f0:.1f} Hz, driven at "
                 f"{base['frequency_hz']:g} Hz (3 seeds per point)", fontsize=9)
    fig.tight_layout()
    fig.savefig(TABLE.parent.parent / "figures" / "design_glass.png", dpi=130)

    lines = ["| spheres | m_p (g) | A_γ/g | m/m_p | m (g) | η/(m_p/M) | η (%) | ζ added (%) | mode shift (%) | "
             "rigid m_p shift (%) | errors honest |", "|" + " --- |" * 11]
    for _, r in pooled.sort_values(["particles", "accel_g"]).iterrows():
        lines.append(
            f"| {r.particles:.0f} | {1e3 * r.mp_kg:.1f} | {r.measured_accel_g:.2f} | {r.m_over_mp:.3f} ± "
            f"{r.m_over_mp_err:.3f} | {r.m_g:.2f} ± {r.m_g_err:.2f} | {r.eta_over_mass_ratio:.3f} ± "
            f"{r.eta_over_mass_ratio_err:.3f} | {100 * r.eta_abs:.2f} ± {100 * r.eta_abs_err:.2f} | "
            f"{100 * r.zeta_added:.2f} | {r.shift_pct:+.2f} | {r.rigid_shift_pct:+.2f} | "
            f"{'yes' if r.run_errors_honest is True or str(r.run_errors_honest) == 'True' else 'no'} |")
    header = (f"Primary: M = {M:g} kg, K = {K:g} N/m, C = {C:g} N s/m (f₀ = {f0:.2f} Hz, ζ₀ = {100 * zeta0:.2f} %). "
              "Means of 3 seeds ± the larger of their spread's standard error and the pooled run errors. "
              "'errors honest': the seeds scatter no more than their own errors allow.\n\n")
    TABLE.with_suffix(".md").write_text(header + "\n".join(lines) + "\n")
    print(TABLE.with_suffix(".png"), TABLE.with_suffix(".md"))


if __name__ == "__main__":
    main()
