"""What every figure of the report shares: matplotlib without a display, the page's text sizes, and
one way of writing a figure (``<name>.png`` and ``<name>.pdf``).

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


def save(fig, out_dir: Path, name: str, tight: bool = True) -> list[Path]:
    """Writes ``fig`` as ``<name>.png`` and ``<name>.pdf`` into ``out_dir`` (laid out tightly first,
    unless ``tight`` is false: a figure that placed its legend itself), closes it; returns the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{name}.png", out_dir / f"{name}.pdf"]
    if tight:
        fig.tight_layout()
    for path in paths:
        fig.savefig(path)
    plt.close(fig)
    return paths
