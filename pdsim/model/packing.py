"""Initial packings other than the lattice (:func:`pdsim.model.placement.lattice_sites`): a seeded random
sequential placement in the cavity (``grains.packing = "deposition"``), or the user's own positions
(``grains.positions_file``). Either is computed here once and handed to both engines, so both start
from the same spheres; each then settles them in its resting box for ``settle_s``.

Random sequential placement: the spheres, largest first, are put one by one at uniformly random
places in the cavity's lower part, each where it overlaps neither the walls nor a sphere placed
before; the part grows upwards whenever a sphere finds no room. It stops near the random sequential
addition limit of about 0.38 of the volume, far from a settled bed's 0.6, so the bed starts loose and
falls into place while it settles.
"""

from __future__ import annotations

import math

import numpy as np

from pdsim.errors import ConfigError, PositionsFileError

FILL = 0.25
"""Share of the first placement region's volume the spheres fill (below the jamming of random
sequential addition, about 0.38, so that a sphere finds room in a few tries)."""
TRIES = 400
"""Random places tried for one sphere before the region grows by a diameter."""
GAP = 0.01
"""Smallest gap left between two spheres and between a sphere and a wall, in largest diameters."""


def inside(box, points: np.ndarray, radii: np.ndarray, gap_m: float, top_m: float) -> np.ndarray:
    """Which spheres (centres ``points``, box frame, ``radii``) lie inside the cavity at least ``gap_m``
    from its walls: the box's floor, walls and lid, the cylinder's wall, or a mesh cavity's surface."""
    room = radii + gap_m
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    ok = (z >= room) & (z <= top_m - room)
    if box.cavity is not None:
        from pdsim.model.cavity import clearance_m

        ok[ok] = clearance_m(box.cavity, points[ok]) >= room[ok]
    elif box.cylinder_radius_m is not None:
        rho = np.hypot(x - box.width_x_m / 2.0, y - box.width_y_m / 2.0)
        ok &= rho <= box.cylinder_radius_m - room
    else:
        ok &= (x >= room) & (x <= box.width_x_m - room) & (y >= room) & (y <= box.width_y_m - room)
    return ok


def top_m(box) -> float:
    """Where a packing must stay below: a lid's height, a mesh cavity's top, or nowhere (the open box)."""
    if box.lid_height_m is not None:
        return box.lid_height_m
    return box.height_m if box.cavity is not None else math.inf


def deposition(config, box, radii: np.ndarray) -> np.ndarray:
    """Centres (N, 3, box frame) of spheres of ``radii`` placed at random in ``box`` (see the module's
    docstring), with the run's seed; a ConfigError naming ``particles`` if they do not fit."""
    n = len(radii)
    out = np.zeros((n, 3))
    if n == 0:
        return out
    rng = np.random.default_rng([config.seed, 3])
    d_max = 2.0 * float(radii.max())
    gap = GAP * d_max
    top = top_m(box)
    volume = math.fsum(4.0 / 3.0 * math.pi * float(r) ** 3 for r in radii)
    area = box.width_x_m * box.width_y_m
    if box.cylinder_radius_m is not None:
        area = math.pi * box.cylinder_radius_m**2
    elif box.cavity is not None:
        area = box.cavity.volume_m3 / box.height_m
    height = min(top, volume / (FILL * area) + d_max)
    cell = d_max + gap
    grid: dict[tuple[int, int, int], list[int]] = {}
    for i in np.argsort(-radii, kind="stable"):
        r = float(radii[i])
        while True:
            spot = _place(box, rng, r, height, top, gap, out, radii, grid, cell)
            if spot is not None:
                break
            if height >= top or height > 1e3 * d_max * n:
                raise ConfigError("particles", f"{n} spheres do not fit the cavity by random sequential placement "
                                  f"(up to its top, {top:.4g} m); fewer spheres, or grains.packing = \"lattice\"")
            height = min(top, height + d_max)
        out[i] = spot
        grid.setdefault(_key(spot, cell), []).append(int(i))
    return out


def _key(p, cell: float) -> tuple[int, int, int]:
    return int(math.floor(p[0] / cell)), int(math.floor(p[1] / cell)), int(math.floor(p[2] / cell))


def _place(box, rng, r: float, height: float, top: float, gap: float, placed, radii, grid, cell):
    """A random place for a sphere of radius ``r`` below ``height``, clear of the walls and of the
    spheres in ``grid``; None if :data:`TRIES` places all failed."""
    lo = np.array([r + gap, r + gap, r + gap])
    hi = np.array([box.width_x_m - r - gap, box.width_y_m - r - gap, max(r + gap, height - r - gap)])
    candidates = lo + rng.random((TRIES, 3)) * (hi - lo)
    fits = inside(box, candidates, np.full(TRIES, r), gap, top)
    for p in candidates[fits]:
        a, b, c = _key(p, cell)
        clear = True
        for da in (-1, 0, 1):
            for db in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    for j in grid.get((a + da, b + db, c + dc), ()):
                        q = placed[j]
                        reach = r + radii[j] + gap
                        if (p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2 < reach * reach:
                            clear = False
                            break
                    if not clear:
                        break
                if not clear:
                    break
            if not clear:
                break
        if clear:
            return p
    return None


POSITIONS_FILE = "grains.positions_file"

MIN_POSITIONS_BYTES = 2**20
"""A positions file may always be this long (comments, a header), whatever the spheres."""
POSITIONS_ROW_BYTES = 256
"""And this much more a sphere: three numbers written with all their digits take 75."""


def read_positions(path, n: int) -> np.ndarray:
    """The rows (R, 3) of the positions file ``path`` for ``n`` spheres: three finite numbers a row, ``#``
    starting a comment; a :class:`~pdsim.errors.PositionsFileError` naming the file if it is not a regular
    file (a FIFO would make the read wait), is longer than ``n`` spheres' rows can be, is not text, or is
    not such a table. Its memory is estimated before it is read (:func:`pdsim.model.budget.positions_bytes`)."""
    import io
    import warnings

    from pdsim import files
    from pdsim.model import budget

    budget.check(budget.positions_bytes(n), POSITIONS_FILE, f"the positions of {n} spheres", "fewer spheres")
    text = files.read_text(path, PositionsFileError, MIN_POSITIONS_BYTES + POSITIONS_ROW_BYTES * n)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # an empty file: its count is refused by name
            rows = np.loadtxt(io.StringIO(text), comments="#", ndmin=2, dtype=float)
    except ValueError as err:
        raise PositionsFileError(path, f"is not a table of numbers, three a row ({err})") from None
    if rows.size == 0:
        rows = rows.reshape(0, 3)
    if rows.shape[1] != 3:
        raise PositionsFileError(path, f"has {rows.shape[1]} columns; give x y z, m, in the box frame")
    finite = np.isfinite(rows).all(axis=1)
    if not finite.all():
        k = int(np.argmin(finite))
        raise PositionsFileError(path, f"row {k + 1} holds a number that is not finite ({rows[k].tolist()})")
    return rows


def from_file(config, box, radii: np.ndarray) -> np.ndarray:
    """The centres (N, 3, box frame, m) in the text file ``grains.positions_file`` (three numbers a row;
    ``#`` starts a comment), checked: as many rows as spheres, every sphere inside the cavity and no two
    overlapping; a ConfigError naming the field otherwise."""
    path = config.grains.positions_file
    rows = read_positions(path, len(radii))
    n = len(radii)
    if len(rows) != n:
        raise ConfigError(POSITIONS_FILE, f"{path!r} has {len(rows)} positions for {n} spheres")
    ok = inside(box, rows, radii, 0.0, top_m(box))
    if not ok.all():
        k = int(np.argmin(ok))
        raise ConfigError(POSITIONS_FILE, f"sphere {k + 1} (row {k + 1}, at {rows[k].tolist()}) is not inside the "
                          "cavity clear of its walls")
    if n > 1:
        from scipy.spatial import cKDTree

        tree = cKDTree(rows)
        for i, j in sorted(tree.query_pairs(2.0 * float(radii.max()))):
            if np.linalg.norm(rows[i] - rows[j]) < radii[i] + radii[j]:
                raise ConfigError(POSITIONS_FILE, f"spheres {i + 1} and {j + 1} (rows {i + 1}, {j + 1}) overlap")
    return rows
