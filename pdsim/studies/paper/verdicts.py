"""The paper's claims tested on a study's runs: one :class:`Verdict` per claim, with what the runs show.

Every number is computed from the runs (:mod:`.claims` on :func:`.study.pooled` points); the claims
themselves are quoted from the paper, with the section they come from. A claim whose runs are
missing is listed as not tested, never guessed. :mod:`.report` writes them onto the page.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from pdsim.analysis import ibbm
from pdsim.model.confinements import CONFINEMENTS
from pdsim.studies.paper import claims, figures
from pdsim.studies.paper.study import Study

MODERATE = (2.0, 6.0)
"""Sec. 5.1: the power law of m holds 'for moderate driving acceleration only, A_gamma/g < 6'; the
fits start at 2, above the rigid-body limit near 1."""
ETA_FROM = 3.0
"""Sec. 5.1: eta = 2 (m_p/M)(A_gamma/g)^-1 'for A_gamma/g >~ 3'."""
ABOUT = 1.0
"""The paper's '~' on an acceleration (it quotes A_gamma/g to one digit, '~6'): a found crossing
agrees with a quoted one when they differ by less than this plus three errors."""
JUMP_MIN = 0.1
"""A jump of m/m_p at 8 Hz: a rise of at least 0.1 (and 3 errors) between neighbouring points; the
paper's jumps are 0.2-0.4."""
PAPER_JUMPS = (4.0, 6.0, 10.0)
"""Sec. 6.1's text: 'At A_gamma/g ~ 4.0, m/m_p suddenly grows ... repeated at ~6.0, and 10.0'."""


@dataclass(frozen=True)
class Verdict:
    claim: str
    source: str
    finding: str
    verdict: str
    """'agrees', 'disagrees', 'partly', 'inconclusive' (the runs cannot decide) or 'not tested' (no runs)."""


def pm(value: float, err: float, digits: int = 2) -> str:
    if not math.isfinite(value):
        return "n/a"
    return f"{value:.{digits}f} ± {err:.{digits}f}" if math.isfinite(err) else f"{value:.{digits}f}"


def _curve(points: pd.DataFrame, conf: str, column: str):
    rows = points[points["confinement"] == conf]
    return rows["measured_accel_g"].to_numpy(), rows[column].to_numpy(), rows[f"{column}_err"].to_numpy()


def _confinements(points: pd.DataFrame) -> list[str]:
    return [c for c in CONFINEMENTS if c in set(points["confinement"])]


def _native(study: Study, frequency: float) -> pd.DataFrame:
    return study.baseline().where(frequency_hz=frequency, engine="native").points()


def verdicts(study: Study) -> list[Verdict]:
    out = []
    hi = _native(study, 160.0)
    lo = _native(study, 8.0)
    if hi.empty:
        out.append(Verdict("All claims about 160 Hz", "sec. 5", "no native run of the paper's model at 160 Hz",
                           "not tested"))
    else:
        out += _high_frequency(hi)
    fig3 = study.baseline().where(frequency_hz=160.0, confinement="1d", engine="native").points()
    out.append(_crossover(fig3))
    if lo.empty:
        out.append(Verdict("All claims about 8 Hz", "sec. 6", "no native run of the paper's model at 8 Hz",
                           "not tested"))
    else:
        out += _low_frequency(lo)
    out.append(_periodic(study))
    out.append(_coupling(study))
    out.append(_engines(study))
    return out


def _high_frequency(points: pd.DataFrame) -> list[Verdict]:
    out = []
    fits, lines = {}, []
    for conf in _confinements(points):
        fit = claims.power_law(*_curve(points, conf, "m_over_mp"), *MODERATE)
        fits[conf] = fit
        if fit:
            lines.append(f"{figures.LABELS[conf]}: k = {pm(fit.exponent, fit.exponent_err)} "
                         f"({fit.points} points, {fit.lo:.2f}-{fit.hi:.2f}; {fit.z(-2.0):+.1f}σ from −2, "
                         f"{fit.z(-1.0):+.1f}σ from −1)")
    good = [f for f in fits.values() if f]
    minus2 = [abs(f.z(-2.0)) <= 3 for f in good]
    out.append(Verdict(
        "m ∝ (A<sub>γ</sub>/g)<sup>k</sup> with k ≃ −2 for all confinements, in the moderate range A<sub>γ</sub>/g < 6",
        "abstract, sec. 5.1, Fig. 2(a)", "; ".join(lines) or "too few points in the range",
        "not tested" if not good else "agrees" if all(minus2) else "partly" if any(minus2) else "disagrees"))
    lines, agree = [], []
    for conf in _confinements(points):
        cross = claims.crossing(*_curve(points, conf, "m_over_mp"))
        neg = claims.negative(*_curve(points, conf, "m_over_mp"))
        significant = f"; lowest m/m<sub>p</sub> {pm(neg.most_negative, neg.most_negative_err, 3)} at {neg.most_negative_at:.1f}"
        if cross.state == "crossing" and not cross.stays_below:
            lines.append(f"{figures.LABELS[conf]}: m dips below 0 at A<sub>γ</sub>/g = {pm(cross.at, cross.err)} "
                         f"but is positive again above" + significant)
            agree.append(False)
        elif cross.state == "crossing":
            lines.append(f"{figures.LABELS[conf]}: m = 0 at A<sub>γ</sub>/g = {pm(cross.at, cross.err)}" + significant)
            agree.append(abs(cross.at - 6.0) <= ABOUT + 3 * cross.err)
        else:
            lines.append(f"{figures.LABELS[conf]}: m stays {'positive' if cross.state == 'above' else 'negative'} "
                         f"over {cross.lo:.2f}-{cross.hi:.2f}")
            agree.append(False)
    out.append(Verdict("m < 0 above A<sub>γ</sub>/g ≳ 6 at 160 Hz", "abstract, sec. 5.1, Fig. 2(c)", "; ".join(lines),
                       "agrees" if all(agree) else "partly" if any(agree) else "disagrees"))
    lines, means = [], {}
    for conf in _confinements(points):
        a, y, e = _curve(points, conf, "m_over_mp")
        keep = a >= 8.0
        if keep.sum():
            means[conf] = (float(np.mean(y[keep])), float(np.sqrt(np.sum(e[keep] ** 2)) / keep.sum()))
            lines.append(f"{figures.LABELS[conf]}: mean m/m<sub>p</sub> over A<sub>γ</sub>/g ≥ 8 = {pm(*means[conf], 3)}")
    order = [c for c in ("1d", "q1d", "q2d", "3d") if c in means]
    if len(order) >= 2:
        ranked = [means[c][0] for c in order]
        most = min(means, key=lambda c: means[c][0])
        verdict = "agrees" if ranked == sorted(ranked) and most == order[0] else (
            "partly" if most == "1d" else "disagrees")
        finding = "; ".join(lines) + f". Most negative: {figures.LABELS[most]}."
    else:
        verdict, finding = "not tested", "fewer than two confinements above A_γ/g = 8"
    out.append(Verdict("above A<sub>γ</sub>/g ≈ 6 the negative m is largest in magnitude in 1D and decreases "
                       "towards 2D and 3D", "sec. 5.1", finding, verdict))
    lines, ok = [], []
    for conf in _confinements(points):
        fit = claims.power_law(*_curve(points, conf, "eta_over_mass_ratio"), ETA_FROM, math.inf)
        if fit:
            lines.append(f"{figures.LABELS[conf]}: η/(m<sub>p</sub>/M) = ({pm(fit.prefactor, fit.prefactor_err)}) "
                         f"(A<sub>γ</sub>/g)<sup>{pm(fit.exponent, fit.exponent_err)}</sup> over {fit.lo:.2f}-{fit.hi:.2f}")
            ok.append(abs(fit.z(-1.0)) <= 3 and abs(fit.prefactor - 2.0) <= 3 * fit.prefactor_err)
    out.append(Verdict("η = 2 (m<sub>p</sub>/M)(A<sub>γ</sub>/g)<sup>−1</sup> for A<sub>γ</sub>/g ≳ 3, all confinements",
                       "abstract, sec. 5.1, conclusions", "; ".join(lines) or "too few points",
                       "not tested" if not ok else "agrees" if all(ok) else "partly" if any(ok) else "disagrees"))
    out.append(_confinement_test(points, "160 Hz", "abstract, sec. 5.1, conclusions"))
    return out


def _confinement_test(points: pd.DataFrame, where: str, source: str) -> Verdict:
    lines, differ, tested = [], [], 0
    for column, name in (("m_over_mp", "m"), ("eta_over_mass_ratio", "η")):
        curves = {c: (points[points["confinement"] == c]["target_accel_g"].to_numpy(), *_curve(points, c, column)[1:])
                  for c in _confinements(points)}
        for test in claims.same_curve(curves):
            tested += 1
            if test.differ:
                differ.append(f"{name}: {figures.LABELS[test.first]} vs {figures.LABELS[test.second]} "
                              f"(χ² = {test.chi2:.1f} for {test.points} points, p = {test.p_value:.1g}; largest "
                              f"{test.largest_z:+.1f}σ at A<sub>γ</sub>/g = {test.largest_at:g}; largest difference "
                              f"{test.largest_diff:.3f} at {test.largest_diff_at:g})")
    if not tested:
        return Verdict(f"lateral confinement changes neither m nor η ({where})", source,
                       "fewer than two confinements at common accelerations", "not tested")
    finding = (f"{tested} pairwise χ² tests at common accelerations (1 % level); "
               + (f"{len(differ)} differ: " + "; ".join(differ) if differ else "none differs"))
    return Verdict(f"lateral confinement changes neither m nor η ({where})", source, finding,
                   "agrees" if not differ else "partly" if len(differ) < tested else "disagrees")


def _crossover(points: pd.DataFrame) -> Verdict:
    claim = ("in 1D at 160 Hz the impulse moves from quarters (1)+(2) to (3)+(4) at A<sub>γ</sub>/g ≈ 6.5, "
             "where m changes sign")
    if points.empty:
        return Verdict(claim, "sec. 5.2, Fig. 3", "no strict 1D run at 160 Hz", "not tested")
    a = points["measured_accel_g"]
    cross = claims.crossing(a, points["impulse_fraction_12"], points["impulse_fraction_12_err"], level=0.5)
    zero = claims.crossing(a, points["m_over_mp"], points["m_over_mp_err"])
    parts = [f"impulse crossover at {pm(cross.at, cross.err)}" if cross.state == "crossing"
             else f"the fraction in (1)+(2) stays {cross.state} 1/2 over {cross.lo:.2f}-{cross.hi:.2f}",
             f"m = 0 at {pm(zero.at, zero.err)}" if zero.state == "crossing"
             else f"m stays {'positive' if zero.state == 'above' else 'negative'} over {zero.lo:.2f}-{zero.hi:.2f}"]
    verdict = "disagrees"
    if cross.state == "crossing" and zero.state == "crossing":
        together = abs(cross.at - zero.at) <= 3 * math.hypot(cross.err, zero.err) + ABOUT
        near = abs(cross.at - 6.5) <= ABOUT + 3 * cross.err
        parts.append(f"they differ by {cross.at - zero.at:+.2f}")
        verdict = "agrees" if together and near else "partly" if together or near else "disagrees"
    elif cross.state == "crossing":
        verdict = "partly" if abs(cross.at - 6.5) <= ABOUT + 3 * cross.err else "disagrees"
    return Verdict(claim, "sec. 5.2, Fig. 3", "; ".join(parts), verdict)


def _low_frequency(points: pd.DataFrame) -> list[Verdict]:
    out, lines, found = [], [], {}
    for conf in _confinements(points):
        found[conf] = claims.jumps(*_curve(points, conf, "m_over_mp"), JUMP_MIN)
        lines.append(f"{figures.LABELS[conf]}: " + (", ".join(f"{j.at:.2f} ± {j.err:.2f} (+{j.size:.2f})"
                                                              for j in found[conf]) or "none"))
    zeros = ibbm.loss_factor_zeros(3)

    def matched(reference) -> bool:
        """Every confinement has a jump within ABOUT/2 (plus its own width) of every reference value."""
        return bool(found) and all(any(abs(j.at - r) <= ABOUT / 2 + j.err for j in js)
                                   for js in found.values() for r in reference)

    text_ok, eq12_ok = matched(PAPER_JUMPS), matched(zeros)
    out.append(Verdict(
        "at 8 Hz m/m<sub>p</sub> jumps up sharply at A<sub>γ</sub>/g ≈ 4.0, 6.0 and 10.0 (text; Eq. 12's zeros are "
        + ", ".join(f"{z:.2f}" for z in zeros) + ")", "sec. 6.1, Fig. 4",
        "jumps found: " + "; ".join(lines) + f". The text's 4, 6, 10 found in every confinement: "
        f"{'yes' if text_ok else 'no'}; Eq. 12's zeros found in every confinement: {'yes' if eq12_ok else 'no'}",
        "agrees" if text_ok else "partly" if eq12_ok else "disagrees"))
    lines, any_negative = [], False
    for conf in _confinements(points):
        neg = claims.negative(*_curve(points, conf, "m_over_mp"))
        any_negative |= bool(neg.accel_g)
        lines.append(f"{figures.LABELS[conf]}: lowest m/m<sub>p</sub> {pm(neg.most_negative, neg.most_negative_err, 3)} "
                     f"at {neg.most_negative_at:.2f}; {len(neg.accel_g)} of {neg.points} points below zero by > 2σ"
                     + (" (" + ", ".join(f"{v:.2f}" for v in neg.accel_g) + ")" if neg.accel_g else ""))
    out.append(Verdict("no negative apparent mass at 8 Hz", "sec. 6.1", "; ".join(lines),
                       "disagrees" if any_negative else "agrees"))
    lines, over = [], 0
    for conf in _confinements(points):
        for column, bound, name in (("m_over_mp", lambda a: 1 / a, "m/m<sub>p</sub> ≤ (A/g)<sup>−1</sup>"),
                                    ("eta_over_mass_ratio", lambda a: 2 / a, "η/(m<sub>p</sub>/M) ≤ 2(A/g)<sup>−1</sup>")):
            b = claims.upper_bound(*_curve(points, conf, column), bound)
            over += b.above
            lines.append(f"{figures.LABELS[conf]} {name}: {b.above} of {b.points} above by > 2σ "
                         f"(worst {b.worst_z:+.1f}σ at {b.worst_at:.2f})")
    out.append(Verdict("at 8 Hz (A<sub>γ</sub>/g)<sup>−1</sup> is an upper bound of m/m<sub>p</sub> and of "
                       "η/(2 m<sub>p</sub>/M)", "sec. 6.1, conclusions", "; ".join(lines),
                       "agrees" if over == 0 else "partly"))
    out.append(_confinement_test(points, "8 Hz", "sec. 6.1, conclusions"))
    return out


def _periodic(study: Study) -> Verdict:
    claim = ("quasi-1D at 8 Hz: the spheres land periodically at A<sub>γ</sub>/g = 4.61, 7.56, 10.78 and "
             "non-periodically at 6.99 and 9.66")
    runs = study.baseline().where(frequency_hz=8.0, confinement="q1d").runs
    if runs.empty:
        return Verdict(claim, "sec. 6.1, Fig. 5", "no quasi-1D run at 8 Hz", "not tested")
    lines, right, total = [], 0, 0
    for target, expect in zip(figures.FIG5_ACCELS, (True, True, True, False, False)):
        near = runs[(runs["target_accel_g"] - target).abs() < 0.005]
        if near.empty:
            lines.append(f"{target}: no run")
            continue
        verdicts_here = []
        for _, run in near.iterrows():
            check = figures.landing_periodicity(figures._load_run(run["run_dir"])[0])
            verdicts_here.append(check)
            total += 1
            right += check.periodic == expect
        lines.append(f"{target} ({'periodic' if expect else 'non-periodic'} in the paper): "
                     + ", ".join(f"{run.engine} seed {int(run.seed)} "
                                 + (f"period {c.periods} T" if c.periodic else "not periodic") + f" ({c.mismatch:.2g})"
                                 for c, (_, run) in zip(verdicts_here, near.iterrows())))
    finding = ("mismatch = rms of h(t) − h(t − nT) over the spread of h, h the lowest sphere's height above the "
               f"floor over the last {figures.LANDING_PERIODS} periods, best n ≤ 4; periodic below {claims.PERIODIC_MISMATCH}. "
               + "; ".join(lines))
    verdict = "not tested" if not total else "agrees" if right == total else "partly" if right else "disagrees"
    return Verdict(claim, "sec. 6.1, Fig. 5", finding, verdict)


def sensitivity_table(study: Study) -> pd.DataFrame:
    """The zero of m for the paper's model and each variant, strict 1D at 160 Hz."""
    points = study.where(frequency_hz=160.0, confinement="1d", engine="native").points()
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
        rows.append({"variant": label or "paper's model", "knob": figures.knob(label), "points": len(group),
                     "seeds": int(group["seeds"].min()), "m_p/M": float(group["mass_ratio"].mean()),
                     "zero of m (A_γ/g)": zero, "points < 0 by > 2σ": len(neg.accel_g),
                     "at": cross.at if proper else math.nan, "err": cross.err if proper else math.nan,
                     "lowest m/m_p": pm(float(group['m_over_mp'].min()),
                                        float(group.loc[group['m_over_mp'].idxmin(), 'm_over_mp_err']), 3)})
    return pd.DataFrame(rows)


def _coupling(study: Study) -> Verdict:
    claim = ("negative m comes from the coupling of the box to the primary system; a kinematic drive "
             "(Masmoudi et al.) hides it")
    table = sensitivity_table(study)
    if table.empty or "paper" not in set(table["knob"]) or "kinematic" not in set(table["knob"]):
        return Verdict(claim, "sec. 5.2", "needs strict 1D runs at 160 Hz with the coupled and the kinematic drive",
                       "not tested")
    paper = table[table["knob"] == "paper"].iloc[0]
    kin = table[table["knob"] == "kinematic"].iloc[0]
    shifts = []
    for _, row in table.iterrows():
        if row["knob"] != "paper" and math.isfinite(row["at"]) and math.isfinite(paper["at"]):
            shifts.append(f"{row['variant']}: {row['at'] - paper['at']:+.2f}")
    finding = (f"zero of m, coupled: {paper['zero of m (A_γ/g)']}; kinematic: {kin['zero of m (A_γ/g)']}. "
               "Shift of the zero by each model choice: " + ("; ".join(shifts) or "none found"))
    base = study.where(frequency_hz=160.0, confinement="1d", engine="native").points()
    base = base[base["variant"] == ""]
    coupled_negative = claims.negative(base["measured_accel_g"], base["m_over_mp"], base["m_over_mp_err"])
    finding += (f". Below zero by more than 2σ under the coupled drive: {len(coupled_negative.accel_g)} of "
                f"{coupled_negative.points} points (lowest m/m<sub>p</sub> "
                f"{pm(coupled_negative.most_negative, coupled_negative.most_negative_err, 3)})")
    coupled_zero, kinematic_zero = math.isfinite(paper["at"]), math.isfinite(kin["at"])
    if not coupled_zero or not coupled_negative.accel_g:
        # with no m < 0 under the coupled drive there is nothing for the kinematic drive to hide
        verdict = "inconclusive"
    elif not kinematic_zero:
        verdict = "agrees"
    elif abs(kin["at"] - paper["at"]) <= 3 * math.hypot(kin["err"], paper["err"]):
        verdict = "disagrees"
    else:
        verdict = "partly"
    return Verdict(claim, "sec. 5.2", finding, verdict)


def _engines(study: Study) -> Verdict:
    claim = "(ours) the native engine stands in for LIGGGHTS in these tables"
    points = study.baseline().points()
    lines, bad, tested = [], 0, 0
    for (conf, freq), group in points.groupby(["confinement", "frequency_hz"]):
        both = group.pivot_table(index="target_accel_g", columns="engine",
                                 values=["m_over_mp", "m_over_mp_err", "eta_over_mass_ratio", "eta_over_mass_ratio_err"])
        if "liggghts" not in set(group["engine"]) or "native" not in set(group["engine"]):
            continue
        for accel, row in both.iterrows():
            if not all(math.isfinite(row.get(("m_over_mp", e), math.nan)) for e in ("native", "liggghts")):
                continue
            for column, name in (("m_over_mp", "m/m<sub>p</sub>"), ("eta_over_mass_ratio", "η/(m<sub>p</sub>/M)")):
                diff = row[(column, "native")] - row[(column, "liggghts")]
                err = math.hypot(row[(f"{column}_err", "native")], row[(f"{column}_err", "liggghts")])
                tested += 1
                bad += abs(diff) > 3 * err
                lines.append(f"{figures.LABELS[conf]} {freq:g} Hz {accel:g} g {name}: native − LIGGGHTS = "
                             f"{pm(diff, err, 3)}{' <b>(> 3σ)</b>' if abs(diff) > 3 * err else ''}")
    if not tested:
        return Verdict(claim, "docs/crossval.md", "no state point was run with both engines", "not tested")
    return Verdict(claim, "docs/crossval.md", "; ".join(lines),
                   "agrees" if not bad else "partly" if bad < tested else "disagrees")


# -- the page ------------------------------------------------------------------------------------------
