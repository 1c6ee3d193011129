"""The paper's claims at 8 Hz (sec. 6.1) tested on the paper's model: Fig. 4's (the jumps of m at
Eq. 12's zeros, no negative m, the bounds (A_γ/g)^(−1), confinement) and Fig. 5's (where the spheres
land periodically)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pdsim.analysis import ibbm
from pdsim.studies.paper import claims, extracts
from pdsim.studies.paper.confinement_claim import confinement_test
from pdsim.studies.paper.labels import LABELS
from pdsim.studies.paper.scope import coverage, curve, names, scope
from pdsim.studies.paper.study import Study
from pdsim.studies.paper.tolerances import ABOUT
from pdsim.studies.paper.verdict import Verdict
from pdsim.studies.paper.wording import effect

LOW_FREQUENCY = ("q1d", "q2d", "3d")
"""Fig. 4's confinements (the paper runs no strict 1D column at 8 Hz)."""
JUMP_MIN = 0.1
"""A jump of m/m_p at 8 Hz: a rise of at least 0.1 (and 3 errors) between neighbouring points; the
paper's jumps are 0.2-0.4."""
PAPER_JUMPS = (4.0, 6.0, 10.0)
"""Sec. 6.1's text: 'At A_gamma/g ~ 4.0, m/m_p suddenly grows ... repeated at ~6.0, and 10.0'."""
FIG4_RANGE = "quasi-1D, quasi-2D and 3D at 8 Hz, converged points spanning A_γ/g = 1.5-10"
"""What the claims on the whole of Fig. 4 need."""


def low_frequency(study: Study) -> list[Verdict]:
    """Fig. 4's claims (8 Hz, the native runs): the jumps, no negative m, the bounds, confinement; also read
    the other ways sec. 4 leaves open (:mod:`.readings`)."""
    sc = scope(study, frequency_hz=8.0, engine="native")
    points = sc.points()
    return [_jumps(points, sc.left_out), _no_negative(points, sc.left_out), _bounds(points, sc.left_out),
            confinement_test(points, "8 Hz", "sec. 6.1, conclusions", (1.2, 12.0), sc.left_out)]


def _jumps(points: pd.DataFrame, left_out: str) -> Verdict:
    zeros = ibbm.loss_factor_zeros(3)
    claim = ("at 8 Hz m/m_p jumps up sharply at A_γ/g ≈ 4.0, 6.0 and 10.0 (text; Eq. 12's zeros are "
             + ", ".join(f"{z:.2f}" for z in zeros) + ")")
    source = "sec. 6.1, Fig. 4"
    needs = "quasi-1D, quasi-2D and 3D at 8 Hz, converged points spanning A_γ/g = 3.5-10.5, spaced ≤ 0.5"
    have, missing = coverage(points, LOW_FREQUENCY, 3.5, 10.5, "the range")
    dense = [c for c in have if np.nanmax(np.diff(np.sort(points[points["confinement"] == c]["measured_accel_g"]))) <= 0.55]
    if len(dense) < len(have):
        missing = (missing + "; " if missing else "missing ") + "spacing ≤ 0.5 in " + names(set(have) - set(dense))
    found, lines = {}, []
    for conf in dense:
        found[conf] = claims.jumps(*curve(points, conf, "m_over_mp"), JUMP_MIN)
        lines.append(f"{LABELS[conf]}: " + (", ".join(f"{j.at:.2f} ± {j.err:.2f} (rise {j.size:.2f})"
                                                              for j in found[conf]) or "none"))
    if not found:
        return Verdict(claim, source, needs, "No confinement was run densely enough over 3.5-10.5.", missing,
                       "not tested", left_out)

    def matched(conf, reference) -> list[bool]:
        return [any(abs(j.at - r) <= ABOUT / 2 + j.err for j in found[conf]) for r in reference]

    text_hits = {c: matched(c, PAPER_JUMPS) for c in found}
    zero_hits = {c: matched(c, zeros) for c in found}
    every_text = all(all(h) for h in text_hits.values())
    every_zero = all(all(h) for h in zero_hits.values())
    some = any(any(h) for h in text_hits.values()) or any(any(h) for h in zero_hits.values())
    verdict = "agrees" if every_text else "partly" if (every_zero or some) else "disagrees"
    if missing and verdict == "agrees":
        verdict = "not tested"
    summary = (f"Of the text's three jumps, {sum(map(sum, text_hits.values()))} of {3 * len(found)} are found "
               f"across {names(found)}; of Eq. 12's zeros, {sum(map(sum, zero_hits.values()))} of {3 * len(found)}.")
    finding = ("jumps found (a rise ≥ 0.1 and three errors between neighbours): " + "; ".join(lines)
               + f". A jump matches a quoted value within {ABOUT / 2:g} plus its own width." + (
                   " 'partly': some of the quoted jumps are found, not all, in every confinement." if verdict == "partly" else "")
               + (f" {missing}." if missing else ""))
    return Verdict(claim, source, needs, summary, finding, verdict, left_out)


def _no_negative(points: pd.DataFrame, left_out: str) -> Verdict:
    claim, source, needs = "no negative apparent mass at 8 Hz", "sec. 6.1", FIG4_RANGE
    have, missing = coverage(points, LOW_FREQUENCY, 1.5, 10.0, "the range")
    if not have:
        return Verdict(claim, source, needs, "No confinement spans 1.5-10 at 8 Hz.", missing, "not tested", left_out)
    lines, negatives = [], []
    for conf in have:
        neg = claims.negative(*curve(points, conf, "m_over_mp"))
        if neg.accel_g:
            negatives.append(LABELS[conf])
        lines.append(f"{LABELS[conf]}: lowest m/m_p {effect(neg.most_negative, neg.most_negative_err)} "
                     f"at {neg.most_negative_at:.2f}; {len(neg.accel_g)} of {neg.points} points below zero by more "
                     "than two errors" + (" (" + ", ".join(f"{v:.2f}" for v in neg.accel_g) + ")" if neg.accel_g else ""))
    verdict = "disagrees" if negatives else ("not tested" if missing else "agrees")
    summary = (f"m is negative beyond its errors at some accelerations in {', '.join(negatives)}."
               if negatives else "m stays positive within its errors at every acceleration.")
    return Verdict(claim, source, needs, summary, "; ".join(lines) + (f". {missing}." if missing else ""),
                   verdict, left_out)


def _bounds(points: pd.DataFrame, left_out: str) -> Verdict:
    claim, source, needs = "at 8 Hz (A_γ/g)^(−1) is an upper bound of m/m_p and of η/(2 m_p/M)", "sec. 6.1, conclusions", FIG4_RANGE
    have, missing = coverage(points, LOW_FREQUENCY, 1.5, 10.0, "the range")
    if not have:
        return Verdict(claim, source, needs, "No confinement spans 1.5-10 at 8 Hz.", missing, "not tested", left_out)
    lines, broken = [], {}
    for conf in have:
        for column, bound, name in (("m_over_mp", lambda a: 1 / a, "m/m_p ≤ (A_γ/g)^(−1)"),
                                    ("eta_over_mass_ratio", lambda a: 2 / a, "η/(m_p/M) ≤ 2(A_γ/g)^(−1)")):
            b = claims.upper_bound(*curve(points, conf, column), bound)
            if b.above:
                broken.setdefault(name.split(" ")[0], []).append(LABELS[conf])
            lines.append(f"{LABELS[conf]} {name}: {b.above} of {b.points} points above by more than two "
                         f"errors; largest excess {effect(b.largest_excess, b.largest_excess_err)} at "
                         f"{b.largest_excess_at:.2f}")
    verdict = ("agrees" if not broken and not missing else "not tested" if not broken
               else "partly" if len(broken) == 1 else "disagrees")
    summary = ("Both bounds hold within errors." if not broken else
               "; ".join(f"the bound on {q} is exceeded in {', '.join(c)}" for q, c in broken.items())
               + "; " + ("the other holds everywhere." if len(broken) == 1 else "neither holds everywhere."))
    finding = "; ".join(lines) + (" 'partly': one of the two bounds holds, the other does not."
                                  if verdict == "partly" else "") + (f" {missing}." if missing else "")
    return Verdict(claim, source, needs, summary, finding, verdict, left_out)


def periodic(study: Study) -> Verdict:
    claim = ("quasi-1D at 8 Hz: the spheres land periodically at A_γ/g = 4.61, 7.56, 10.78 and "
             "non-periodically at 6.99 and 9.66")
    source = "sec. 6.1, Fig. 5"
    needs = "converged quasi-1D runs at 8 Hz at each of the five accelerations"
    sc = scope(study, frequency_hz=8.0, confinement="q1d", targets=extracts.FIG5_ACCELS)
    runs = sc.study.runs
    lines, right, total, missing, wrong = [], 0, 0, [], []
    for target, expect in zip(extracts.FIG5_ACCELS, (True, True, True, False, False)):
        near = runs[(runs["target_accel_g"] - target).abs() < 0.005]
        if near.empty:
            missing.append(f"{target}")
            continue
        checks = [sc.study.extract("landing", run).periodicity() for _, run in near.iterrows()]
        total += len(checks)
        hits = sum(c.periodic == expect for c in checks)
        right += hits
        if hits < len(checks):
            wrong.append(f"{target}")
        lines.append(f"{target} ({'periodic' if expect else 'non-periodic'} in the paper): "
                     + ", ".join(f"{run.engine} seed {int(run.seed)} "
                                 + (f"period {c.periods} T" if c.periodic else "not periodic") + f" ({c.mismatch:.2g})"
                                 for c, (_, run) in zip(checks, near.iterrows())))
    finding = ("mismatch = rms of h(t) − h(t − nT) over the spread of h, h the lowest sphere's height above the "
               f"floor over the last {extracts.LANDING_PERIODS} periods, best n ≤ 4; periodic below "
               f"{claims.PERIODIC_MISMATCH}. " + "; ".join(lines))
    if missing:
        return Verdict(claim, source, needs, "Not every one of the five accelerations was run.",
                       finding + ". missing: " + ", ".join(missing), "not tested", sc.left_out)
    verdict = "agrees" if right == total else "partly" if right else "disagrees"
    summary = (f"{right} of {total} runs land as the paper says"
               + (f"; they differ at A_γ/g = {', '.join(wrong)}." if wrong else "."))
    return Verdict(claim, source, needs, summary, finding, verdict, sc.left_out)
