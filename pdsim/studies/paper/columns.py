"""How negative can a column's apparent mass get? The map of m/m_p over column length and acceleration
at 160 Hz (``campaigns/negative_mass_columns.toml``), its minimum located, and the minimum and the
search's best designs run again with new seeds (``campaigns/negative_mass_confirm.toml``, ``negative_mass_confirm_search.toml``; the search is
``campaigns/designs/negative_mass_search.toml``, pdsim's optimiser over the model's factors and the
operating point).

The factorial (:mod:`.negative_mass`) tried only the paper's column lengths (5, 15, 100 spheres). The
map runs ten lengths from 10 to 200 spheres at seven accelerations from 6 to 20 g, for the factorial's
most negative reading of the model (damping factor 1, coupled drive, Hertz's k_n), in strict 1D and in
the quasi-1D tube. The lowest cell of a map is biased low (it is the lowest of many noisy cells), so
its value is not the answer: the confirmation campaign runs it again with seeds the map did not use,
and that is the number quoted; the map's own minimum locates it (the cells within two combined errors
of it say how sharply).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from pdsim.studies.paper import negative_mass
from pdsim.studies.paper.study import Study

COLUMNS = "negative_mass_columns"
CONFIRM = ("negative_mass_confirm", "negative_mass_confirm_search")
"""The map's minima, and the search's best designs, run again with new seeds."""
SHOWN = 4
"""Cells of the confirmation named in the verdict's numbers, lowest first."""
PAPER_DEPTH = (-0.4, -0.2)
"""The paper's strict-1D m/m_p at 8-12 g (Fig. 2(c))."""


def table(study: Study, source: str = COLUMNS) -> pd.DataFrame:
    """One row per cell of ``source`` (:func:`.negative_mass.cells`: seeds pooled by the ensemble rule)."""
    return negative_mass.cells(study, source)


@dataclass(frozen=True)
class Minimum:
    """The lowest cell of one confinement's map, and the cells the map cannot tell from it."""

    confinement: str
    particles: int
    accel_g: float
    m_over_mp: float
    m_over_mp_err: float
    near: pd.DataFrame
    """The cells within two combined errors of the lowest."""

    @property
    def lengths(self) -> tuple[int, int]:
        return int(self.near["particles"].min()), int(self.near["particles"].max())

    @property
    def accelerations(self) -> tuple[float, float]:
        return float(self.near["target_accel_g"].min()), float(self.near["target_accel_g"].max())


def minima(cells: pd.DataFrame) -> list[Minimum]:
    """Per confinement, the map's lowest cell and those within two combined errors of it."""
    out = []
    for confinement, group in cells.dropna(subset=["m_over_mp"]).groupby("confinement", sort=True):
        low = group.loc[group["m_over_mp"].idxmin()]
        gap = group["m_over_mp"] - low["m_over_mp"]
        near = group[gap <= 2.0 * np.hypot(group["m_over_mp_err"], low["m_over_mp_err"])]
        out.append(Minimum(str(confinement), int(low["particles"]), float(low["target_accel_g"]),
                           float(low["m_over_mp"]), float(low["m_over_mp_err"]), near))
    return out


def lines(study: Study) -> list[str]:
    """What the map and its confirmation say, for the negative-mass verdict; [] if the map was not run."""
    cells = table(study)
    if cells.empty:
        return []
    out = []
    lengths = sorted(cells["particles"].unique())
    accels = sorted(cells["target_accel_g"].unique())
    found = minima(cells)
    out.append(f"over column length ({len(lengths)} lengths, {min(lengths)}-{max(lengths)} spheres) × acceleration "
               f"({min(accels):g}-{max(accels):g} g) at 160 Hz, damping ×1, coupled, Hertz k_n: " + "; ".join(
                   f"{m.confinement} lowest {negative_mass.pm3(m.m_over_mp, m.m_over_mp_err)} at {m.particles} "
                   f"spheres, {m.accel_g:g} g (within two errors of it: {m.lengths[0]}-{m.lengths[1]} spheres, "
                   f"{m.accelerations[0]:g}-{m.accelerations[1]:g} g)" for m in found))
    again = confirmed(study)
    if not again.empty:
        shown = again.head(SHOWN)
        out.append(f"the map's minima and the search's best designs run again with new seeds ({len(again)} cells; the "
                   f"{len(shown)} lowest): " + "; ".join(
                       f"{r['label']}: {negative_mass.pm3(r['m_over_mp'], r['m_over_mp_err'])} "
                       f"({int(r['seeds_pooled'])} seeds)" for _, r in shown.iterrows()))
    return out


def confirmed(study: Study) -> pd.DataFrame:
    """The confirmation campaigns' cells with a label each, lowest first."""
    found = []
    for name in CONFIRM:
        cells = negative_mass.cells(study, name)
        if not cells.empty:  # each confirmation runs at one frequency (the cells do not hold it)
            frequencies = study.of_campaign(name)["frequency_hz"].unique()
            found.append(cells.assign(frequency_hz=float(frequencies[0]) if len(frequencies) == 1 else math.nan))
    if not found:
        return pd.DataFrame()
    cells = pd.concat(found, ignore_index=True)
    cells = cells.assign(label=[f"{r['confinement']}, {r['particles']} spheres, damping ×{r['damping']:.3g}, "
                                f"{r['drive']}, k_n {r['stiffness']}, {r['target_accel_g']:.3g} g, "
                                f"{r['frequency_hz']:.4g} Hz" for _, r in cells.iterrows()])
    return cells.sort_values("m_over_mp").reset_index(drop=True)


def lowest(study: Study) -> tuple[float, float, str] | None:
    """The most negative m/m_p any of the column studies measured without selection: the confirmation's
    lowest cell (its seeds are new); None if it was not run."""
    again = confirmed(study)
    if again.empty:
        return None
    top = again.iloc[0]
    return float(top["m_over_mp"]), float(top["m_over_mp_err"]), str(top["label"])


def figure(cells: pd.DataFrame, out_dir, name: str = "negative_mass_columns", formats: tuple[str, ...] | None = None):
    """m/m_p against column length, a line per acceleration, a panel per confinement; the paper's
    strict-1D depth shaded, each map's minimum ringed."""
    from pdsim.studies.paper.drawing import plt, save

    confinements = sorted(cells["confinement"].unique())
    fig, axes = plt.subplots(1, len(confinements), figsize=(4.2 * len(confinements), 3.6), sharey=True,
                             squeeze=False)
    colours = plt.get_cmap("viridis")
    accels = sorted(cells["target_accel_g"].unique())
    lows = {m.confinement: m for m in minima(cells)}
    for ax, confinement in zip(axes.flat, confinements):
        mine = cells[cells["confinement"] == confinement]
        for k, accel in enumerate(accels):
            line = mine[np.isclose(mine["target_accel_g"], accel)].sort_values("particles")
            ax.errorbar(line["particles"], line["m_over_mp"], yerr=line["m_over_mp_err"], marker="o", ms=3,
                        lw=1, capsize=2, color=colours(k / max(1, len(accels) - 1)), label=f"{accel:g} g")
        ax.axhspan(*PAPER_DEPTH, color="0.85", zorder=0, label="paper, 1D, 8-12 g")
        ax.axhline(0.0, color="0.3", lw=0.8)
        low = lows.get(confinement)
        if low is not None:
            ax.plot([low.particles], [low.m_over_mp], "o", ms=11, mfc="none", mec="crimson", mew=1.5)
        ax.set_xscale("log")
        ticks = sorted(mine["particles"].unique())
        ax.set_xticks(ticks, [str(int(n)) for n in ticks], fontsize=7)
        ax.minorticks_off()
        ax.set_xlabel("spheres in the column")
        ax.set_title(f"{confinement}, 160 Hz, damping ×1, coupled", fontsize=9, loc="left")
    axes.flat[0].set_ylabel("$m/m_p$")
    axes.flat[-1].legend(fontsize=6, ncol=2, loc="lower right")
    bottom = min(PAPER_DEPTH[0] - 0.02, float(np.nanmin(cells["m_over_mp"])) - 0.05)
    axes.flat[0].set_ylim(bottom, max(0.1, float(np.nanmax(cells["m_over_mp"])) + 0.03))
    fig.tight_layout()
    return save(fig, out_dir, name, tight=False, formats=formats)


def summary(found: list[Minimum], again: tuple[float, float, str] | None) -> str:
    """One sentence: how low the columns go, against the paper's depth."""
    if not found:
        return ""
    deepest = min(found, key=lambda m: m.m_over_mp)
    text = (f"Over column length the lowest cell of the map is {negative_mass.pm3(deepest.m_over_mp, deepest.m_over_mp_err)} "
            f"({deepest.confinement}, {deepest.particles} spheres, {deepest.accel_g:g} g)")
    if again is not None:
        value, err, label = again
        reaches = value + 2.0 * err <= PAPER_DEPTH[1]
        text += (f"; run again with new seeds, the lowest of the map's minima and the search's best designs is "
                 f"{negative_mass.pm3(value, err)} ({label}), "
                 + ("as deep as the paper's." if reaches else f"{abs(PAPER_DEPTH[1]) / max(abs(value), 1e-9):.1f}× "
                    "shallower than the paper's −0.2 to −0.4." if value < 0 else "not negative."))
    else:
        text += "."
    return text if math.isfinite(deepest.m_over_mp) else ""


NEEDS = ("the map over column length (10-200 spheres) × acceleration (6-20 g) in strict 1D and the tube, seeds "
         "pooled, and its minimum and the search's best designs run again with new seeds")


def section(study: Study):
    """The factorial's section of the report (:func:`.negative_mass.section`) with the map over column
    length and its confirmation added to its verdict; None when the factorial was not run."""
    own = negative_mass.section(study)
    if own is None:
        return None
    cells = table(study)
    if cells.empty:
        return own
    v = own.verdict
    verdict = dataclasses.replace(v, needs=f"{v.needs}; {NEEDS}",
                                  summary=f"{v.summary} {summary(minima(cells), lowest(study))}",
                                  finding=v.finding.rstrip(".") + "; " + "; ".join(lines(study)) + ".")
    return dataclasses.replace(own, verdict=verdict, columns=cells)
