"""The claims read across the model's variants, strict 1D at 160 Hz: the zero of m under the paper's
model and each variant (:func:`sensitivity_table`), the paper's claim that negative m comes from the
coupling to the primary (sec. 5.2), and the laws Masmoudi et al. report under a kinematic drive."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from pdsim.analysis import ibbm
from pdsim.studies.paper import claims
from pdsim.studies.paper.scope import covers, scope
from pdsim.studies.paper.study import Study, knob
from pdsim.studies.paper.tolerances import K_ABOUT, Z95
from pdsim.studies.paper.verdict import Verdict
from pdsim.studies.paper.wording import effect, pm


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


def coupling(study: Study) -> Verdict:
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


def masmoudi(study: Study) -> list[Verdict]:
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
