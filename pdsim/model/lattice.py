"""The initial lattice's numbers: its spacing, its gaps to the walls, its jitter, and the count of sites
they give a bounding box.

They stand apart from the lattice itself (:func:`pdsim.model.placement.lattice_sites`) because the
plausibility bounds (:mod:`pdsim.model.bounds`) size a cavity's lattice with them before any sphere is
placed, and the placement reads the configuration those bounds check.
"""

from __future__ import annotations

import math

LATTICE_GAP = 1.05
"""Nearest-neighbour distance of the initial BCC lattice, in diameters: small, so the spheres
fall a few hundredths of a diameter and settle quickly."""

WALL_GAP = 0.01
"""Smallest initial gap between a sphere and a lateral wall, in diameters."""

JITTER = 0.01
"""Largest random shift of a lattice site, in diameters: lateral, to break the perfect vertical
alignment a narrow column would otherwise keep for ever; in strict 1D (no lateral motion) upward,
so that each seed starts the column from other heights and seeds are independent replicas."""


def cell_m(d_m: float) -> float:
    """The BCC cell's side for spheres of diameter ``d_m``: nearest neighbours at sqrt(3)/2 of it are
    :data:`LATTICE_GAP` diameters apart."""
    return LATTICE_GAP * d_m * 2.0 / math.sqrt(3.0)


def sites_estimate(extents_m, d_m: float) -> float:
    """Sites of the initial lattice in a bounding box ``extents_m`` (x, y, z) for spheres of diameter
    ``d_m``: two simple cubic layers of BCC cells (:func:`cell_m`), an upper bound of
    :func:`pdsim.model.placement.lattice_sites`'s count before its cut to the cavity."""
    a = cell_m(d_m)
    x, y, z = extents_m
    return 2.0 * (x / a + 3.0) * (y / a + 3.0) * (z / a + 2.0)
