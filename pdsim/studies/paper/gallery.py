"""Every figure ``pdsim figure`` and the report draw, by name: the paper's own (:mod:`.figures`) and those
of the studies reported in their own section (:mod:`.negative_mass`, :mod:`.columns`, :mod:`.readings`).

The table stands above the modules that draw, so that none of them needs to know the others.
"""

from __future__ import annotations

from pathlib import Path

from pdsim.studies.paper import columns, figures, negative_mass, readings
from pdsim.studies.paper.study import Study


def _negative_mass(study: Study, out_dir: Path, formats: tuple[str, ...] | None = None) -> list[Path]:
    """m/m_p over the factorial of model choices (:mod:`.negative_mass`), one panel per acceleration."""
    table = negative_mass.cells(study)
    if table.empty:
        raise ValueError(f"negative_mass: no run of the {negative_mass.FACTORIAL} campaign")
    return negative_mass.heatmap(table, out_dir, formats=formats)


def _negative_mass_columns(study: Study, out_dir: Path, formats: tuple[str, ...] | None = None) -> list[Path]:
    """m/m_p over column length and acceleration (:mod:`.columns`), one panel per confinement."""
    cells = columns.table(study)
    if cells.empty:
        raise ValueError(f"negative_mass_columns: no run of the {columns.COLUMNS} campaign")
    return columns.figure(cells, out_dir, formats=formats)


def _fig4_readings(study: Study, out_dir: Path, formats: tuple[str, ...] | None = None) -> list[Path]:
    """Fig. 4's m/m_p read each way from the same runs (:mod:`.readings`), one panel per confinement."""
    each_way = readings.section(study)
    if each_way is None:
        raise ValueError("fig4_readings: no run of Fig. 4's campaigns has its readings")
    return readings.figure(each_way, out_dir, formats=formats)


FIGURES = {"fig2": figures.fig2, "fig3": figures.fig3, "fig4": figures.fig4, "fig5": figures.fig5,
           "sensitivity": figures.sensitivity, "frequency_response": figures.frequency_response,
           "negative_mass": _negative_mass, "negative_mass_columns": _negative_mass_columns,
           "fig4_readings": _fig4_readings}
"""name -> the function that draws it from a study into a directory, in the order the report shows them."""
OWN_SECTION_FIGURES = ("negative_mass", "negative_mass_columns", "fig4_readings")
"""Figures of the studies reported in their own section (:data:`.study.OWN_SECTION`): drawn from every run."""


def draw(name: str, study: Study, out_dir: Path, **options) -> list[Path]:
    """Figure ``name`` of ``study``: the paper's figures from the runs of its own campaigns only
    (:meth:`.study.Study.paper_part`), the others from theirs."""
    return FIGURES[name](study if name in OWN_SECTION_FIGURES else study.paper_part(), out_dir, **options)
