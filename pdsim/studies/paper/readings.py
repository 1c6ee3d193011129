"""Does the reading decide Fig. 4's verdicts? The paper's claims at 8 Hz tested again on the same runs,
read the other ways its sec. 4 leaves open (:mod:`pdsim.analysis.readings`):

- **m** from Eq. (11)'s spring-and-dashpot force (the paper as written, pdsim's default), or from the
  total force the grains exert on the box's walls: its part in phase with the acceleration,
  -Re(P_1/gamma_1), or its magnitude |P_1|/|gamma_1|, which counts the loss as mass;
- **A_gamma** the primary's measured acceleration (Eq. 10's fundamental, the default), or the one the
  base drive aims at (:func:`pdsim.model.drive.target_accel_g`), as a figure labelled by its drive
  would have it.

The readings need a run's time series, which a results bundle does not keep: they are an extract
(:mod:`.extracts`) of the runs whose series were at hand when the bundle was written, so the
comparison is made on those runs only, every reading on the same runs and the same pooling rule. Each
reading's m carries its own correlation-aware error; A_gamma from the drive has none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from pdsim.analysis import readings as read
from pdsim.errors import ReadError
from pdsim.studies.paper import at_8hz
from pdsim.studies.paper.labels import LABELS
from pdsim.studies.paper.study import Study, pooled
from pdsim.studies.paper.wording import pm

FREQUENCY_HZ = 8.0
"""Fig. 4's frequency: the claims read each way are those of :func:`.at_8hz.low_frequency`."""


@dataclass(frozen=True)
class Reading:
    name: str
    label: str
    m: str
    """'own' (the run's own m: Eq. 11), or the prefix of a walls' reading of :func:`.analysis.readings.as_fractions`."""
    drive_accel: bool
    """A_gamma/g the drive's rather than the measured one."""


READINGS = (
    Reading("paper", "Eq. (11), A_γ measured (as written)", "own", False),
    Reading("walls", "m = −Re(P_1/γ_1), A_γ measured", "m_walls", False),
    Reading("walls_magnitude", "m = |P_1|/|γ_1|, A_γ measured", "m_walls_magnitude", False),
    Reading("drive", "Eq. (11), A_γ the drive's", "own", True),
    Reading("walls_magnitude_drive", "m = |P_1|/|γ_1|, A_γ the drive's", "m_walls_magnitude", True),
)
"""The paper's reading first; the others each change one choice, the last both."""

SHORT = ("the jumps of m", "no negative m", "the (A_γ/g)^(−1) bounds", "confinement changes nothing")
"""Short names of :func:`.at_8hz.low_frequency`'s claims, in its order."""

INTRO = ("The paper does not say which force its m is taken from, nor whether the A_γ of its figures is the "
         "primary's measured acceleration or the drive's. pdsim reads Eq. (11) as written: the spring-and-dashpot "
         "force, and A_γ measured. Here Fig. 4's claims are tested again on the same runs with m from the total "
         "force of the grains on the box's walls (P_1, in phase with the acceleration: the grains' apparent mass "
         "itself; or its magnitude, which counts the loss as mass) and with A_γ the drive's.")
"""What the section is, above its table (plain text with the report's marks)."""


def runs(study: Study) -> pd.DataFrame:
    """Fig. 4's runs (the paper's model and campaigns, 8 Hz, native) whose readings can be read, each
    with them as m/m_p (columns of :func:`.analysis.readings.as_fractions`)."""
    sub = study.paper_part().baseline().where(frequency_hz=FREQUENCY_HZ, engine="native").runs
    labels, values = [], []
    for label, key, mp_kg in zip(sub.index, sub["key"], sub["mp_kg"]):
        try:
            found = study.store.extract("readings", key)
        except (ReadError, KeyError):
            continue  # its series were not at hand when the bundle was written
        labels.append(label)
        values.append(read.as_fractions(found, float(mp_kg)))
    return sub.loc[labels].join(pd.DataFrame(values, index=labels))


def read_as(runs: pd.DataFrame, reading: Reading) -> pd.DataFrame:
    """``runs`` with ``m_over_mp`` and ``measured_accel_g`` (and their errors) replaced as ``reading`` says."""
    out = runs.copy()
    if reading.m != "own":
        out["m_over_mp"] = out[f"{reading.m}_over_mp"]
        out["m_over_mp_err"] = out[f"{reading.m}_over_mp_err"]
    if reading.drive_accel:
        out["measured_accel_g"] = out["accel_drive_g"]
        out["measured_accel_g_err"] = 0.0
    return out


@dataclass(frozen=True)
class Section:
    """Fig. 4's claims on the runs that have readings, read each way."""

    verdicts: dict[str, list]
    """reading name -> the verdicts of :func:`.at_8hz.low_frequency` read that way."""
    points: dict[str, pd.DataFrame]
    """reading name -> its state points (seeds pooled by the one rule)."""
    runs: int
    seeds: tuple[int, int]
    """The fewest and most distinct seeds of a state point."""
    eq11_deviation: float
    """The largest |m/m_p| difference between Eq. (11) recomputed from the series and the run's own result."""

    def table(self) -> pd.DataFrame:
        """One row per claim, a column per reading: its verdict."""
        first = self.verdicts[READINGS[0].name]
        return pd.DataFrame({"claim": [v.claim for v in first],
                             **{r.label: [v.verdict for v in self.verdicts[r.name]] for r in READINGS}})

    def changed(self) -> list[str]:
        """'claim: paper → other (reading)' for every verdict a reading changes."""
        return [f"{claim}: {before} → {after} with {label}" for label, claim, before, after in self._changes()]

    def _changes(self) -> list[tuple[str, str, str, str]]:
        """(reading, the claim's short name, verdict as written, verdict read that way) where they differ."""
        paper = self.verdicts[READINGS[0].name]
        return [(r.label, short, before.verdict, after.verdict) for r in READINGS[1:]
                for short, before, after in zip(SHORT, paper, self.verdicts[r.name]) if before.verdict != after.verdict]

    def summary(self) -> str:
        changes = self._changes()
        count = len(self.verdicts[READINGS[0].name])
        head = (f"On the {self.runs} runs of Fig. 4 whose series were at hand ({self.seeds[0]}-{self.seeds[1]} "
                f"seeds a point), ")
        if not changes:
            return head + f"no reading changes any of its {count} verdicts."
        by_reading: dict[str, list[str]] = {}
        for label, claim, before, after in changes:
            by_reading.setdefault(label, []).append(f"{claim} {before} → {after}")
        same = [r.label for r in READINGS[1:] if r.label not in by_reading]
        claims = {claim for _, claim, _, _ in changes}
        return (head + f"the reading decides {len(claims)} of its {count} claims: "
                + "; ".join(f"with {label}, {', '.join(moved)}" for label, moved in by_reading.items()) + "."
                + (f" {' and '.join(same)} change no verdict." if same else ""))

    def lowest(self) -> list[str]:
        """Per reading and confinement, the lowest pooled m/m_p: how far the reading moves the curve."""
        out = []
        for r in READINGS:
            points = self.points[r.name]
            parts = []
            for conf in at_8hz.LOW_FREQUENCY:
                mine = points[points["confinement"] == conf].dropna(subset=["m_over_mp"])
                if mine.empty:  # no run of it, or none this reading gives an m for
                    continue
                low = mine.loc[mine["m_over_mp"].idxmin()]
                parts.append(f"{LABELS[conf]} {pm(low.m_over_mp, low.m_over_mp_err, 3)} at "
                             f"{low.measured_accel_g:.2f}")
            out.append(f"{r.label}: lowest m/m_p " + ", ".join(parts))
        return out


def section(study: Study) -> Section | None:
    """Fig. 4's claims read each way on the runs that have readings; None if no run has them."""
    have = runs(study)
    if have.empty:
        return None
    found, points = {}, {}
    for r in READINGS:
        as_read = Study(read_as(have, r), study.sources, study.store)
        found[r.name] = at_8hz.low_frequency(as_read)
        assert len(found[r.name]) == len(SHORT), "a claim of Fig. 4 without its short name"
        points[r.name] = pooled(as_read.runs)
    seeds = points[READINGS[0].name]["seeds"]
    deviation = float(np.nanmax(np.abs(have["m_spring_over_mp"] - have["m_over_mp"])))
    return Section(found, points, len(have), (int(seeds.min()), int(seeds.max())), deviation)


def figure(own: Section, out_dir, name: str = "fig4_readings", formats: tuple[str, ...] | None = None):
    """m/m_p against A_gamma/g at 8 Hz, a panel per confinement, a curve per reading."""
    from pdsim.studies.paper.drawing import plt, save

    styles = {"paper": ("k", "o", "-"), "walls": ("tab:blue", "s", "--"), "walls_magnitude": ("tab:red", "^", ":"),
              "drive": ("0.55", "o", "-"), "walls_magnitude_drive": ("tab:orange", "^", "-.")}
    confs = [c for c in at_8hz.LOW_FREQUENCY if (own.points["paper"]["confinement"] == c).any()]
    fig, axes = plt.subplots(1, len(confs), figsize=(4.0 * len(confs), 3.5), sharey=True, squeeze=False)
    for ax, conf in zip(axes.flat, confs):
        a = np.linspace(1.0, 12.5, 100)
        ax.plot(a, 1 / a, color="0.75", lw=3, zorder=0, label="$(A_\\gamma/g)^{-1}$")
        for r in READINGS:
            p = own.points[r.name]
            p = p[p["confinement"] == conf].sort_values("measured_accel_g")
            colour, marker, line = styles[r.name]
            ax.errorbar(p["measured_accel_g"], p["m_over_mp"], yerr=p["m_over_mp_err"], color=colour, marker=marker,
                        ms=2.5, lw=0.9, ls=line, capsize=1.5, label=r.label)
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.set_xlabel("$A_\\gamma/g$")
        ax.set_title(f"{LABELS[conf]}, 8 Hz", loc="left", fontsize=9)
    axes.flat[0].set_ylabel("$m/m_p$")
    axes.flat[-1].legend(fontsize=5.5, loc="upper right")
    fig.suptitle(f"Fig. 4 read each way: the same {own.runs} runs", fontsize=9)
    fig.tight_layout()
    return save(fig, out_dir, name, tight=False, formats=formats)


def markdown(own: Section) -> list[str]:
    """The section as Markdown lines (``claims.md``)."""
    table = own.table()
    lines = ["## Fig. 4 read each way (m from the walls' force, A_γ from the drive)", "", INTRO, "", own.summary(), "",
             "| " + " | ".join(table.columns) + " |", "|" + "---|" * len(table.columns)]
    lines += ["| " + " | ".join(map(str, row)) + " |" for row in table.itertuples(index=False)]
    lines += ["", *(f"- {line}" for line in own.lowest()),
              f"- Eq. (11) recomputed from the series matches the runs' own m/m_p to {own.eq11_deviation:.1g}.", ""]
    return lines
