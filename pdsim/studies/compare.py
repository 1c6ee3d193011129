"""Two engines compared point by point from a collected campaign table with seeds.

``python -m pdsim.studies.compare TABLE.csv [--out FILE.md] [--across FIELD]`` pairs the ``pooled`` rows
(mean over seeds; error the larger of the seed spread's standard error and the
pooled correlation-aware errors) of the two engines at each state point and
judges m/m_p and eta/(m_p/M) by the agreement rule of ``pdsim crossval``
(:class:`pdsim.studies.crossval.Row`). It prints a markdown table and writes it (and a
CSV) beside the table or to ``--out``. ``--across FIELD`` compares the two values of another swept
field instead of two engines.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from pdsim.studies.crossval import DEFAULT_PAIR, Row

QUANTITIES = (("m/m_p", "m_over_mp"), ("eta/(m_p/M)", "eta_over_mass_ratio"), ("A_gamma/g", "measured_accel_g"))
POINT = ("confinement", "frequency_hz", "accel_g")
"""The columns a comparison row names its point by. Points are told apart by the table's
``engine_point`` (:func:`pdsim.campaign.keys.point_key` across engines); tables collected before it
existed (2026-12-17) are grouped by these columns instead, which the crossval campaigns sweep."""


def point_columns(frame: pd.DataFrame) -> list[str]:
    """The columns that name a point: :data:`POINT` (``target_accel_g`` where the campaign did not sweep
    ``accel_g``) and any swept nested field (``enclosure.lid_gap_m``)."""
    columns = [c if c in frame.columns or c != "accel_g" else "target_accel_g" for c in POINT]
    return columns + [c for c in frame.columns if "." in c]


def side_label(across: str, value) -> str:
    """How a compared side is named: the engine, or ``field=value`` of another swept field."""
    return str(value) if across == "engine" else f"{across.rsplit('.', 1)[-1]}={value}"


def sides(frame: pd.DataFrame, across: str) -> tuple[str, str]:
    """The two sides compared across ``across``: the default engine pair, or the field's two values."""
    if across == "engine":
        return DEFAULT_PAIR
    values = sorted(frame[across].dropna().unique(), key=str)
    if len(values) != 2:
        raise ValueError(f"{across} takes {len(values)} values in the table; two are compared")
    return side_label(across, values[0]), side_label(across, values[1])


def compare(frame: pd.DataFrame, names: tuple[str, str] | None = None, across: str = "engine") -> pd.DataFrame:
    """One row per state point and quantity: both sides' pooled values, difference, tolerance, agree.

    The sides are two engines, or (``across``) the two values of another swept field, such as
    ``enclosure.native_mesh_walls`` (the native engine's analytic walls against their triangles)."""
    names = names or sides(frame, across)
    pooled = frame[frame["row"] == "pooled"] if "row" in frame.columns else frame
    named = [c for c in point_columns(frame) if c != across]
    if "status" in pooled.columns:
        pooled = pooled[pooled["status"] == "complete"]  # a point is compared once all its seeds are in
    out = []
    by = ["engine_point"] if across == "engine" and "engine_point" in pooled.columns else named
    for _, group in pooled.groupby(by, sort=False):
        point = {("accel_g" if c == "target_accel_g" else c): group.iloc[0][c] for c in named}
        by_engine = {side_label(across, row[across]): row for _, row in group.iterrows()}
        if not all(n in by_engine for n in names):
            continue
        ref, other = by_engine[names[0]], by_engine[names[1]]
        for label, col in QUANTITIES:
            err = f"{col}_err"
            row = Row(label, float(ref[col]), float(ref.get(err, float("nan"))), float(other[col]),
                      float(other.get(err, float("nan"))))
            out.append({**point, "quantity": label, "seeds": int(min(ref["seeds"], other["seeds"])),
                        names[0]: row.reference, f"{names[0]}_err": row.reference_err,
                        names[1]: row.other, f"{names[1]}_err": row.other_err,
                        "difference": row.difference, "tolerance": row.tolerance, "agree": row.agree})
    return pd.DataFrame(out)


def markdown(table: pd.DataFrame, names: tuple[str, str] = DEFAULT_PAIR) -> str:
    extra = [c for c in table.columns if "." in c]
    lines = [f"| confinement | f (Hz) | A_γ/g target | {''.join(c + ' | ' for c in extra)}quantity | seeds | "
             f"{names[0]} | {names[1]} | difference | tolerance | agree |",
             "| --- " * (10 + len(extra)) + "|"]
    for _, r in table.iterrows():
        lines.append(f"| {r['confinement']} | {r['frequency_hz']:g} | {r['accel_g']:g} | "
                     f"{''.join(f'{r[c]:g} | ' for c in extra)}{r['quantity']} | "
                     f"{r['seeds']} | {r[names[0]]:.4f} ± {r[names[0] + '_err']:.4f} | "
                     f"{r[names[1]]:.4f} ± {r[names[1] + '_err']:.4f} | {r['difference']:+.4f} | "
                     f"{r['tolerance']:.4f} | {'yes' if r['agree'] else '**no**'} |")
    agree = int(table["agree"].sum()) if len(table) else 0
    points = len(table.drop_duplicates(list(POINT) + extra)) if len(table) else 0
    lines.append(f"\n{agree} of {len(table)} comparisons at {points} state points agree (within 3 combined errors, "
                 "or 1 %, or 0.005); points whose seeds are not all finished are left out.")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pdsim.studies.compare", description=__doc__.splitlines()[0])
    parser.add_argument("table", type=Path, help="CSV or Parquet from pdsim campaign collect (with seeds)")
    parser.add_argument("--out", type=Path, help="markdown file (default: <table>.compare.md)")
    parser.add_argument("--across", default="engine", help="the swept field whose two values are compared "
                        "(default: engine; e.g. enclosure.native_mesh_walls)")
    args = parser.parse_args(argv)
    frame = pd.read_parquet(args.table) if args.table.suffix == ".parquet" else pd.read_csv(args.table)
    if args.across not in frame.columns:
        print(f"{args.table}: no column {args.across!r} to compare across", file=sys.stderr)
        return 2
    try:
        names = sides(frame, args.across)
    except ValueError as err:
        print(f"{args.table}: {err}", file=sys.stderr)
        return 2
    table = compare(frame, names, args.across)
    if table.empty:
        print(f"{args.table}: no state point has pooled rows of both {names[0]} and {names[1]}", file=sys.stderr)
        return 1
    text = markdown(table, names)
    out = args.out or args.table.with_name(args.table.stem + ".compare.md")
    out.write_text(text + "\n")
    table.to_csv(out.with_suffix(".csv"), index=False)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
