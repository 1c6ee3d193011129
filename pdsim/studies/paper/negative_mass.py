"""Where the paper's negative apparent mass could come from: the factorial study of the model choices
the paper leaves open or states ambiguously (``campaigns/negative_mass_factorial.toml``), and the check
of its most negative corner in both engines and in the wider boxes (``negative_mass_corner.toml``).

The paper's headline is m < 0 above A_gamma/g ~ 6 at 160 Hz, most negative in strict 1D (sec. 5.1,
Fig. 2). Its model as stated does not give that here (:mod:`.verdicts`). The factorial varies five
choices together: column length, damping factor, strict 1D or the quasi-1D tube, coupled or kinematic
drive, and the two readings of the paper's k_n (R as the sphere radius, Hertz's and pdsim's, or as
the effective radius, which divides k_n by sqrt 2). Per acceleration it fits main effects and two-factor
interactions (:mod:`pdsim.analysis.factorial`); per cell it finds where m falls through zero
(:func:`.claims.crossing`). The runs of these campaigns are kept out of the paper's own figures and
claims (:data:`.study.OWN_SECTION`): their cells of the paper's model were run at other accelerations
and lengths on purpose.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from pdsim.analysis import ensemble, factorial
from pdsim.model.material import Material
from pdsim.studies.paper import claims
from pdsim.studies.paper.study import Study
from pdsim.studies.paper.verdict import Verdict
from pdsim.studies.paper.wording import p_text, pm

FACTORIAL = "negative_mass_factorial"
CORNER = "negative_mass_corner"
"""The most negative cell again, in both engines."""
CORNER_WIDE = "negative_mass_corner_wide"
"""Its choices in quasi-2D and 3D (their own 250 spheres)."""

E_TABLE = Material().youngs_modulus_pa
STIFFNESS = {"Hertz": E_TABLE, "literal": E_TABLE / math.sqrt(2.0)}
"""The two readings of k_n = (2E/3) sqrt(R/2)/(1 - nu^2) (sec. 3) as the Young's modulus that gives
them: k_n is proportional to E, and E enters nothing else."""

FACTORS = (
    factorial.Factor("confinement", ("1d", "q1d"), "1d"),
    factorial.Factor("particles", (5, 15, 100), 15),
    factorial.Factor("damping", (1.0, 3.0, 10.0), 10.0),
    factorial.Factor("drive", ("coupled", "kinematic"), "coupled"),
    factorial.Factor("stiffness", ("Hertz", "literal"), "Hertz"),
)
"""The design; each reference level is the paper's choice for its quasi-1D column (sec. 4)."""
LABELS = {"confinement": "motion", "particles": "spheres", "damping": "damping factor", "drive": "drive",
          "stiffness": "k_n reading"}

ONSET = 6.0
"""The paper's 'm < 0 above A_gamma/g ~ 6'."""
ONSET_TOLERANCE = 1.0
"""As :data:`.tolerances.ABOUT`: a crossing within this (plus two errors) of 6 g is 'from about 6 g'."""


def stiffness_of(youngs_modulus_pa: float) -> str:
    for name, value in STIFFNESS.items():
        if math.isclose(youngs_modulus_pa, value, rel_tol=1e-6):
            return name
    return f"E {youngs_modulus_pa:g}"


def _runs(study: Study, source: str) -> list[dict]:
    frame = study.of_campaign(source)
    records = frame.to_dict("records")
    for record in records:
        config = study.store.config(record["key"])
        record["stiffness"] = stiffness_of(config.material.youngs_modulus_pa)
        record["particles"] = config.n_particles
    return records


CELL = ("engine", "confinement", "particles", "damping", "drive", "stiffness", "target_accel_g")


def cells(study: Study, source: str = FACTORIAL) -> pd.DataFrame:
    """One row per cell and acceleration: the seeds pooled by the ensemble rule
    (:func:`pdsim.analysis.ensemble.pool`: steady seeds, the seed spread widened by Student's t)."""
    groups: dict[tuple, list[dict]] = {}
    for record in _runs(study, source):
        groups.setdefault(tuple(record[name] for name in CELL), []).append(record)
    rows = []
    for key in sorted(groups, key=lambda k: tuple(map(str, k))):
        records = groups[key]
        used = ensemble.pooled_runs(records)
        pooled = ensemble.pool(records)
        row = dict(zip(CELL, key))
        row.update(seeds=len(records), seeds_pooled=len(used))
        for name in ("m_over_mp", "eta_over_mass_ratio"):
            p = pooled.get(name)
            row[name] = p.mean if p else math.nan
            row[f"{name}_err"] = p.error if p else math.nan
        row["measured_accel_g"] = float(np.mean([r["measured_accel_g"] for r in used])) if used else math.nan
        rows.append(row)
    return pd.DataFrame(rows, columns=[*CELL, "seeds", "seeds_pooled", "m_over_mp", "m_over_mp_err",
                                       "eta_over_mass_ratio", "eta_over_mass_ratio_err", "measured_accel_g"])


@dataclass(frozen=True)
class Onset:
    """Where one cell's m falls through zero (:func:`.claims.crossing`) and how low it goes."""

    cell: dict
    crossing: claims.Crossing
    lowest: float
    lowest_err: float
    lowest_at: float

    @property
    def from_about_six(self) -> bool:
        c = self.crossing
        return (c.state == "crossing" and c.stays_below
                and abs(c.at - ONSET) <= ONSET_TOLERANCE + 2.0 * c.err)

    def label(self) -> str:
        return cell_label(self.cell)


def cell_label(cell: dict) -> str:
    return (f"{cell['confinement']}, {cell['particles']} spheres, damping ×{cell['damping']:g}, {cell['drive']}, "
            f"k_n {cell['stiffness']}")


def onsets(table: pd.DataFrame) -> list[Onset]:
    out = []
    names = [f.name for f in FACTORS]
    for key, group in table.groupby(names, sort=True):
        group = group.sort_values("target_accel_g")
        c = claims.crossing(group["measured_accel_g"], group["m_over_mp"], group["m_over_mp_err"])
        i = int(np.nanargmin(group["m_over_mp"].to_numpy()))
        low = group.iloc[i]
        out.append(Onset(dict(zip(names, key)), c, float(low["m_over_mp"]), float(low["m_over_mp_err"]),
                         float(low["target_accel_g"])))
    return out


def fits(table: pd.DataFrame) -> dict[float, factorial.Fit]:
    """Acceleration -> the fit of m/m_p over the full design (only accelerations whose design is complete)."""
    out = {}
    for accel, group in table.groupby("target_accel_g"):
        records = [r for r in group.to_dict("records") if math.isfinite(r["m_over_mp_err"]) and r["m_over_mp_err"] > 0]
        try:
            out[float(accel)] = factorial.fit(FACTORS, records, "m_over_mp", "m_over_mp_err")
        except ValueError:
            continue
    return out


def effects_table(found: dict[float, factorial.Fit]) -> pd.DataFrame:
    """Main effects (rows) at each acceleration (columns): 'value ± error' against the paper's choice."""
    rows: dict[str, dict] = {}
    for accel, fit in sorted(found.items()):
        for e in fit.main_effects():
            label = f"{LABELS[e.factors[0]]}: {FACTORS_BY_NAME[e.factors[0]].reference} → {e.levels[0]}"
            rows.setdefault(label, {})[f"{accel:g} g"] = f"{e.value:+.3f} ± {e.error:.3f}"
        rows.setdefault("χ²/dof of the fit", {})[f"{accel:g} g"] = f"{fit.chi2 / fit.dof:.2f}"
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame.index.name = "main effect on m/m_p"
    return frame.reset_index()


def interactions_table(found: dict[float, factorial.Fit], top: int = 6) -> pd.DataFrame:
    """The pairs of factors that interact most (smallest p at the highest acceleration), at each acceleration."""
    if not found:
        return pd.DataFrame()
    last = max(found)
    order = sorted(found[last].pair_tests(), key=lambda t: t.p)[:top]
    rows = []
    for test in order:
        row = {"pair": f"{LABELS[test.factors[0]]} × {LABELS[test.factors[1]]}"}
        for accel, fit in sorted(found.items()):
            t = {x.factors: x for x in fit.pair_tests()}[test.factors]
            e = t.largest
            row[f"{accel:g} g"] = (f"{e.value:+.3f} ± {e.error:.3f} ({_level_text(e)}), "
                                   + p_text(t.p))
        rows.append(row)
    return pd.DataFrame(rows)


def _level_text(e: factorial.Effect) -> str:
    return ", ".join(f"{LABELS[f]} {level}" for f, level in zip(e.factors, e.levels))


FACTORS_BY_NAME = {f.name: f for f in FACTORS}


@dataclass(frozen=True)
class Answer:
    """What the factorial says about the paper's headline."""

    cells: int
    negative_from_six: list
    """Onsets of the cells where m < 0 from about 6 g and stays negative."""
    most_negative: Onset | None
    reference: Onset | None
    """The paper's own quasi-1D choices in strict 1D (15 spheres, damping x10, coupled, Hertz)."""


def answer(table: pd.DataFrame) -> Answer:
    found = onsets(table)
    paper = {f.name: f.reference for f in FACTORS}
    reference = next((o for o in found if o.cell == paper), None)
    negative = [o for o in found if o.from_about_six]
    most = min(found, key=lambda o: o.lowest) if found else None
    return Answer(len(found), negative, most, reference)


def heatmap(table: pd.DataFrame, out_dir, name: str = "negative_mass", formats: tuple[str, ...] | None = None):
    """m/m_p of every cell, one panel per acceleration: rows spheres x damping, columns motion x drive x
    k_n reading; a cell whose m/m_p is within two errors of zero is written in grey."""
    from pdsim.studies.paper.drawing import plt, save  # first: matplotlib without a display

    from matplotlib.colors import TwoSlopeNorm

    accels = sorted(table["target_accel_g"].unique())
    row_keys = list(itertools.product(FACTORS_BY_NAME["particles"].levels, FACTORS_BY_NAME["damping"].levels))
    col_keys = list(itertools.product(FACTORS_BY_NAME["confinement"].levels, FACTORS_BY_NAME["drive"].levels,
                                      FACTORS_BY_NAME["stiffness"].levels))
    values = table["m_over_mp"].to_numpy(float)
    span = max(0.05, float(np.nanmax(np.abs(values)))) if values.size else 1.0
    norm = TwoSlopeNorm(vcenter=0.0, vmin=-span, vmax=span)
    cols = 2
    rows_n = math.ceil(len(accels) / cols)
    fig, axes = plt.subplots(rows_n, cols, figsize=(7.5, 3.4 * rows_n), squeeze=False)
    fig.subplots_adjust(left=0.1, right=0.86, top=0.9, bottom=0.08, wspace=0.42, hspace=0.5)
    index = table.set_index([f.name for f in FACTORS] + ["target_accel_g"])
    image = None
    for ax, accel in zip(axes.flat, accels):
        grid = np.full((len(row_keys), len(col_keys)), np.nan)
        err = np.full_like(grid, np.nan)
        for i, (n, d) in enumerate(row_keys):
            for j, (conf, drv, k) in enumerate(col_keys):
                key = (conf, n, d, drv, k, accel)
                if key in index.index:
                    grid[i, j] = index.loc[key, "m_over_mp"]
                    err[i, j] = index.loc[key, "m_over_mp_err"]
        image = ax.imshow(grid, cmap="RdBu", norm=norm, aspect="auto")
        for i in range(len(row_keys)):
            for j in range(len(col_keys)):
                if np.isfinite(grid[i, j]):
                    clear = abs(grid[i, j]) > 2.0 * err[i, j]
                    ax.text(j, i, f"{grid[i, j]:+.2f}", ha="center", va="center", fontsize=4.8,
                            fontweight="bold" if clear else "normal",
                            color=("white" if abs(grid[i, j]) > 0.6 * span else "black") if clear else "0.45")
        ax.set_title(f"$A_\\gamma/g$ = {accel:g}", fontsize=8, loc="left")
        ax.set_yticks(range(len(row_keys)), [f"{n} sph, ×{d:g}" for n, d in row_keys], fontsize=5.5)
        ax.set_xticks(range(len(col_keys)), [f"{c}\n{'coup' if dr == 'coupled' else 'kin'}\n{k[:4]}"
                                             for c, dr, k in col_keys], fontsize=5)
    for ax in list(axes.flat)[len(accels):]:
        ax.axis("off")
    if image is not None:
        bar = fig.add_axes([0.89, 0.25, 0.018, 0.5])
        fig.colorbar(image, cax=bar, label="$m/m_p$ (red: negative)")
    fig.suptitle("m/m_p over the model choices at 160 Hz (grey: within 2 errors of zero; columns: motion, "
                 "drive, k_n reading)", fontsize=8)
    return save(fig, out_dir, name, tight=False, formats=formats)


CLAIM = ("m < 0 from A_γ/g ≈ 6 at 160 Hz, most negative in 1D, less in 2D and 3D — for some reading of the "
         "model choices the paper leaves open (column length, damping factor, strict 1D or tube, drive, k_n)")
SOURCE = "sec. 5.1, Fig. 2(c)"
NEEDS = ("the full factorial of the five choices (72 cells) at A_γ/g = 4-12, seeds pooled; its most negative "
         "corner in both engines and in quasi-2D and 3D")
DEPTH = 0.05
"""A negative mass 'as the paper's' must reach at least this below zero (Fig. 2(c) shows 1D near -0.2 to
-0.4 at 8-12 g); shallower dips are named as such."""


@dataclass(frozen=True)
class Corner:
    """The most negative cell's choices run again in both engines and in the wider boxes."""

    matches: bool
    """The corner campaigns ran a cell as negative as the most negative one, within two errors (else
    they test another cell)."""
    ran: str
    """The cell the corner campaigns ran (:func:`cell_label`)."""
    engines_agree: bool | None
    engine_lines: list
    ordering: list
    """Per acceleration: (A, {confinement: (m, err)}): the column from the factorial, the boxes from
    :data:`CORNER_WIDE`."""


def _choices(cell: dict) -> tuple:
    return (cell["damping"], cell["drive"], cell["stiffness"])


def corner(study: Study, most: Onset, column: pd.DataFrame) -> Corner | None:
    """The corner campaigns read against the most negative cell ``most`` of the factorial (``column``: its
    :func:`cells`). The corner's cell counts as the most negative when its lowest m is within two
    combined errors of ``most``'s (the campaigns were written before the last seeds of the factorial)."""
    engines, wide = cells(study, CORNER), cells(study, CORNER_WIDE)
    if engines.empty and wide.empty:
        return None
    first = (engines if not engines.empty else wide).iloc[0]
    cell = {f.name: first[f.name] for f in FACTORS}
    if not engines.empty:
        cell.update(confinement=first["confinement"], particles=first["particles"])
    else:
        cell.update(confinement=most.cell["confinement"], particles=most.cell["particles"])
    same = [o for o in onsets(column) if o.cell == cell]
    ran_all = pd.concat([engines, wide])
    consistent = all(_choices(r) == _choices(cell) for _, r in ran_all.iterrows())
    matches = bool(consistent and same and (
        same[0].lowest - most.lowest <= 2.0 * math.hypot(same[0].lowest_err, most.lowest_err)))
    label = cell_label(cell)
    lines, agree = [], []
    own = column[np.all([column[k] == v for k, v in cell.items()], axis=0)]
    # the corner's native runs have the keys of the factorial's runs of that cell (the same runs): the
    # factorial's own cell holds them too, with its further seeds, and is read first
    natives = pd.concat([own, engines[engines["engine"] == "native"]]).drop_duplicates("target_accel_g")
    for _, lig in engines[engines["engine"] == "liggghts"].iterrows():
        match = natives[np.isclose(natives["target_accel_g"], lig["target_accel_g"])]
        if match.empty:
            continue
        nat = match.iloc[0]
        diff = nat["m_over_mp"] - lig["m_over_mp"]
        err = math.hypot(nat["m_over_mp_err"], lig["m_over_mp_err"])
        agree.append(abs(diff) <= 3.0 * err)
        lines.append(f"{lig['target_accel_g']:g} g: native {pm3(nat['m_over_mp'], nat['m_over_mp_err'])}, LIGGGHTS "
                     f"{pm3(lig['m_over_mp'], lig['m_over_mp_err'])} ({diff / err:+.1f}σ)")
    ordering = []
    for accel in sorted(set(own["target_accel_g"]) | set(wide["target_accel_g"])):
        by_conf = {r["confinement"]: (r["m_over_mp"], r["m_over_mp_err"])
                   for frame in (own, wide) for _, r in frame[np.isclose(frame["target_accel_g"], accel)].iterrows()}
        ordering.append((float(accel), by_conf))
    return Corner(matches, label, all(agree) if agree else None, lines, ordering)


def pm3(value: float, err: float) -> str:
    return f"{value:.3f} ± {err:.3f}"


def verdict(study: Study, table: pd.DataFrame | None = None, found: dict | None = None):
    """The factorial's answer to the paper's headline, as a :class:`.verdict.Verdict` (``table``, ``found``:
    the study's :func:`cells` and :func:`fits`, if already computed)."""
    table = cells(study) if table is None else table
    found = fits(table) if found is None else found
    if len(found) < 3:
        done = ", ".join(f"{a:g} g" for a in sorted(found)) or "none"
        return Verdict(CLAIM, SOURCE, NEEDS, "The factorial was not run in full.",
                       f"complete designs at: {done} (of 4 wanted)", "not tested")
    a = answer(table)
    deep = [o for o in a.negative_from_six if o.lowest <= -DEPTH]
    most = a.most_negative
    parts = [f"{a.cells} cells; m/m_p crosses zero from about 6 g and stays below in {len(a.negative_from_six)} of "
             f"them" + (": " + "; ".join(f"{o.label()} (zero at {pm(o.crossing.at, o.crossing.err)} g, lowest "
                                          f"{pm(o.lowest, o.lowest_err, 3)} at {o.lowest_at:g} g)"
                                          for o in a.negative_from_six[:6]) if a.negative_from_six else "")]
    if len(a.negative_from_six) > 6:
        parts[-1] += f"; and {len(a.negative_from_six) - 6} more"
    parts.append(f"the most negative cell: {most.label()}, {pm(most.lowest, most.lowest_err, 3)} at "
                 f"{most.lowest_at:g} g")
    if a.reference is not None:
        r = a.reference
        parts.append(f"the paper's own choices (1d, 15 spheres, damping ×10, coupled, Hertz k_n): lowest "
                     f"{pm(r.lowest, r.lowest_err, 3)} at {r.lowest_at:g} g")
    c = corner(study, most, table)
    ordered = None
    if c is None:
        parts.append("the corner was not run again (both engines, quasi-2D and 3D)")
    elif not c.matches:
        parts.append(f"the corner campaigns ran {c.ran}, which is not as negative as the most negative cell")
    else:
        ordered_at = []
        for accel, by_conf in c.ordering:
            low = "1d" if "1d" in by_conf else "q1d"
            if accel < ONSET or low not in by_conf or not {"q2d", "3d"} <= set(by_conf):
                continue
            m1, e1 = by_conf[low]
            if not m1 + 2.0 * e1 < 0:
                continue  # the order of negative values is judged where the column is negative
            # 'as one moves from 1D to 2D and 3D, the negative values of m decrease in absolute value':
            # the column below each wider box by more than two combined errors
            ok = bool(all(m1 < by_conf[k][0] - 2.0 * math.hypot(e1, by_conf[k][1]) for k in ("q2d", "3d")))
            ordered_at.append((accel, ok, by_conf))
        ordered = all(ok for _, ok, _ in ordered_at) if ordered_at else None
        if c.engine_lines:
            parts.append("the corner in both engines ("
                         + ("agree within 3σ" if c.engines_agree else "they differ") + "): " + "; ".join(c.engine_lines))
        parts.append(f"the corner ({c.ran}) with the wider boxes' own 250 spheres, native: " + ("; ".join(
            f"{accel:g} g: " + ", ".join(f"{k} {pm3(*v)}" for k, v in sorted(b.items())) for accel, _, b in ordered_at)
            or "no acceleration ≥ 6 g where the column is negative and quasi-2D and 3D were run"))
    if deep:
        verdict_word = "agrees" if ordered else "partly"
        deepest = min(deep, key=lambda o: o.lowest)
        summary = (f"Yes, in part of model space: {len(deep)} of {a.cells} cells have m < 0 from about 6 g, "
                   f"down to {pm(deepest.lowest, deepest.lowest_err, 2)} ({deepest.label()})"
                   + ("; the 1D column is the most negative there." if ordered else
                      "; but at the most negative corner 1D is not more negative than quasi-2D and 3D." if ordered is False
                      else "; the order of the confinements there was not run."))
    elif a.negative_from_six:
        verdict_word = "disagrees"
        summary = (f"Only shallow: {len(a.negative_from_six)} of {a.cells} cells cross zero near 6 g and stay below, "
                   f"but none reaches {-DEPTH:g}; the most negative cell of the whole design is "
                   f"{pm(most.lowest, most.lowest_err, 3)} ({most.label()} at {most.lowest_at:g} g).")
    else:
        verdict_word = "disagrees"
        summary = (f"No: in none of the {a.cells} cells does m cross zero near 6 g and stay below; the most "
                   f"negative cell is {pm(most.lowest, most.lowest_err, 3)} ({most.label()} at {most.lowest_at:g} g).")
    return Verdict(CLAIM, SOURCE, NEEDS, summary, "; ".join(parts) + ".", verdict_word)


@dataclass(frozen=True)
class Section:
    verdict: object
    effects: pd.DataFrame
    interactions: pd.DataFrame
    cells: pd.DataFrame
    columns: pd.DataFrame | None = None
    """The map over column length (:mod:`.columns`), when it was run."""


def section(study: Study) -> Section | None:
    """What the report shows of the factorial; None when it was not run."""
    table = cells(study)
    if table.empty:
        return None
    found = fits(table)
    return Section(verdict(study, table, found), effects_table(found) if found else pd.DataFrame(),
                   interactions_table(found), table)
