"""The paper's claims tested on a study's runs: one :class:`Verdict` per claim, with what the runs show.

Every number is computed from the runs (:mod:`.claims` on :func:`.study.pooled` points); the claims
themselves are quoted from the paper, with the section they come from. Three rules keep a verdict
from saying more than its runs show:

- **Each claim states the range it needs** (confinements, accelerations, frequency). Runs that do not
  cover it make the verdict *not tested*, and the finding says what is missing.
- **Runs that are not pooled are left out** (:func:`pdsim.analysis.ensemble.pooled_runs`: a steady state
  that began after the discarded transient, or, at a point with fewer than four steady seeds, too few
  independent samples for the run's own error); each verdict lists those it left out.
- **Differences are effects with a 95 % interval**, not counts of errors: with two to four seeds an
  error is itself uncertain by tens of per cent, so a significance beyond :data:`MAX_SIGMA` or a
  p-value below :data:`MIN_P` is written as a bound.

Text is plain Unicode with two marks, ``_γ``/``_p`` (a subscript) and ``^(...)`` (a superscript),
which :mod:`.report` turns into HTML after escaping it and ``claims.md`` keeps as they are.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from pdsim.analysis import ensemble, ibbm
from pdsim.model.confinements import CONFINEMENTS
from pdsim.studies.paper import claims, extracts
from pdsim.studies.paper.labels import LABELS
from pdsim.studies.paper.study import POINT_KEYS, Study, knob, seed_groups

MODERATE = (2.0, 6.0)
"""Sec. 5.1: the power law of m holds 'for moderate driving acceleration only, A_gamma/g < 6'; the
fits start at 2, above the rigid-body limit near 1."""
ETA_FROM = 3.0
"""Sec. 5.1: eta = 2 (m_p/M)(A_gamma/g)^-1 'for A_gamma/g >~ 3'."""
ABOUT = 1.0
"""The paper's '~' on an acceleration (it quotes A_gamma/g to one digit, '~6'): a found crossing
agrees with a quoted one when they differ by less than this plus two errors (95 %)."""
K_ABOUT = 0.25
"""The paper's '≃' on an exponent read off a log-log plot (k ≃ −2 against the IBBM's −1): a fitted
exponent agrees when its 95 % interval reaches within this of the quoted one."""
JUMP_MIN = 0.1
"""A jump of m/m_p at 8 Hz: a rise of at least 0.1 (and 3 errors) between neighbouring points; the
paper's jumps are 0.2-0.4."""
PAPER_JUMPS = (4.0, 6.0, 10.0)
"""Sec. 6.1's text: 'At A_gamma/g ~ 4.0, m/m_p suddenly grows ... repeated at ~6.0, and 10.0'."""
Z95 = 1.96
MAX_SIGMA = 5.0
"""Significances are written up to this; beyond, as '> 5σ' (what two to four seeds can resolve)."""
MIN_P = 1e-6
"""p-values below this are written as 'p < 10^(−6)': the tail of a χ² with errors from few seeds."""

LEGEND = {
    "agrees": "our runs agree with the claim for every condition it names (confinements, range), within "
              "the tolerance stated in the finding",
    "partly": "the claim holds for some of the conditions it names and fails for the others; the sentence "
              "says which",
    "disagrees": "the claim fails for every condition tested",
    "inconclusive": "the runs cover the claim's range but cannot decide it (the sentence says why)",
    "not tested": "the runs do not cover what the claim needs; the finding says what is missing",
}
"""What each verdict means, printed above the claims on the page and in ``claims.md``."""


@dataclass(frozen=True)
class Verdict:
    claim: str
    source: str
    needs: str
    """The range of runs the claim needs to be tested."""
    summary: str
    """One plain sentence: what our runs say about the claim."""
    finding: str
    """The numbers behind it."""
    verdict: str
    """A key of :data:`LEGEND`."""
    left_out: str = ""
    """The unconverged runs in the claim's range that were left out of it."""


def pm(value: float, err: float, digits: int = 2) -> str:
    if not math.isfinite(value):
        return "n/a"
    return f"{value:.{digits}f} ± {err:.{digits}f}" if math.isfinite(err) else f"{value:.{digits}f}"


def effect(value: float, err: float, digits: int = 3) -> str:
    """A difference with its 95 % interval: '+0.082 (95 % CI +0.061 to +0.103)'."""
    if not math.isfinite(value):
        return "n/a"
    if not math.isfinite(err):
        return f"{value:+.{digits}f}"
    return (f"{value:+.{digits}f} (95 % CI {value - Z95 * err:+.{digits}f} to "
            f"{value + Z95 * err:+.{digits}f})")


def sigmas(z: float) -> str:
    """A significance, written as a bound beyond :data:`MAX_SIGMA`."""
    if not math.isfinite(z):
        return "n/a"
    return f"{z:+.1f}σ" if abs(z) <= MAX_SIGMA else ("> 5σ" if z > 0 else "< −5σ")


def p_text(p: float) -> str:
    if p < MIN_P:
        return "p < 10^(−6)"
    if p < 1e-4:
        # no e-notation in the text: 1.0·10^(−6), not 1e-06
        mantissa, exponent = f"{p:.1e}".split("e")
        return f"p = {mantissa}·10^(−{abs(int(exponent))})"
    return f"p = {p:.2g}"


def _curve(points: pd.DataFrame, conf: str, column: str):
    rows = points[points["confinement"] == conf]
    return rows["measured_accel_g"].to_numpy(), rows[column].to_numpy(), rows[f"{column}_err"].to_numpy()


def _confinements(points: pd.DataFrame) -> list[str]:
    return [c for c in CONFINEMENTS if c in set(points["confinement"])]


def _names(confinements) -> str:
    return ", ".join(LABELS[c] for c in confinements)


def _pooled(runs: pd.DataFrame) -> pd.Series:
    """Whether each run is pooled into its state point: the one rule of
    :func:`pdsim.analysis.ensemble.pooled_runs`, applied per point (:data:`POINT_KEYS`) to its distinct
    seeds (:func:`.study.seed_groups`)."""
    keep = pd.Series(False, index=runs.index)
    if runs.empty:
        return keep
    for _, index, records in seed_groups(runs):
        by_record = dict(zip(map(id, records), index))
        keep[[by_record[id(r)] for r in ensemble.pooled_runs(records)]] = True
    return keep


@dataclass(frozen=True)
class Scope:
    """The converged runs of a claim's range, as a study, and the unconverged runs left out of it."""

    study: Study
    left_out: str

    def points(self) -> pd.DataFrame:
        return self.study.points()


def scope(study: Study, baseline: bool = True, targets: tuple[float, ...] = (), **where) -> Scope:
    """The runs ``where`` says (of the paper's model unless not ``baseline``; at ``targets`` A_gamma/g
    only, if given), split into the converged and the unconverged."""
    sub = (study.baseline() if baseline else study).where(**where)
    if targets:
        near = np.any([np.abs(sub.runs["target_accel_g"] - t) < 0.005 for t in targets], axis=0)
        sub = Study(sub.runs[near], sub.sources, sub.store)
    ok = _pooled(sub.runs)
    left = sub.runs[~ok].sort_values(["confinement", "frequency_hz", "target_accel_g", "seed"])
    groups: dict[str, list[str]] = {}
    for r in left.itertuples():
        where = (f"{LABELS.get(r.confinement, r.confinement)} {r.frequency_hz:g} Hz"
                 + ("" if r.engine == "native" else " LIGGGHTS") + (f" [{r.variant}]" if r.variant else ""))
        label = f"{r.target_accel_g:.3g} g s{int(r.seed)}"
        if label not in groups.setdefault(where, []):
            groups[where].append(label)
    text = (f"{len(left)} runs: " + "; ".join(f"{where}: {', '.join(runs)}" for where, runs in groups.items())
            if len(left) else "")
    return Scope(Study(sub.runs[ok], sub.sources, sub.store), text)


def covers(accel, lo: float, hi: float, points: int = 3) -> bool:
    """Points reach down to ``lo`` and up to ``hi`` (within 10 %), and ``points`` of them lie in between."""
    a = np.asarray(accel, dtype=float)
    a = a[np.isfinite(a)]
    if not a.size or a.min() > 1.1 * lo or a.max() < 0.9 * hi:
        return False
    return int(((a >= 0.9 * lo) & (a <= 1.1 * hi)).sum()) >= points


def _coverage(points: pd.DataFrame, wanted, lo: float, hi: float, what: str, at_least: int = 3) -> tuple[list[str], str]:
    """(the confinements of ``wanted`` whose points cover [lo, hi], what is missing as text)."""
    have, missing = [], []
    for conf in wanted:
        a = points[points["confinement"] == conf]["measured_accel_g"]
        if covers(a, lo, hi, at_least):
            have.append(conf)
        elif len(a):
            inside = int(((a >= 0.9 * lo) & (a <= 1.1 * hi)).sum())
            missing.append(f"{LABELS[conf]}'s converged points span {a.min():.2f}-{a.max():.2f}, "
                           f"{inside} of them in {lo:g}-{hi:g}")
        else:
            missing.append(f"no converged {LABELS[conf]} run")
    return have, ("missing " + what + ": " + "; ".join(missing)) if missing else ""


def _overall(ok: list[bool]) -> str:
    return "agrees" if ok and all(ok) else "partly" if any(ok) else "disagrees"


def verdicts(study: Study) -> list[Verdict]:
    """One verdict per claim, in the paper's order, then our own (the engines), on the runs of the paper's
    campaigns (:meth:`.study.Study.paper_part`: the studies with a section of their own are left out)."""
    study = study.paper_part()
    found = [*_high_frequency(study), _crossover(study), *low_frequency(study), _periodic(study),
             _coupling(study), *_masmoudi(study), _engines(study)]
    return [_say_left_out(v) for v in found]


def _say_left_out(v: Verdict) -> Verdict:
    """A claim not tested while unconverged runs in its range were left out says so in its sentence."""
    if v.verdict != "not tested" or not v.left_out:
        return v
    count = v.left_out.split(" ", 1)[0]
    return dataclasses.replace(v, summary=f"{v.summary} {count} unconverged run(s) in its range were left out; "
                                          "longer runs would test it.")


ALL = tuple(CONFINEMENTS)
LOW_FREQUENCY = ("q1d", "q2d", "3d")
"""Fig. 4's confinements (the paper runs no strict 1D column at 8 Hz)."""


def _high_frequency(study: Study) -> list[Verdict]:
    sc = scope(study, frequency_hz=160.0, engine="native")
    points = sc.points()
    return [_power_of_m(points, sc.left_out), _negative_m(points, sc.left_out), _ranking(points, sc.left_out),
            _eta_law(points, sc.left_out),
            _confinement_test(points, "160 Hz", "abstract, sec. 5.1, conclusions", (1.2, 20.0), sc.left_out)]


def _power_of_m(points: pd.DataFrame, left_out: str) -> Verdict:
    claim = "m ∝ (A_γ/g)^(k) with k ≃ −2 for all confinements, in the moderate range A_γ/g < 6"
    source = "abstract, sec. 5.1, Fig. 2(a)"
    needs = "each confinement at 160 Hz, three or more converged points spanning A_γ/g = 2-6"
    have, missing = _coverage(points, ALL, *MODERATE, "the range")
    lines, ok, near, off, far = [], [], [], [], []
    for conf in have:
        fit = claims.power_law(*_curve(points, conf, "m_over_mp"), *MODERATE)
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
    verdict = _overall(ok)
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
    have, missing = _coverage(points, ALL, 5.0, 8.0, "the range", at_least=1)
    lines, ok, words = [], [], []
    for conf in have:
        a, y, e = _curve(points, conf, "m_over_mp")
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
    verdict = _overall(ok)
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
    confs = _confinements(high)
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
    have, missing = _coverage(points, ALL, ETA_FROM, 10.0, "the range")
    lines, ok, shape, size = [], [], [], []
    for conf in have:
        fit = claims.power_law(*_curve(points, conf, "eta_over_mass_ratio"), ETA_FROM, math.inf)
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
    verdict = _overall(ok)
    if missing and verdict == "agrees":
        verdict = "not tested"
    summary = (f"η falls close to (A_γ/g)^(−1) in {sum(shape)} of {len(shape)} confinements, with the prefactor 2 "
               f"in {sum(size)} of {len(size)}.")
    finding = ("; ".join(lines) + f". Agreement: exponent within {K_ABOUT / 2:g} (plus two errors) of −1 and "
               "prefactor within two errors of 2." + (f" {missing}." if missing else ""))
    return Verdict(claim, source, needs, summary, finding, verdict, left_out)


def _confinement_test(points: pd.DataFrame, where: str, source: str, span: tuple[float, float],
                      left_out: str) -> Verdict:
    claim = f"lateral confinement changes neither m nor η ({where})"
    needs = "two or more confinements at three or more common accelerations"
    lines, differ, tested, largest = [], [], 0, []
    for column, name in (("m_over_mp", "m/m_p"), ("eta_over_mass_ratio", "η/(m_p/M)")):
        curves = {c: (points[points["confinement"] == c]["target_accel_g"].to_numpy(), *_curve(points, c, column)[1:])
                  for c in _confinements(points)}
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


def _crossover(study: Study) -> Verdict:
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


def low_frequency(study: Study) -> list[Verdict]:
    """Fig. 4's claims (8 Hz, the native runs): the jumps, no negative m, the bounds, confinement; also read
    the other ways sec. 4 leaves open (:mod:`.readings`)."""
    sc = scope(study, frequency_hz=8.0, engine="native")
    points = sc.points()
    return [_jumps(points, sc.left_out), _no_negative(points, sc.left_out), _bounds(points, sc.left_out),
            _confinement_test(points, "8 Hz", "sec. 6.1, conclusions", (1.2, 12.0), sc.left_out)]


def _jumps(points: pd.DataFrame, left_out: str) -> Verdict:
    zeros = ibbm.loss_factor_zeros(3)
    claim = ("at 8 Hz m/m_p jumps up sharply at A_γ/g ≈ 4.0, 6.0 and 10.0 (text; Eq. 12's zeros are "
             + ", ".join(f"{z:.2f}" for z in zeros) + ")")
    source = "sec. 6.1, Fig. 4"
    needs = "quasi-1D, quasi-2D and 3D at 8 Hz, converged points spanning A_γ/g = 3.5-10.5, spaced ≤ 0.5"
    have, missing = _coverage(points, LOW_FREQUENCY, 3.5, 10.5, "the range")
    dense = [c for c in have if np.nanmax(np.diff(np.sort(points[points["confinement"] == c]["measured_accel_g"]))) <= 0.55]
    if len(dense) < len(have):
        missing = (missing + "; " if missing else "missing ") + "spacing ≤ 0.5 in " + _names(set(have) - set(dense))
    found, lines = {}, []
    for conf in dense:
        found[conf] = claims.jumps(*_curve(points, conf, "m_over_mp"), JUMP_MIN)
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
               f"across {_names(found)}; of Eq. 12's zeros, {sum(map(sum, zero_hits.values()))} of {3 * len(found)}.")
    finding = ("jumps found (a rise ≥ 0.1 and three errors between neighbours): " + "; ".join(lines)
               + f". A jump matches a quoted value within {ABOUT / 2:g} plus its own width." + (
                   " 'partly': some of the quoted jumps are found, not all, in every confinement." if verdict == "partly" else "")
               + (f" {missing}." if missing else ""))
    return Verdict(claim, source, needs, summary, finding, verdict, left_out)


FIG4_RANGE = "quasi-1D, quasi-2D and 3D at 8 Hz, converged points spanning A_γ/g = 1.5-10"
"""What the claims on the whole of Fig. 4 need."""


def _no_negative(points: pd.DataFrame, left_out: str) -> Verdict:
    claim, source, needs = "no negative apparent mass at 8 Hz", "sec. 6.1", FIG4_RANGE
    have, missing = _coverage(points, LOW_FREQUENCY, 1.5, 10.0, "the range")
    if not have:
        return Verdict(claim, source, needs, "No confinement spans 1.5-10 at 8 Hz.", missing, "not tested", left_out)
    lines, negatives = [], []
    for conf in have:
        neg = claims.negative(*_curve(points, conf, "m_over_mp"))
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
    have, missing = _coverage(points, LOW_FREQUENCY, 1.5, 10.0, "the range")
    if not have:
        return Verdict(claim, source, needs, "No confinement spans 1.5-10 at 8 Hz.", missing, "not tested", left_out)
    lines, broken = [], {}
    for conf in have:
        for column, bound, name in (("m_over_mp", lambda a: 1 / a, "m/m_p ≤ (A_γ/g)^(−1)"),
                                    ("eta_over_mass_ratio", lambda a: 2 / a, "η/(m_p/M) ≤ 2(A_γ/g)^(−1)")):
            b = claims.upper_bound(*_curve(points, conf, column), bound)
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


def _periodic(study: Study) -> Verdict:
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


def sensitivity_table(study: Study) -> pd.DataFrame:
    """The zero of m for the paper's model and each variant, strict 1D at 160 Hz (converged runs)."""
    points = scope(study, baseline=False, frequency_hz=160.0, confinement="1d", engine="native").points()
    rows = []
    for label, group in points.groupby("variant"):
        cross = claims.crossing(group["measured_accel_g"], group["m_over_mp"], group["m_over_mp_err"])
        neg = claims.negative(group["measured_accel_g"], group["m_over_mp"], group["m_over_mp_err"])
        if cross.state == "crossing" and cross.stays_below:
            zero = pm(cross.at, cross.err)
        elif cross.state == "crossing":
            zero = f"a dip at {pm(cross.at, cross.err)}, positive again above"
        else:
            zero = f"none: m {'> 0' if cross.state == 'above' else '< 0'} over {cross.lo:.1f}-{cross.hi:.1f}"
        proper = cross.state == "crossing" and cross.stays_below
        rows.append({"variant": label or "paper's model", "knob": knob(label), "points": len(group),
                     "seeds": int(group["seeds"].min()), "m_p/M": float(group["mass_ratio"].mean()),
                     "zero of m (A_γ/g)": zero, "points < 0 by > 2 errors": len(neg.accel_g),
                     "at": cross.at if proper else math.nan, "err": cross.err if proper else math.nan,
                     "lowest m/m_p": pm(float(group['m_over_mp'].min()),
                                        float(group.loc[group['m_over_mp'].idxmin(), 'm_over_mp_err']), 3),
                     "lo": float(group["measured_accel_g"].min()), "hi": float(group["measured_accel_g"].max())})
    return pd.DataFrame(rows)


def _coupling(study: Study) -> Verdict:
    claim = ("negative m comes from the coupling of the box to the primary system; a kinematic drive "
             "(Masmoudi et al.) hides it")
    source = "sec. 5.2"
    needs = ("strict 1D at 160 Hz under the coupled and the kinematic drive, converged points spanning A_γ/g = 4-12 "
             "(both sides of the paper's zero near 6)")
    left_out = scope(study, baseline=False, frequency_hz=160.0, confinement="1d", engine="native").left_out
    table = sensitivity_table(study)
    kinds = set(table["knob"]) if not table.empty else set()
    if "paper" not in kinds or "kinematic" not in kinds:
        return Verdict(claim, source, needs, "The coupled and kinematic drives were not both run.",
                       "missing: " + " and ".join(k for k in ("paper", "kinematic") if k not in kinds), "not tested",
                       left_out)
    paper = table[table["knob"] == "paper"].iloc[0]
    kin = table[table["knob"] == "kinematic"].iloc[0]
    short = [f"{r['variant']} reaches {r['lo']:.1f}-{r['hi']:.1f}" for r in (paper, kin)
             if not (r["lo"] <= 4.4 and r["hi"] >= 10.8)]
    if short:
        return Verdict(claim, source, needs, "The drives were not both run over 4-12.", "; ".join(short),
                       "not tested", left_out)
    shifts = [f"{row['variant']}: {effect(row['at'] - paper['at'], math.hypot(row['err'], paper['err']), 2)}"
              for _, row in table.iterrows()
              if row["knob"] != "paper" and math.isfinite(row["at"]) and math.isfinite(paper["at"])]
    base = scope(study, frequency_hz=160.0, confinement="1d", engine="native").points()
    coupled_negative = claims.negative(base["measured_accel_g"], base["m_over_mp"], base["m_over_mp_err"])
    finding = (f"zero of m, coupled: {paper['zero of m (A_γ/g)']}; kinematic: {kin['zero of m (A_γ/g)']}. "
               "Shift of the zero by each model choice: " + ("; ".join(shifts) or "none found")
               + f". Below zero by more than two errors under the coupled drive: {len(coupled_negative.accel_g)} of "
               f"{coupled_negative.points} points (lowest m/m_p {effect(coupled_negative.most_negative, coupled_negative.most_negative_err)})")
    coupled_zero, kinematic_zero = math.isfinite(paper["at"]), math.isfinite(kin["at"])
    if not coupled_zero or not coupled_negative.accel_g:
        # with no m < 0 under the coupled drive there is nothing for the kinematic drive to hide
        verdict = "inconclusive"
        summary = (("Under the coupled drive strict 1D m reaches zero but never goes significantly below it"
                    if coupled_zero else "Under the coupled drive strict 1D m never turns negative")
                   + ", so there is no negative m for the kinematic drive to hide.")
    elif not kinematic_zero:
        verdict, summary = "agrees", "m turns negative under the coupled drive and stays positive under the kinematic one."
    elif abs(kin["at"] - paper["at"]) <= Z95 * math.hypot(kin["err"], paper["err"]):
        verdict, summary = "disagrees", "Both drives make m negative, at the same acceleration."
    else:
        verdict, summary = "partly", "Both drives make m negative, the kinematic one at another acceleration."
    return Verdict(claim, source, needs, summary, finding, verdict, left_out)


def _masmoudi(study: Study) -> list[Verdict]:
    """Masmoudi et al. 2016 as the paper quotes them (sec. 5.1): strict 1D simulations with the box's motion
    imposed, and the IBBM, give m ∝ (A_γ/g)^−1 and η ∝ (A_γ/g)^−1. Tested on our kinematic runs."""
    sc = scope(study, baseline=False, frequency_hz=160.0, confinement="1d", engine="native", drive="kinematic")
    points = sc.points()
    points = points[points["variant"] == "kinematic"]
    needs = "strict 1D under the kinematic drive, converged points spanning A_γ/g = 4-15 (within the IBBM's A_γ/g ≳ 3)"
    out = []
    for column, law, label, ideal in (
            ("m_over_mp", "m ∝ (A_γ/g)^(−1)", "m", ibbm.apparent_mass_over_mp),
            ("eta_over_mass_ratio", "η ∝ (A_γ/g)^(−1) (η = 2 (m_p/M)(A_γ/g)^(−1))", "η",
             ibbm.loss_factor_bound_over_mass_ratio)):
        claim = f"strict 1D with the box's motion imposed (and the IBBM) gives {law}"
        source = "sec. 5.1 quoting Masmoudi et al. 2016 [7]"
        a = points["measured_accel_g"]
        if not covers(a, 4.0, 15.0):
            out.append(Verdict(claim, source, needs, "No kinematic strict 1D runs span 4-15.",
                               f"kinematic strict 1D reaches {a.min():.2f}-{a.max():.2f}" if len(a) else
                               "no kinematic strict 1D run", "not tested", sc.left_out))
            continue
        fit = claims.power_law(a, points[column], points[f"{column}_err"], 3.0, math.inf)
        grid = np.geomspace(3.0, float(a.max()), 50)
        theory = claims.power_law(grid, ideal(grid), np.full_like(grid, 1e-9), 3.0, math.inf)
        if not fit:
            out.append(Verdict(claim, source, needs, f"Too few positive {label} to fit.",
                               f"fewer than three positive {label} at A_γ/g ≥ 3", "not tested", sc.left_out))
            continue
        good = abs(fit.exponent + 1.0) <= Z95 * fit.exponent_err + K_ABOUT / 2
        summary = (f"Our kinematic strict 1D {label} falls as (A_γ/g)^({fit.exponent:.2f}), "
                   + ("close to" if good else "not") + " the −1 Masmoudi et al. report; the IBBM as implemented "
                   f"here gives {theory.exponent:.2f}.")
        finding = (f"{label} fit over {fit.lo:.2f}-{fit.hi:.2f} ({fit.points} points): prefactor "
                   f"{pm(fit.prefactor, fit.prefactor_err)}, exponent {pm(fit.exponent, fit.exponent_err)}, exponent + 1 "
                   f"= {effect(fit.exponent + 1.0, fit.exponent_err, 2)}; IBBM (Eqs. 13-14) over the same range: "
                   f"exponent {theory.exponent:.3f}. Agreement: exponent within {K_ABOUT / 2:g} (plus two errors) of −1.")
        out.append(Verdict(claim, source, needs, summary, finding, "agrees" if good else "disagrees", sc.left_out))
    return out


def _engines(study: Study) -> Verdict:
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
