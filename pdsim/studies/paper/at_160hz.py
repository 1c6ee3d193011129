"""The paper's claims at 160 Hz (sec. 5, Figs. 2 and 3) tested on the paper's model: the power law of m
(k ≃ −2), m < 0 above A_γ/g ≈ 6, its ranking by confinement, the η law (η = 2 (m_p/M)(A_γ/g)^(−1)),
confinement, and the crossover of the impulse in 1D."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from pdsim.model.confinements import CONFINEMENTS
from pdsim.studies.paper import claims
from pdsim.studies.paper.confinement_claim import confinement_test
from pdsim.studies.paper.labels import LABELS
from pdsim.studies.paper.scope import confinements, coverage, covers, curve, scope
from pdsim.studies.paper.study import Study
from pdsim.studies.paper.tolerances import ABOUT, K_ABOUT, Z95
from pdsim.studies.paper.verdict import Verdict, overall
from pdsim.studies.paper.wording import effect, pm

MODERATE = (2.0, 6.0)
"""Sec. 5.1: the power law of m holds 'for moderate driving acceleration only, A_gamma/g < 6'; the
fits start at 2, above the rigid-body limit near 1."""
ETA_FROM = 3.0
"""Sec. 5.1: eta = 2 (m_p/M)(A_gamma/g)^-1 'for A_gamma/g >~ 3'."""
ALL = tuple(CONFINEMENTS)
"""Fig. 2's confinements: all four."""


def high_frequency(study: Study) -> list[Verdict]:
    """Sec. 5's claims (160 Hz, the native runs), in the paper's order: Fig. 2's, then Fig. 3's crossover."""
    sc = scope(study, frequency_hz=160.0, engine="native")
    points = sc.points()
    return [_power_of_m(points, sc.left_out), _negative_m(points, sc.left_out), _ranking(points, sc.left_out),
            _eta_law(points, sc.left_out),
            confinement_test(points, "160 Hz", "abstract, sec. 5.1, conclusions", (1.2, 20.0), sc.left_out),
            crossover(study)]


def _power_of_m(points: pd.DataFrame, left_out: str) -> Verdict:
    claim = "m ∝ (A_γ/g)^(k) with k ≃ −2 for all confinements, in the moderate range A_γ/g < 6"
    source = "abstract, sec. 5.1, Fig. 2(a)"
    needs = "each confinement at 160 Hz, three or more converged points spanning A_γ/g = 2-6"
    have, missing = coverage(points, ALL, *MODERATE, "the range")
    lines, ok, near, off, far = [], [], [], [], []
    for conf in have:
        fit = claims.power_law(*curve(points, conf, "m_over_mp"), *MODERATE)
        if not fit:
            continue
        gap = max(0.0, abs(fit.exponent + 2.0) - Z95 * fit.exponent_err)
        good = gap <= K_ABOUT
        ok.append(good)
        (near if good else off).append(f"{LABELS[conf]} ({fit.exponent:.2f})")
        if abs(fit.exponent + 1.0) > Z95 * fit.exponent_err + K_ABOUT:
            far.append(conf)
        lines.append(f"{LABELS[conf]}: k = {pm(fit.exponent, fit.exponent_err)}, k + 2 = "
                     f"{effect(fit.exponent + 2.0, fit.exponent_err, 2)}, k + 1 = "
                     f"{effect(fit.exponent + 1.0, fit.exponent_err, 2)} ({fit.points} points, {fit.lo:.2f}-{fit.hi:.2f})")
    if not ok:
        return Verdict(claim, source, needs, "No confinement has enough points in the moderate range.",
                       missing or "too few points", "not tested", left_out)
    verdict = overall(ok)
    if missing and verdict == "agrees":
        verdict = "not tested"
    summary = (f"In the moderate range m falls as a power law close to k = −2 in {', '.join(near) or 'no confinement'}"
               + (f", not in {', '.join(off)}" if off else "")
               + (f"; {'all' if len(far) == len(ok) else len(far)} of the {len(ok)} exponents are far from the IBBM's −1."
                  if far else "; none is far from the IBBM's −1."))
    finding = "; ".join(lines) + f". Agreement: the 95 % interval of k within {K_ABOUT} of −2." + (
        f" {missing}." if missing else "")
    return Verdict(claim, source, needs, summary, finding, verdict, left_out)


def _negative_m(points: pd.DataFrame, left_out: str) -> Verdict:
    claim = "m < 0 above A_γ/g ≳ 6 at 160 Hz"
    source = "abstract, sec. 5.1, Fig. 2(c)"
    needs = "each confinement at 160 Hz, converged points from A_γ/g ≤ 5 to ≥ 8 (both sides of 6)"
    have, missing = coverage(points, ALL, 5.0, 8.0, "the range", at_least=1)
    lines, ok, words = [], [], []
    for conf in have:
        a, y, e = curve(points, conf, "m_over_mp")
        cross = claims.crossing(a, y, e)
        neg = claims.negative(a, y, e)
        lowest = f"; lowest m/m_p {pm(neg.most_negative, neg.most_negative_err, 3)} at {neg.most_negative_at:.1f}"
        name = LABELS[conf]
        if cross.state == "crossing" and cross.stays_below:
            good = abs(cross.at - 6.0) <= ABOUT + Z95 * cross.err
            lines.append(f"{name}: m = 0 at A_γ/g = {pm(cross.at, cross.err)} and stays below" + lowest)
            words.append(f"{name} at {cross.at:.1f}")
        elif cross.state == "crossing":
            good = False
            lines.append(f"{name}: m dips below 0 at A_γ/g = {pm(cross.at, cross.err)} but is positive again above"
                         + lowest)
            words.append(f"{name} only dips")
        else:
            good = False
            lines.append(f"{name}: m stays {'positive' if cross.state == 'above' else 'negative'} over "
                         f"{cross.lo:.2f}-{cross.hi:.2f}" + lowest)
            words.append(f"{name} never")
        ok.append(good)
    if not ok:
        return Verdict(claim, source, needs, "No confinement was run on both sides of A_γ/g = 6.",
                       missing, "not tested", left_out)
    verdict = overall(ok)
    if missing and verdict == "agrees":
        verdict = "not tested"
    summary = "m turns negative for good: " + ", ".join(words) + " (the paper: near 6)."
    finding = "; ".join(lines) + (f". Agreement: the zero within {ABOUT:g} (plus two errors) of 6." +
                                  (f" {missing}." if missing else ""))
    return Verdict(claim, source, needs, summary, finding, verdict, left_out)


def _ranking(points: pd.DataFrame, left_out: str) -> Verdict:
    claim = "above A_γ/g ≈ 6 the negative m is largest in magnitude in 1D and decreases towards 2D and 3D"
    source = "sec. 5.1"
    needs = "strict 1D and at least one wider confinement at 160 Hz, converged points at the same A_γ/g ≥ 8"
    high = points[points["measured_accel_g"] >= 8.0]
    confs = confinements(high)
    common = None
    for conf in confs:
        targets = set(np.round(high[high["confinement"] == conf]["target_accel_g"], 3))
        common = targets if common is None else common & targets
    if "1d" not in confs or len(confs) < 2 or not common:
        have = ", ".join(f"{LABELS[c]}" for c in confs) or "none"
        return Verdict(claim, source, needs, "The runs do not reach A_γ/g ≥ 8 in 1D and another confinement alike.",
                       f"confinements with points at A_γ/g ≥ 8: {have}", "not tested", left_out)
    means, lines = {}, []
    for conf in confs:
        rows = high[(high["confinement"] == conf) & np.isin(np.round(high["target_accel_g"], 3), sorted(common))]
        means[conf] = (float(rows["m_over_mp"].mean()), float(np.sqrt(np.sum(rows["m_over_mp_err"] ** 2)) / len(rows)))
        lines.append(f"{LABELS[conf]}: mean m/m_p = {pm(*means[conf], 3)}")
    order = [c for c in ("1d", "q1d", "q2d", "3d") if c in means]
    most = min(means, key=lambda c: means[c][0])
    ranked = [means[c][0] for c in order]
    negative = means[most][0] + Z95 * means[most][1] < 0
    verdict = ("agrees" if ranked == sorted(ranked) and most == "1d" and negative
               else "partly" if most == "1d" and negative else "disagrees")
    summary = (f"Above A_γ/g = 8 the lowest mean m is {LABELS[most]}'s "
               f"({means[most][0]:+.3f}), {'below' if negative else 'not significantly below'} zero; "
               f"strict 1D's is {means['1d'][0]:+.3f}.")
    finding = (f"means over the {len(common)} accelerations ≥ 8 all of them share ("
               + ", ".join(f"{a:g}" for a in sorted(common)) + "): " + "; ".join(lines))
    return Verdict(claim, source, needs, summary, finding, verdict, left_out)


def _eta_law(points: pd.DataFrame, left_out: str) -> Verdict:
    claim = "η = 2 (m_p/M)(A_γ/g)^(−1) for A_γ/g ≳ 3, all confinements"
    source = "abstract, sec. 5.1, conclusions"
    needs = "each confinement at 160 Hz, converged points spanning A_γ/g = 3-10"
    have, missing = coverage(points, ALL, ETA_FROM, 10.0, "the range")
    lines, ok, shape, size = [], [], [], []
    for conf in have:
        fit = claims.power_law(*curve(points, conf, "eta_over_mass_ratio"), ETA_FROM, math.inf)
        if not fit:
            continue
        exp_ok = abs(fit.exponent + 1.0) <= Z95 * fit.exponent_err + K_ABOUT / 2
        pre_ok = abs(fit.prefactor - 2.0) <= Z95 * fit.prefactor_err
        ok.append(exp_ok and pre_ok)
        shape.append(exp_ok)
        size.append(pre_ok)
        lines.append(f"{LABELS[conf]}: η/(m_p/M) = ({pm(fit.prefactor, fit.prefactor_err)}) "
                     f"(A_γ/g)^({pm(fit.exponent, fit.exponent_err)}) over {fit.lo:.2f}-{fit.hi:.2f}; "
                     f"exponent + 1 = {effect(fit.exponent + 1.0, fit.exponent_err, 2)}, prefactor − 2 = "
                     f"{effect(fit.prefactor - 2.0, fit.prefactor_err, 2)}")
    if not ok:
        return Verdict(claim, source, needs, "No confinement spans A_γ/g = 3-10.", missing, "not tested", left_out)
    verdict = overall(ok)
    if missing and verdict == "agrees":
        verdict = "not tested"
    summary = (f"η falls close to (A_γ/g)^(−1) in {sum(shape)} of {len(shape)} confinements, with the prefactor 2 "
               f"in {sum(size)} of {len(size)}.")
    finding = ("; ".join(lines) + f". Agreement: exponent within {K_ABOUT / 2:g} (plus two errors) of −1 and "
               "prefactor within two errors of 2." + (f" {missing}." if missing else ""))
    return Verdict(claim, source, needs, summary, finding, verdict, left_out)


def crossover(study: Study) -> Verdict:
    claim = "in 1D at 160 Hz the impulse moves from quarters (1)+(2) to (3)+(4) at A_γ/g ≈ 6.5, where m changes sign"
    source = "sec. 5.2, Fig. 3"
    needs = "strict 1D at 160 Hz, converged points from A_γ/g ≤ 5 to ≥ 8 (both sides of 6.5)"
    sc = scope(study, frequency_hz=160.0, confinement="1d", engine="native")
    points = sc.points()
    a = points["measured_accel_g"]
    if not covers(a, 5.0, 8.0):
        return Verdict(claim, source, needs, "The strict 1D runs do not reach both sides of A_γ/g = 6.5.",
                       f"strict 1D at 160 Hz reaches {a.min():.2f}-{a.max():.2f}" if len(a) else "no strict 1D run",
                       "not tested", sc.left_out)
    cross = claims.crossing(a, points["impulse_fraction_12"], points["impulse_fraction_12_err"], level=0.5)
    zero = claims.crossing(a, points["m_over_mp"], points["m_over_mp_err"])
    parts = [f"impulse crossover at A_γ/g = {pm(cross.at, cross.err)}" if cross.state == "crossing"
             else f"the fraction in (1)+(2) stays {cross.state} 1/2 over {cross.lo:.2f}-{cross.hi:.2f}",
             f"m = 0 at {pm(zero.at, zero.err)}" if zero.state == "crossing"
             else f"m stays {'positive' if zero.state == 'above' else 'negative'} over {zero.lo:.2f}-{zero.hi:.2f}"]
    together = near = False
    if cross.state == "crossing":
        near = abs(cross.at - 6.5) <= ABOUT + Z95 * cross.err
        parts.append(f"crossover − 6.5 = {effect(cross.at - 6.5, cross.err, 2)}")
    if cross.state == "crossing" and zero.state == "crossing":
        gap = cross.at - zero.at
        together = abs(gap) <= ABOUT + Z95 * math.hypot(cross.err, zero.err)
        parts.append(f"crossover − zero of m = {effect(gap, math.hypot(cross.err, zero.err), 2)}")
    verdict = "agrees" if together and near else "partly" if together or near else "disagrees"
    summary = ("The impulse does move to quarters (3)+(4) " + (f"at {cross.at:.1f}" if cross.state == "crossing" else "nowhere")
               + (", where m changes sign" if together else ", not where m changes sign") + " — "
               + ("near the paper's 6.5." if near else "far from the paper's 6.5."))
    finding = "; ".join(parts) + (f". 'partly': the two coincide as the paper says, but not at 6.5 (tolerance "
                                  f"{ABOUT:g} plus two errors)." if together and not near else "")
    return Verdict(claim, source, needs, summary, finding, verdict, sc.left_out)
