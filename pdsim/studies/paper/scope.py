"""Which runs a claim reads, and whether they cover what it needs.

Two rules keep a verdict from saying more than its runs show:

- **Each claim states the range it needs** (confinements, accelerations, frequency). Runs that do not
  cover it (:func:`covers`, :func:`coverage`) make the verdict *not tested*, and the finding says
  what is missing.
- **Runs that are not pooled are left out** (:func:`pdsim.analysis.ensemble.pooled_runs`: a steady state
  that began after the discarded transient, or, at a point with fewer than four steady seeds, too few
  independent samples for the run's own error); each verdict lists those it left out (:func:`scope`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from pdsim.analysis import ensemble
from pdsim.model.confinements import CONFINEMENTS
from pdsim.studies.paper.labels import LABELS
from pdsim.studies.paper.study import Study, seed_groups


def curve(points: pd.DataFrame, conf: str, column: str):
    """One confinement's curve of ``column``: (A_gamma/g, values, their errors)."""
    rows = points[points["confinement"] == conf]
    return rows["measured_accel_g"].to_numpy(), rows[column].to_numpy(), rows[f"{column}_err"].to_numpy()


def confinements(points: pd.DataFrame) -> list[str]:
    """The confinements ``points`` hold, in the paper's order."""
    return [c for c in CONFINEMENTS if c in set(points["confinement"])]


def names(confs) -> str:
    """Confinements as a claim's text names them: 'quasi-1D, 3D'."""
    return ", ".join(LABELS[c] for c in confs)


def _pooled(runs: pd.DataFrame) -> pd.Series:
    """Whether each run is pooled into its state point: the one rule of
    :func:`pdsim.analysis.ensemble.pooled_runs`, applied per point (:data:`.study.POINT_KEYS`) to its distinct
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


def coverage(points: pd.DataFrame, wanted, lo: float, hi: float, what: str, at_least: int = 3) -> tuple[list[str], str]:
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
