"""What every figure of the report shares: matplotlib without a display, the page's text sizes, and
one way of writing a figure (``<name>.png`` and, unless only PNG is asked, ``<name>.pdf``).

The figures of the paper (:mod:`.figures`) and of the studies reported in their own section
(:mod:`.negative_mass`, :mod:`.columns`, :mod:`.readings`) import this module before they draw, so
each is drawn alike whichever is drawn first.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # before pyplot: figures are written to files, on machines without a display
import matplotlib.pyplot as plt  # noqa: E402

# sized for a page's width (two columns of panels, 7 inches) at 8-9 pt text
plt.rcParams.update({"font.size": 8, "axes.labelsize": 8, "legend.fontsize": 7, "savefig.dpi": 150})


FORMATS = (".png", ".pdf")
"""What a figure is written as unless told otherwise: PNG for pages, PDF for print."""


def save(fig, out_dir: Path, name: str, tight: bool = True, formats: tuple[str, ...] | None = None) -> list[Path]:
    """Writes ``fig`` as ``<name>`` in each of ``formats`` (suffixes; None: :data:`FORMATS`) into ``out_dir``
    (laid out tightly first, unless ``tight`` is false: a figure that placed its legend itself), closes
    it; returns the paths. Each format is drawn anew, about 0.2-0.5 s a file (2026-12-24)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{name}{suffix}" for suffix in (formats or FORMATS)]
    if tight:
        fig.tight_layout()
    for path in paths:
        fig.savefig(path)
    plt.close(fig)
    return paths
