"""Where the spheres start: the initial BCC lattice (its numbers are :mod:`pdsim.model.lattice`'s), or
another packing (:mod:`pdsim.model.packing`), and which class each sphere is.

The configuration's own check places the spheres (a mesh cavity, a lid or a packing may not hold
them), so a configuration is taken here as that check hands it over: like
:mod:`~pdsim.model.drive` and :mod:`~pdsim.model.timestep`, this module imports no
:mod:`~pdsim.model.config`.
"""

from __future__ import annotations

import math

import numpy as np

from pdsim.errors import ConfigError
from pdsim.model import geometry
from pdsim.model.lattice import JITTER, LATTICE_GAP, WALL_GAP, cell_m

_PLACED: dict[str, np.ndarray] = {}


def initial_positions(config) -> np.ndarray:
    """:func:`_initial_positions`, computed once per configuration and state of the files it names (a
    mesh cavity's placement takes seconds, and validating a configuration computes it too); a copy."""
    key = config.model_dump_json() + repr(_file_states(config))
    if key not in _PLACED:
        if len(_PLACED) >= 16:
            _PLACED.pop(next(iter(_PLACED)))
        _PLACED[key] = _initial_positions(config)
    return _PLACED[key].copy()


def _file_states(config) -> tuple:
    import os

    out = []
    for path in (config.enclosure.mesh_file, config.grains.positions_file):
        try:
            stat = os.stat(path) if path else None
            out.append(None if stat is None else (stat.st_mtime_ns, stat.st_size))
        except OSError:
            out.append("missing")
    return tuple(out)


def _initial_positions(config) -> np.ndarray:
    """Centres (N, 3) of the spheres on a BCC lattice, lowest sites first, box frame, each shifted
    by a seeded jitter (:data:`JITTER`); under a lid lower than the lattice's top, its layers are
    closed up to fit (:func:`_squeeze`); in a cylinder, a site the jitter pushed out is brought back.
    Or another packing (``grains.packing``): a random sequential placement, or the user's positions
    (:mod:`pdsim.model.packing`)."""
    if config.grains.packing != "lattice":
        from pdsim.model import packing

        box = geometry.box_for(config, np.zeros((0, 3)))  # the cavity's shape and any lid: the height is the bed's
        radii = sphere_radii(config)
        if config.grains.packing == "file":
            from pdsim.errors import DamagedFile

            try:
                return packing.from_file(config, box, radii)
            except DamagedFile as err:  # the field the file was given in, and the file
                raise ConfigError(packing.POSITIONS_FILE, str(err)) from None
        return packing.deposition(config, box, radii)
    points = lattice_sites(config)
    n = len(points)
    if n == 0:
        return points
    d = (2.0 * config.max_radius_m)
    r = config.max_radius_m
    wx, wy = config.box_size_m
    lo = r + WALL_GAP * d
    lid = config.enclosure.lid_height_m
    squeezed = lid is not None and _squeeze(config, points, lid)
    rng = np.random.default_rng(config.seed)
    if not config.strict_1d:
        room = min(JITTER * d, (wx / 2.0 - lo), (wy / 2.0 - lo))
        shift = rng.uniform(-1.0, 1.0, size=(n, 2)) * room
        if config.enclosure.shape != "mesh":
            points[:, :2] = np.clip(points[:, :2] + shift, lo, [wx - lo, wy - lo])
        cavity = config.enclosure.cavity()
        if cavity is not None:
            # a site the jitter took too near the mesh goes back where it was
            moved = points.copy()
            moved[:, :2] += shift
            ok = _clear(cavity, moved, lo)
            points[ok] = moved[ok]
        elif config.enclosure.shape == "cylinder":
            # back inside the cylinder by what the jitter pushed a site out
            axis = np.array([wx / 2.0, wy / 2.0])
            off = points[:, :2] - axis
            rho = np.sqrt((off**2).sum(axis=1))
            most = config.enclosure.radius_m - lo
            points[:, :2] = axis + off * np.minimum(1.0, most / np.maximum(rho, 1e-300))[:, None]
    elif not squeezed:
        # upward only, under a fifth of the lattice's gap: no two spheres can overlap
        points[:, 2] += rng.uniform(0.0, JITTER * d, size=n)
    if squeezed:
        closest = closest_distance_m(points)
        if closest < d:
            raise ConfigError(LID_HEIGHT, f"the lid at {lid:.4g} m above the floor is too low for {n} spheres: "
                              f"their lattice closed up to fit under it would overlap (closest centres "
                              f"{closest / d:.4f} diameters apart)")
    return points


def lattice_sites(config) -> np.ndarray:
    """The sites (N, 3) of :func:`initial_positions` before the jitter, lowest first, box frame.

    The lattice is centred on the box axis so that a column of width 1.1 d
    holds one sphere per layer; sites closer than :data:`WALL_GAP` to a wall
    (a cylinder's too) are dropped. Where the body-centred sites do not fit (the 1.1 d columns
    and slot), the corner layers are stacked :data:`LATTICE_GAP` d apart
    instead of a BCC cell apart, so a column does not start with wide gaps
    that take long to close.
    """
    n = config.n_particles
    if n == 0:
        return np.zeros((0, 3))
    d = (2.0 * config.max_radius_m)
    r = config.max_radius_m
    wx, wy = config.box_size_m
    a = cell_m(d)  # BCC: nearest neighbours at a sqrt(3)/2
    lo = r + WALL_GAP * d  # nearest allowed centre to a wall
    cx, cy = wx / 2.0, wy / 2.0
    radius = config.enclosure.radius_m if config.enclosure.shape == "cylinder" else None

    def axis_sites(centre: float, width: float, offset: float) -> np.ndarray:
        half = width / 2.0 - lo
        k = math.floor(half / a + 0.5) + 1
        s = centre + (np.arange(-k, k + 1) + offset) * a
        return s[np.abs(s - centre) <= half + 1e-12]

    layers = []
    for offset in (0.0, 0.5):
        xs, ys = axis_sites(cx, wx, offset), axis_sites(cy, wy, offset)
        if xs.size and ys.size:
            gx, gy = np.meshgrid(xs, ys, indexing="ij")
            sites = np.column_stack([gx.ravel(), gy.ravel()])
            if radius is not None:
                # a cylinder's lattice: the sites of its bounding square inside it
                sites = sites[((sites - (cx, cy)) ** 2).sum(axis=1) <= (radius - lo) ** 2 + 1e-18]
            if len(sites):
                layers.append((offset, sites))
    per_cell = sum(len(sites) for _, sites in layers)
    period = a if len(layers) == 2 else LATTICE_GAP * d
    cavity = config.enclosure.cavity()
    # a mesh cavity's lattice fills its bounding box, and keeps the sites inside it
    cells = math.ceil(n / per_cell) + 1 if cavity is None else math.ceil(cavity.extents_m[2] / period) + 1
    from pdsim.model import budget

    budget.check(budget.lattice_bytes(per_cell * cells), "particles" if cavity is None else "enclosure.mesh_scale",
                 f"the initial lattice of {per_cell * cells} sites", "fewer spheres, or a smaller cavity")
    rows = []
    for c in range(cells):
        for offset, sites in layers:
            z = r + d * WALL_GAP + config.drop_height_m + (c + offset) * period
            rows.append(np.column_stack([sites, np.full(len(sites), z)]))
    points = np.vstack(rows)
    if cavity is not None:
        points = points[_clear(cavity, points, lo)]
        if len(points) < n:
            raise ConfigError("particles", f"the cavity of {MESH_FILE} ({cavity.source!r}) holds {len(points)} "
                              f"spheres on the initial lattice, fewer than the {n} asked for")
    order = np.lexsort((points[:, 0], points[:, 1], points[:, 2]))
    return points[order][:n].copy()


MESH_FILE = "enclosure.mesh_file"


def _clear(cavity, points: np.ndarray, clearance_m: float) -> np.ndarray:
    """Which of ``points`` lie inside the mesh cavity at least ``clearance_m`` from its surface."""
    from pdsim.model.cavity import clearance_m as distance

    return distance(cavity, points) >= clearance_m


LID_HEIGHT = "enclosure.lid_height_m"


def _squeeze(config, sites: np.ndarray, lid_m: float) -> bool:
    """Closes the lattice ``sites`` up in place if the lid is lower than their top (with room for the
    jitter): their heights spread evenly from the floor to the lid, the lowest and highest spheres
    touching them (a lid at the bed's top clamps it; a closed-up strict 1D column has no room for the
    jitter). Returns whether it did; a ConfigError naming the lid if not one layer fits."""
    d = (2.0 * config.max_radius_m)
    r = config.max_radius_m
    low, high = float(sites[:, 2].min()), float(sites[:, 2].max())
    room = JITTER * d if config.strict_1d else 0.0
    if high + room <= lid_m - r - WALL_GAP * d:
        return False
    if lid_m < d:
        raise ConfigError(LID_HEIGHT, f"the lid at {lid_m:.4g} m above the floor leaves no room for a sphere "
                          f"(diameter {d:.4g} m)")
    sites[:, 2] = r if high == low else r + (sites[:, 2] - low) * ((lid_m - d) / (high - low))
    return True


def closest_distance_m(points: np.ndarray) -> float:
    """The smallest distance between two of ``points`` (inf for fewer than two)."""
    if len(points) < 2:
        return math.inf
    from scipy.spatial import cKDTree  # the field's standard neighbour search; only a lid needs it here

    distances, _ = cKDTree(points).query(points, k=2)
    return float(distances[:, 1].min())


def sphere_kinds(config) -> np.ndarray:
    """The class of each sphere (N,) of several classes (:attr:`RunConfig.class_counts` of each), in an
    order drawn with the run's seed (a stream of its own: the lattice's jitter is the same as without)."""
    kinds = np.repeat(np.arange(len(config.class_counts)), config.class_counts)
    np.random.default_rng([config.seed, 2]).shuffle(kinds)
    return kinds


def sphere_radii(config) -> np.ndarray:
    """Each sphere's radius (N,): its class's (:func:`sphere_kinds`), or the material's."""
    if not (config.grains.polydisperse or config.grains.mixed):
        return np.full(config.n_particles, config.material.radius_m)
    return np.array([c.radius_m for c in config.grain_classes])[sphere_kinds(config)]
