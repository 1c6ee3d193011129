"""docs/cli.md's table of fields is the schema's: every settable field is a row, every row a field, and
every default the table quotes as a number, a word or a boolean is the schema's default."""

from __future__ import annotations

import math
import re
from pathlib import Path

from pydantic_core import PydanticUndefined

from pdsim.model.config import RunConfig
from pdsim.model.schema import leaf_fields
from tests.paths import ROOT

CLI = ROOT / "docs" / "cli.md"


def _rows() -> dict[str, str]:
    """field name -> its default cell, from the table under '### Fields'."""
    text = CLI.read_text()
    table = text[text.index("### Fields"):].split("\n\n")[1]
    rows = {}
    for line in table.splitlines()[2:]:
        # a cell may hold '\|' (accel_g | amplitude_m): split on unescaped bars only
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        for name in re.findall(r"`([A-Za-z0-9_.]+)`", cells[0]):
            rows[name] = cells[-1]
    return rows


def _numbers(cell: str) -> list[float]:
    return [float(x) for x in re.findall(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e-?\d+)?", cell)]


def test_every_field_is_a_row_and_every_row_a_field():
    documented, schema = set(_rows()), set(leaf_fields(RunConfig))
    assert schema - documented == set(), "fields missing from docs/cli.md's table"
    assert documented - schema == set(), "rows of docs/cli.md's table that are no field"


def test_every_default_the_table_quotes_is_the_schemas():
    rows, checked = _rows(), 0
    for name, info in leaf_fields(RunConfig).items():
        default, cell = info.default, rows[name]
        if default is None or default is PydanticUndefined:
            assert not cell.startswith(("`", "true", "false")) or "none" in cell or "required" in cell, (name, cell)
            continue
        if isinstance(default, bool):
            assert cell.split()[0].strip("`") == str(default).lower(), (name, cell)
        elif isinstance(default, (int, float)):
            assert any(math.isclose(n, default, rel_tol=1e-3) for n in _numbers(cell)), (name, cell, default)
        elif isinstance(default, str):
            assert f"`{default}`" in cell or f'"{default}"' in cell or cell == default, (name, cell, default)
        checked += 1
    assert checked >= 25


def test_a_wrong_default_would_be_caught():
    assert not any(math.isclose(n, 21500.0 * 2, rel_tol=1e-3) for n in _numbers(_rows()["primary.stiffness_N_m"]))
    assert _numbers("2.03e11") == [2.03e11] and _numbers("3.660e3") == [3660.0]
