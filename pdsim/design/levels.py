"""A direct campaign's excitation level, as the check's tables and figure name it: the base amplitude U or the
force F of its runs."""

from __future__ import annotations

LEVELS = {"base": "amplitude_m", "force": "force_N"}
"""The column holding each excitation's level: the base amplitude U (m) or the force F (N)."""


def excitation_of(table) -> str:
    """What drove a direct campaign's measured points (:func:`pdsim.design.check.direct`): a force where they
    carry one."""
    return "force" if "force_N" in table.columns and table["force_N"].notna().any() else "base"


def level_label(excitation: str, value: float) -> str:
    return f"U = {value * 1e3:.3g} mm" if excitation == "base" else f"F = {value:.3g} N"
