"""The paper's claim that lateral confinement changes neither m nor η, tested at either frequency:
every pair of confinements' curves compared point by point (:func:`.claims.same_curve`)."""

from __future__ import annotations

import pandas as pd

from pdsim.studies.paper import claims
from pdsim.studies.paper.labels import LABELS
from pdsim.studies.paper.scope import confinements, curve
from pdsim.studies.paper.verdict import Verdict
from pdsim.studies.paper.wording import effect, p_text


def confinement_test(points: pd.DataFrame, where: str, source: str, span: tuple[float, float],
                      left_out: str) -> Verdict:
    claim = f"lateral confinement changes neither m nor η ({where})"
    needs = "two or more confinements at three or more common accelerations"
    lines, differ, tested, largest = [], [], 0, []
    for column, name in (("m_over_mp", "m/m_p"), ("eta_over_mass_ratio", "η/(m_p/M)")):
        curves = {c: (points[points["confinement"] == c]["target_accel_g"].to_numpy(), *curve(points, c, column)[1:])
                  for c in confinements(points)}
        for test in claims.same_curve(curves):
            if test.points < 3:
                continue
            tested += 1
            if test.differ:
                differ.append(f"{name}, {LABELS[test.first]} vs {LABELS[test.second]}")
                largest.append(test.largest_diff)
            lines.append(f"{name} {LABELS[test.first]} vs {LABELS[test.second]}: largest difference "
                         f"{effect(test.largest_diff, test.largest_diff_err)} at A_γ/g = {test.largest_diff_at:g}; "
                         f"χ² = {test.chi2:.0f} for {test.points} points, {p_text(test.p_value)}")
    if not tested:
        return Verdict(claim, source, needs, "Fewer than two confinements share three accelerations.",
                       "no pair of confinements at three common accelerations", "not tested", left_out)
    verdict = "agrees" if not differ else "partly" if len(differ) < tested else "disagrees"
    summary = (f"{len(differ)} of {tested} pairs of curves differ beyond their errors (χ² test, 1 % level)"
               + (f"; the differences reach {max(largest):.2f} in units of m_p or m_p/M." if largest else "."))
    return Verdict(claim, source, needs, summary, "; ".join(lines), verdict, left_out)
