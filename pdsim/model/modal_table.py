"""A structure's modes read from a table as an FE modal analysis exports it (CSV, or TOML ``[[modes]]``),
each column's unit named in its header and converted to SI (:class:`~pdsim.model.modes.Mode`).

FE models are often built in millimetres and tonnes (Abaqus, Nastran users), where a mass-normalised
shape is in 1/sqrt(t) and a participation factor in sqrt(t); a header that does not say its unit is
refused rather than guessed, since a shape read in the wrong unit is off by a factor of 31.6.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from pdsim import files
from pdsim.errors import ConfigError, DamagedFile
from pdsim.model.mode import Mode

UNITS = {
    "frequency_hz": ("frequency_hz", 1.0),
    "frequency_rad_s": ("frequency_hz", 1.0 / (2.0 * math.pi)),
    "damping_ratio": ("damping_ratio", 1.0),
    "damping_percent": ("damping_ratio", 0.01),
    "shape_per_sqrt_kg": ("shape", 1.0),
    "shape_per_sqrt_t": ("shape", 1.0 / math.sqrt(1000.0)),
    "participation_sqrt_kg": ("participation", 1.0),
    "participation_sqrt_t": ("participation", math.sqrt(1000.0)),
    # a force's shapes at its point, for a force-driven structure: its participations (docs/model.md)
    "force_shape_per_sqrt_kg": ("participation", 1.0),
    "force_shape_per_sqrt_t": ("participation", 1.0 / math.sqrt(1000.0)),
}
"""column -> (the Mode's field, the factor to its SI unit)."""
REQUIRED = ("frequency_hz", "damping_ratio", "shape")
MAX_MODES = 10_000
"""The most modes a table may hold: far above the tens to hundreds an FE modal analysis exports for a
response, far below what would make every frequency of a harmonic balance crawl."""
IGNORED = ("mode",)
"""Columns an export carries that are not read: the mode's number."""


class ModalTableError(DamagedFile):
    kind = "the modal table"


def read(path: Path) -> tuple[Mode, ...]:
    """The modes of ``path`` (``.csv``: a header row and a row per mode; ``.toml``: ``[[modes]]`` tables),
    in the file's order. Each is refused, naming the file and the row or column, when it cannot be read or
    is not a mode (:class:`~pdsim.model.modes.Mode`)."""
    path = Path(path)
    if path.suffix.lower() == ".csv":
        rows = _csv_rows(path)
    elif path.suffix.lower() == ".toml":
        rows = _toml_rows(path)
    else:
        raise ModalTableError(path, f"must be a .csv or .toml file, got {path.suffix or 'no suffix'!r}")
    if not rows:
        raise ModalTableError(path, "holds no mode")
    if len(rows) > MAX_MODES:
        raise ModalTableError(path, f"holds {len(rows)} modes, more than the {MAX_MODES} a structure's response is "
                                    "computed with; keep the modes of the band you excite")
    return tuple(_mode(path, i, row) for i, row in enumerate(rows, start=1))


def _csv_rows(path: Path) -> list[dict]:
    text = files.read_text(path, ModalTableError)
    reader = csv.DictReader(io.StringIO(text))
    header = [name.strip() for name in (reader.fieldnames or [])]
    _check_columns(path, header)
    rows = []
    for number, row in enumerate(reader, start=1):
        values = {}
        for name, value in row.items():
            name = (name or "").strip()
            if name in IGNORED:
                continue
            if value is None or not str(value).strip():
                raise ModalTableError(path, f"mode {number}: {name} is empty")
            try:
                values[name] = float(value)
            except ValueError:
                raise ModalTableError(path, f"mode {number}: {name} must be a number, got {value.strip()!r}") from None
        rows.append(values)
    return rows


def _toml_rows(path: Path) -> list[dict]:
    table = files.read_toml(path, ModalTableError)
    modes = table.get("modes")
    if not isinstance(modes, list) or not all(isinstance(m, dict) for m in modes):
        raise ModalTableError(path, "must hold its modes as [[modes]] tables")
    rows = []
    for number, mode in enumerate(modes, start=1):
        _check_columns(path, list(mode), f"mode {number}: ")
        values = {}
        for name, value in mode.items():
            if name in IGNORED:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ModalTableError(path, f"mode {number}: {name} must be a number, got {value!r}")
            values[name] = float(value)
        rows.append(values)
    return rows


def _check_columns(path: Path, names: list[str], where: str = "") -> None:
    unknown = [n for n in names if n not in UNITS and n not in IGNORED]
    if unknown:
        raise ModalTableError(path, f"{where}unknown column {unknown[0]!r}: each names its quantity and unit, one "
                                    f"of {', '.join(UNITS)}")
    fields = [UNITS[n][0] for n in names if n in UNITS]
    twice = sorted({f for f in fields if fields.count(f) > 1})
    if twice:
        raise ModalTableError(path, f"{where}{twice[0]} is given in two columns")
    missing = [f for f in REQUIRED if f not in fields]
    if missing:
        raise ModalTableError(path, f"{where}has no column for {missing[0]} (with its unit, e.g. "
                                    f"{next(n for n, (f, _) in UNITS.items() if f == missing[0])})")


def _mode(path: Path, number: int, row: dict) -> Mode:
    fields = {UNITS[name][0]: value * UNITS[name][1] for name, value in row.items()}
    try:
        return Mode(**fields)
    except ConfigError as err:
        raise ModalTableError(path, f"mode {number}: {err.parameter} {err.reason}") from None
