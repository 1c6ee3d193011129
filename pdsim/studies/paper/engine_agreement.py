"""Our own claim beside the paper's: the native engine stands in for LIGGGHTS, tested at every state
point run with both."""

from __future__ import annotations

import math

from pdsim.studies.paper.labels import LABELS
from pdsim.studies.paper.scope import scope
from pdsim.studies.paper.study import Study
from pdsim.studies.paper.verdict import Verdict
from pdsim.studies.paper.wording import effect


def engines(study: Study) -> Verdict:
    claim = "(ours) the native engine stands in for LIGGGHTS in these tables"
    source = "docs/crossval.md"
    needs = "state points run with both engines (converged)"
    sc = scope(study)
    points = sc.points()
    lines, bad, tested = [], [], 0
    for (conf, freq), group in points.groupby(["confinement", "frequency_hz"]):
        if "liggghts" not in set(group["engine"]) or "native" not in set(group["engine"]):
            continue
        both = group.pivot_table(index="target_accel_g", columns="engine",
                                 values=["m_over_mp", "m_over_mp_err", "eta_over_mass_ratio", "eta_over_mass_ratio_err"])
        for accel, row in both.iterrows():
            if not all(math.isfinite(row.get(("m_over_mp", e), math.nan)) for e in ("native", "liggghts")):
                continue
            for column, name in (("m_over_mp", "m/m_p"), ("eta_over_mass_ratio", "η/(m_p/M)")):
                diff = row[(column, "native")] - row[(column, "liggghts")]
                err = math.hypot(row[(f"{column}_err", "native")], row[(f"{column}_err", "liggghts")])
                tested += 1
                where = f"{LABELS[conf]} {freq:g} Hz {accel:g} g {name}"
                if abs(diff) > 3 * err:
                    bad.append(where)
                lines.append(f"{where}: native − LIGGGHTS = {effect(diff, err)}")
    if not tested:
        return Verdict(claim, source, needs, "No state point was run with both engines.",
                       "no state point with converged runs of both engines", "not tested", sc.left_out)
    summary = (f"At {tested - len(bad)} of {tested} comparisons the engines agree within three errors"
               + (f"; they differ at {'; '.join(bad)}." if bad else "."))
    return Verdict(claim, source, needs, summary, "; ".join(lines),
                   "agrees" if not bad else "partly" if len(bad) < tested else "disagrees", sc.left_out)
