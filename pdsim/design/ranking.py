"""An optimiser's designs ranked with their errors (``ranking.csv``): best first, each marked whether its
seeds tell it apart from the best, and the best designs' confirmation by direct runs beside them
(:mod:`pdsim.design.confirm`).

A design is *distinguishable* from another when their objectives differ by more than two combined
standard errors; the designs not distinguishable from the best are *tied with the best*, the others
*below the best*. Two designs tied with the best need not be tied with each other: the ranking says
only what the runs say about the best. A design left out (no objective) is listed last, with its reason.
"""

from __future__ import annotations

import math

APART_SIGMAS = 2.0
"""Two designs are told apart when their objectives differ by more than this many combined standard errors."""
TIED, BELOW, LEFT_OUT = "tied with the best", "below the best", "left out"
SHOWN = 3
"""How many of the best designs the optimiser prints."""


def distinguishable(a: float, a_err: float, b: float, b_err: float) -> bool:
    """Whether two objectives with their standard errors differ by more than :data:`APART_SIGMAS` combined
    errors."""
    return abs(a - b) > APART_SIGMAS * math.hypot(a_err, b_err)


def rank(table, objective: str):
    """designs.csv's table ranked: a row per design, best first, with its rank, its columns there (the
    searched fields, the objective and its error, m_p, a response objective's peak), whether it is
    distinguishable from the best and its group; the designs left out last (no rank), with their reason
    in ``note``."""
    import pandas as pd

    err = f"{objective}_err"
    scored = table[table[objective].notna()].sort_values(objective, ascending=False, kind="stable")
    left = table[table[objective].isna()]
    out = pd.concat([scored, left], ignore_index=True)
    out.insert(0, "rank", pd.array(list(range(1, len(scored) + 1)) + [None] * len(left), dtype="Int64"))
    if len(scored):
        top, top_err = float(scored[objective].iloc[0]), float(scored[err].iloc[0])
        apart = [distinguishable(top, top_err, float(v), float(e)) for v, e in zip(scored[objective], scored[err])]
    else:
        apart = []
    out.insert(out.columns.get_loc("mp_kg") + 1, "distinguishable_from_best",
               pd.array(apart + [None] * len(left), dtype="boolean"))
    out.insert(out.columns.get_loc("distinguishable_from_best") + 1, "group",
               [BELOW if a else TIED for a in apart] + [LEFT_OUT] * len(left))
    out["note"] = out["note"].fillna("")
    return out


def with_confirmed(ranking, confirmed, objective: str):
    """The ranking with the confirmation's columns (``confirmed``: a row per confirmed design, from
    :func:`pdsim.design.confirm.run`): its value and error, whether it agrees with the study's within
    :data:`pdsim.design.check.AGREE_SIGMAS` combined errors, and why a design has no confirmed value."""
    import pandas as pd

    from pdsim.design.check import AGREE_SIGMAS

    if confirmed is None or not len(confirmed):
        return ranking
    out = ranking.merge(confirmed, on="design", how="left")
    value, err = out[f"{objective}_confirmed"], out[f"{objective}_confirmed_err"]
    agrees = (out[objective] - value).abs() <= AGREE_SIGMAS * (out[f"{objective}_err"] ** 2 + err**2) ** 0.5
    out["confirmed_agrees"] = pd.array([bool(a) if math.isfinite(v) else None for a, v in zip(agrees, value)],
                                       dtype="boolean")
    out["confirm_note"] = out["confirm_note"].fillna("")
    # the confirmation's verdict and note after its values, the study's note last as designs.csv has it
    return out[[c for c in out.columns if c not in ("confirmed_agrees", "confirm_note", "note")]
               + ["confirmed_agrees", "confirm_note", "note"]]


def _designs(numbers: list[str], shown: int = 8) -> str:
    if not numbers:
        return "none"
    more = f" and {len(numbers) - shown} more" if len(numbers) > shown else ""
    return f"design{'s' if len(numbers) > 1 else ''} {', '.join(numbers[:shown])}{more}"


def _field(value) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _value(value: float, err: float) -> str:
    return f"{value:.4g} ± {err:.2g}" if math.isfinite(value) else "-"


def summary(ranking, objective: str, searched: dict, shown: int = SHOWN) -> list[str]:
    """The best ``shown`` designs as a small table with their errors (and confirmed values, where confirmed),
    then in words which of them the runs tell apart from the best."""
    from pdsim.design.optimize import plain

    scored = ranking[ranking["rank"].notna()]
    top = scored.head(shown)
    confirmed = f"{objective}_confirmed" in ranking.columns
    head = ["rank", "design", *searched, objective] + (["confirmed"] if confirmed else []) + ["vs the best"]
    rows = []
    for _, r in top.iterrows():
        row = [str(r["rank"]), str(r["design"]), *(_field(plain(r[k], s)) for k, s in searched.items()),
               _value(r[objective], r[f"{objective}_err"])]
        if confirmed:
            v = r[f"{objective}_confirmed"]
            row.append("-" if not math.isfinite(v) else
                       f"{_value(v, r[f'{objective}_confirmed_err'])} "
                       f"({'agrees' if r['confirmed_agrees'] else 'disagrees'})")
        row.append("best" if r["rank"] == 1 else ("distinguishable" if r["distinguishable_from_best"]
                                                  else "not distinguishable"))
        rows.append(row)
    widths = [max(len(x) for x in column) for column in zip(head, *rows)]
    lines = ["  ".join(x.ljust(w) for x, w in zip(line, widths)).rstrip() for line in [head, *rows]]
    tied = [str(d) for d, g in zip(scored["design"].iloc[1:], scored["group"].iloc[1:]) if g == TIED]
    below = int((scored["group"] == BELOW).sum())
    lines.append(f"not distinguishable from the best at {APART_SIGMAS:g} combined errors: "
                 f"{_designs(tied)}; distinguishable (below it): {below} of the {len(scored) - 1} others"
                 + (f"; {len(ranking) - len(scored)} left out (their reasons in note)" if len(ranking) > len(scored)
                    else ""))
    return lines


def verdict(ranking, objective: str) -> str:
    """Whether the best design is confirmed by its direct runs, and whether the runs tell it from the second:
    the study's seeds, and the confirmation's where both were confirmed."""
    scored = ranking[ranking["rank"].notna()]
    best = scored.iloc[0]
    words = []
    column = f"{objective}_confirmed"
    if column in ranking.columns:
        if math.isfinite(best[column]):
            agree = "confirmed" if best["confirmed_agrees"] else "not confirmed"
            words.append(f"the best (design {best['design']}) is {agree} by its direct runs: "
                         f"{_value(best[column], best[column + '_err'])} against the study's "
                         f"{_value(best[objective], best[objective + '_err'])}"
                         + (f" ({best['confirm_note']})" if best["confirm_note"] else ""))
        else:
            words.append(f"the best (design {best['design']}) has no confirmed value: {best['confirm_note']}")
    if len(scored) < 2:
        return "; ".join(words + ["it is the only design with an objective"])
    second = scored.iloc[1]
    told = "distinguishable" if second["distinguishable_from_best"] else "not distinguishable"
    line = f"it is {told} from the second (design {second['design']}) in the study"
    if column in ranking.columns and math.isfinite(best[column]) and math.isfinite(second[column]):
        again = distinguishable(best[column], best[column + "_err"], second[column], second[column + "_err"])
        line += f", and {'distinguishable' if again else 'not distinguishable'} in the confirmation runs"
        if second[column] > best[column]:
            line += " (there the second comes out higher)"
    return "; ".join(words + [line])
