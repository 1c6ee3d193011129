"""``collect``: one row per run of a campaign, as CSV and Parquet.

Every run appears, finished or not, in the campaign's order: its swept
parameters, status and key, then the results with their uncertainties (empty
unless complete), the wall time and host from its provenance, and the error of
a failed or damaged run. Nothing is run and nothing is recomputed: the numbers
are those of each run's result.json, which :func:`~.record.inspect` has
validated against its key.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import pandas as pd

from pdsim.rundir.layout import atomic_write_bytes, atomic_write_text
from pdsim.campaign.keys import point_key
from pdsim.campaign.record import Inspection
from pdsim.campaign.runner import Planned

IDENTITY = ("confinement", "frequency_hz", "engine", "drive")
"""Always in the table, swept or not, so rows of different campaigns can be concatenated."""

RESULT_COLUMNS = (
    "target_accel_g", "measured_accel_g", "m_over_mp", "m_over_mp_err", "eta", "eta_err",
    "eta_over_mass_ratio", "eta_over_mass_ratio_err", "m_kg", "m_err_kg", "mp_kg", "amplitude_m",
    "particles", "valid", "invalid_reason", "n_periods", "transient_periods", "steps", "dt_s",
    "n_eff_m", "n_eff_eta", "equilibration_period", "converged", "convergence_note", "stop_reason",
    "impulse_fraction_12",
    # run health (docs/validation.md): the settling, the envelope, the energy audit (native)
    "settle_time_s", "settle_ke_over_pe", "settle_weight_carried", "envelope_drift_g", "envelope_drift_err_g",
    "energy_residual", "eta_from_energy",
)
POOLED = ("measured_accel_g", "m_over_mp", "eta_over_mass_ratio")
"""Quantities combined over the seeds of a state point in the ``pooled`` rows."""
HONESTY = ("m_over_mp", "eta_over_mass_ratio")
"""The quantities whose seed scatter decides ``run_errors_honest`` of a pooled row."""


def table(planned: list[Planned], inspections: dict[str, Inspection], ensemble=None) -> pd.DataFrame:
    """``ensemble``: an adaptive-ensemble campaign's target; its pooled rows then pool the seeds its rule pools
    as the stop rule does and say how many seeds each point needed and why it stopped."""
    rows = []
    for p in planned:
        inspection = inspections[p.key]
        config = p.point.config
        row = {"row": "run", "run": p.point.index, **p.point.params}
        for name in IDENTITY:
            row.setdefault(name, getattr(config, name))
        row["status"] = inspection.status
        row["key"] = p.key
        row["point"] = point_key(config)
        row["engine_point"] = point_key(config, across=("engine",))
        result = inspection.result.to_dict() if inspection.result else {}
        for name in RESULT_COLUMNS:
            row[_result_column(name, p.point.params)] = result.get(name)
        prov = inspection.provenance or {}
        row["wall_s"] = prov.get("wall_s") if inspection.result else None
        row["engine_wall_s"] = result.get("wall_s")
        row["host"] = prov.get("host")
        row["start_utc"] = prov.get("start_utc")
        row["error"] = inspection.reason or None
        rows.append(row)
    rows += pooled_rows(rows, ensemble)
    frame = pd.DataFrame(rows)
    for column in frame.columns:
        frame[column] = _uniform(frame[column])
    return frame


def pooled_rows(rows: list[dict], target=None) -> list[dict]:
    """One ``pooled`` row per state point (:func:`~pdsim.campaign.keys.point_key`) with several seeds, by the
    one pooling rule (:func:`pdsim.analysis.pooling.point`): the pooled seeds' mean, the standard error of
    their spread (widened for few seeds), the pooled correlation-aware error and the larger of the two
    (``*_err``); with an ensemble ``target``, also ``ensemble`` (why it stopped) and ``seeds_pooled``."""
    from pdsim.analysis import ensemble, pooling

    groups: dict[str, list[dict]] = {}
    for row in rows:
        groups.setdefault(row["point"], []).append(row)
    if all(len(members) < 2 for members in groups.values()):
        return []
    out = []
    for members in groups.values():
        done = [r for r in members if r["status"] == "complete" and r.get("valid")]
        first = members[0]
        row = {k: v for k, v in first.items() if k not in ("run", "key", "host", "start_utc", "error")
               and k not in RESULT_COLUMNS}
        row.update(row="pooled", seed=None, status="complete" if len(done) == len(members) else "incomplete",
                   seeds=len(members), seeds_done=len(done), valid=bool(done),
                   converged=bool(done) and all(bool(r.get("converged")) for r in done),
                   n_periods=first.get("n_periods"), particles=first.get("particles"),
                   target_accel_g=first.get("target_accel_g"))
        honest: list = []
        if target is not None:
            decision = ensemble.decide(target, done)
            row.update(ensemble=decision.reason, seeds_pooled=decision.pooled_seeds)
        by_rule = pooling.point(done, POOLED)
        done = pooling.pooled_runs(done)
        for name in POOLED:
            if not done:
                row.update({name: None, f"{name}_err": None, f"{name}_seed_err": None, f"{name}_pooled_err": None,
                            f"{name}_scatter": None})
                continue
            pooled = by_rule[name]
            row[name] = pooled.mean
            row[f"{name}_err"] = pooled.error
            row[f"{name}_seed_err"] = pooled.seed_error if len(done) > 1 else None
            row[f"{name}_pooled_err"] = pooled.pooled_error
            row[f"{name}_scatter"] = None if math.isnan(pooled.scatter) else pooled.scatter
            if name in HONESTY:
                honest.append(pooled.run_errors_honest)
        row["run_errors_honest"] = None if not honest or None in honest else all(honest)
        row["n_eff_m"] = sum(r["n_eff_m"] for r in done if r.get("n_eff_m") is not None) if done else None
        out.append(row)
    return out


def _result_column(name: str, params: dict) -> str:
    """A result field with a swept parameter's name gets a ``result_`` prefix."""
    return f"result_{name}" if name in params else name


def _uniform(column: pd.Series) -> pd.Series:
    """One type per column, as Parquet needs: a swept ``dt`` mixing 'paper' and numbers becomes text."""
    kinds = {type(v) for v in column if v is not None and not (isinstance(v, float) and math.isnan(v))}
    if kinds <= {int, float} or len(kinds) <= 1:
        return column
    return column.map(lambda v: None if v is None else str(v))


OWN_COLUMNS = ("row", "status", "key")
"""Columns every table ``collect`` writes has: a file at the target without them is not pdsim's."""


def check_replaceable(stem: Path) -> None:
    """Refuse (bad input, nothing written) if ``<stem>.csv`` or ``<stem>.parquet`` exists and is not a
    table pdsim wrote: pdsim never replaces a file it did not write."""
    from pdsim.rundir.layout import WorkdirRefused

    for path, columns in ((Path(f"{stem}.csv"), _csv_columns), (Path(f"{stem}.parquet"), _parquet_columns)):
        if path.exists() and not set(OWN_COLUMNS) <= columns(path):
            raise WorkdirRefused(f"--out {stem}: {path} exists and is not a table pdsim wrote; give another --out "
                                 "(pdsim never replaces a file it did not write)")


def _csv_columns(path: Path) -> set:
    try:
        with open(path, newline="") as handle:
            return set(next(iter(handle), "").strip().split(","))
    except (OSError, UnicodeDecodeError):
        return set()


def _parquet_columns(path: Path) -> set:
    try:
        import pyarrow.parquet as pq

        return set(pq.read_schema(path).names)
    except Exception:  # not a Parquet file at all: not ours
        return set()


def keep_older_table(stem: Path, complete_keys: set) -> Path | None:
    """Rename the table at ``stem`` aside if it holds complete runs that ``complete_keys`` lacks.

    A table is never replaced by one that knows less: the older one is kept as
    ``<stem>.<its time>.csv`` (and ``.parquet``). Returns the kept CSV, or None.
    """
    stem = Path(stem)
    csv_path = stem.with_name(stem.name + ".csv")
    if not csv_path.exists():
        return None
    try:
        old = pd.read_csv(csv_path, usecols=["key", "status"])
        lost = set(old["key"][old["status"] == "complete"]) - set(complete_keys)
    except (ValueError, OSError, pd.errors.ParserError):
        lost = {"(unreadable table)"}  # not ours to judge: keep it
    if not lost:
        return None
    from datetime import datetime, timezone

    when = datetime.fromtimestamp(csv_path.stat().st_mtime, timezone.utc).strftime("%Y%m%d-%H%M%S")
    kept = stem.with_name(f"{stem.name}.{when}.csv")
    csv_path.rename(kept)
    parquet = stem.with_name(stem.name + ".parquet")
    if parquet.exists():
        parquet.rename(stem.with_name(f"{stem.name}.{when}.parquet"))
    return kept


def write(frame: pd.DataFrame, stem: Path) -> tuple[Path, Path]:
    """``<stem>.csv`` and ``<stem>.parquet``, each written atomically."""
    stem = Path(stem)
    csv_path, parquet_path = stem.with_name(stem.name + ".csv"), stem.with_name(stem.name + ".parquet")
    atomic_write_text(csv_path, frame.to_csv(index=False))
    buffer = io.BytesIO()
    frame.to_parquet(buffer, engine="pyarrow", index=False)
    atomic_write_bytes(parquet_path, buffer.getvalue())
    return csv_path, parquet_path
