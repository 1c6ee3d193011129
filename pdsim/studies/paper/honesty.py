"""Can a single run's error be trusted? The seed-scatter check on every pooled point of every study.

At a state point with several seeds, honest run errors make the seeds scatter about their mean as
their own errors say: z_i = (x_i - mean)/sigma_i, sum z_i^2 ~ chi^2 with n - 1 degrees of freedom
(:attr:`pdsim.analysis.statistics.Pooled.scatter`, ``run_errors_honest`` per point at 95 %). Per
campaign, confinement and frequency this module adds the points up: the share that passes, and the
combined ratio sqrt(sum chi^2 / sum dof), the factor by which the runs' own errors are too small
(1 when they are right), with the p-value of the sum. A single run's error is trusted for a
confinement and frequency only where that p-value is not small (:data:`TRUST_P`).
"""

from __future__ import annotations

import math

import pandas as pd

from pdsim.analysis import pooling
from pdsim.analysis import ensemble
from pdsim.analysis.statistics import chi2_sf
from pdsim.studies.paper.study import POINT_KEYS, Study, seed_groups
from pdsim.studies.paper.wording import p_text

QUANTITIES = ("m_over_mp", "eta_over_mass_ratio")
TRUST_P = 0.01
"""Below this p-value the seeds scatter more than the runs' own errors allow, for the group as a whole."""
MIN_DOF = 5
"""Fewer degrees of freedom (seeds beyond the first, summed over points) and the check cannot tell."""


def table(study: Study) -> pd.DataFrame:
    """One row per campaign, confinement, frequency and engine with points of two or more pooled seeds."""
    runs = study.runs
    groups: dict[tuple, dict] = {}
    for key, _, records in seed_groups(runs, ("source", *POINT_KEYS)):
        used = ensemble.pooled_runs(records)
        if len(used) < 2:
            continue
        source, conf, freq, engine = key[0], key[1], key[2], key[3]
        g = groups.setdefault((source, conf, freq, engine), {q: {"chi2": 0.0, "dof": 0, "points": 0, "pass": 0}
                                                             for q in QUANTITIES})
        for name, pooled in pooling.point(records, QUANTITIES).items():
            if math.isnan(pooled.scatter):
                continue
            acc = g[name]
            acc["chi2"] += pooled.scatter**2 * (pooled.runs - 1)
            acc["dof"] += pooled.runs - 1
            acc["points"] += 1
            acc["pass"] += bool(pooled.run_errors_honest)
    rows = []
    for (source, conf, freq, engine), by in groups.items():
        row = {"source": source, "confinement": conf, "frequency_hz": freq, "engine": engine}
        for name, acc in by.items():
            short = "m" if name == "m_over_mp" else "eta"
            dof = acc["dof"]
            row[f"{short}_points"] = acc["points"]
            row[f"{short}_dof"] = dof
            row[f"{short}_pass"] = acc["pass"]
            row[f"{short}_ratio"] = math.sqrt(acc["chi2"] / dof) if dof else math.nan
            row[f"{short}_p"] = chi2_sf(acc["chi2"], dof) if dof else math.nan
        row["trusted"] = bool(all(row[f"{s}_p"] >= TRUST_P for s in ("m", "eta") if not math.isnan(row[f"{s}_p"])))
        rows.append(row)
    return pd.DataFrame(rows)


def by_confinement(frame: pd.DataFrame) -> pd.DataFrame:
    """The answer per confinement and frequency over every campaign (the docs' table): points, share
    passing, the combined ratio of m's scatter, and whether a single run's error can be trusted."""
    if frame.empty:
        return frame
    rows = []
    for (conf, freq), g in frame.groupby(["confinement", "frequency_hz"], sort=True):
        row = {"confinement": conf, "f (Hz)": f"{freq:.3g}", "campaigns": len(g)}
        ps, dofs = [], []
        for short, label in (("m", "m/m_p"), ("eta", "η")):
            points = int(g[f"{short}_points"].sum())
            dof = float(g[f"{short}_dof"].sum())
            chi2 = float((g[f"{short}_ratio"].fillna(0.0) ** 2 * g[f"{short}_dof"]).sum())
            ratio = math.sqrt(chi2 / dof) if dof else math.nan
            p = chi2_sf(chi2, dof) if dof else math.nan
            ps.append(p)
            dofs.append(dof)
            row[f"{label}: points passing"] = f"{int(g[f'{short}_pass'].sum())} of {points}"
            row[f"{label}: scatter / own error"] = f"{ratio:.2f} ({p_text(p)})"
        if min(dofs) < MIN_DOF:
            row["single run's error"] = "too few seeds to tell"
        elif all(p >= TRUST_P for p in ps):
            row["single run's error"] = "trusted"
        else:
            row["single run's error"] = "too small: quote the seed spread"
        rows.append(row)
    return pd.DataFrame(rows)
