"""The open box and the initial lattice of spheres (section 2).

Coordinates are in the box frame: the inner floor spans [0, W_x] x [0, W_y]
at z = 0, the four lateral walls rise from it. The engines place the box at
the primary mass position z(t), so a particle at box height h is at lab
height z(t) + h.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pdsim.model.config import RunConfig
from pdsim.model import drive

LATTICE_GAP = 1.05
"""Nearest-neighbour distance of the initial BCC lattice, in diameters: small, so the spheres
fall a few hundredths of a diameter and settle quickly."""

WALL_GAP = 0.01
"""Smallest initial gap between a sphere and a lateral wall, in diameters."""

JITTER = 0.01
"""Largest random shift of a lattice site, in diameters: lateral, to break the perfect vertical
alignment a narrow column would otherwise keep for ever; in strict 1D (no lateral motion) upward,
so that each seed starts the column from other heights and seeds are independent replicas."""


@dataclass(frozen=True)
class Box:
    """Inner size of the open box, metres."""

    width_x_m: float
    width_y_m: float
    height_m: float


def initial_positions(config: RunConfig) -> np.ndarray:
    """Centres (N, 3) of the spheres on a BCC lattice, lowest sites first, box frame.

    The lattice is centred on the box axis so that a column of width 1.1 d
    holds one sphere per layer; sites closer than :data:`WALL_GAP` to a wall
    are dropped. Where the body-centred sites do not fit (the 1.1 d columns
    and slot), the corner layers are stacked :data:`LATTICE_GAP` d apart
    instead of a BCC cell apart, so a column does not start with wide gaps
    that take long to close.
    """
    n = config.n_particles
    if n == 0:
        return np.zeros((0, 3))
    d = config.material.diameter_m
    r = config.material.radius_m
    wx, wy = config.box_size_m
    a = LATTICE_GAP * d * 2.0 / math.sqrt(3.0)  # BCC: nearest neighbours at a sqrt(3)/2
    lo = r + WALL_GAP * d  # nearest allowed centre to a wall
    cx, cy = wx / 2.0, wy / 2.0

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
            layers.append((offset, np.column_stack([gx.ravel(), gy.ravel()])))
    per_cell = sum(len(sites) for _, sites in layers)
    period = a if len(layers) == 2 else LATTICE_GAP * d
    cells = math.ceil(n / per_cell) + 1
    rows = []
    for c in range(cells):
        for offset, sites in layers:
            z = r + d * WALL_GAP + config.drop_height_m + (c + offset) * period
            rows.append(np.column_stack([sites, np.full(len(sites), z)]))
    points = np.vstack(rows)
    order = np.lexsort((points[:, 0], points[:, 1], points[:, 2]))
    points = points[order][:n].copy()
    rng = np.random.default_rng(config.seed)
    if not config.strict_1d:
        room = min(JITTER * d, (wx / 2.0 - lo), (wy / 2.0 - lo))
        shift = rng.uniform(-1.0, 1.0, size=(n, 2)) * room
        points[:, :2] = np.clip(points[:, :2] + shift, lo, [wx - lo, wy - lo])
    else:
        # upward only, under a fifth of the lattice's gap: no two spheres can overlap
        points[:, 2] += rng.uniform(0.0, JITTER * d, size=n)
    return points


RISE_MARGIN = 16.0
"""Walls leave room for 16 times the floor's ballistic rise, i.e. a sphere launched at 4 times the
floor's peak speed: the top sphere of a 15-sphere column at 8 Hz is thrown at 2.5 times it
(q1d, 6 g: 0.45 m above the floor), so 4 (twice the speed) made such runs invalid."""


def wall_height_m(config: RunConfig, positions: np.ndarray) -> float:
    """Height of the lateral walls: the initial bed plus room for the highest flights.

    Above the floor a sphere can reach the floor's excursion (2 A_gamma/omega^2)
    plus a ballistic rise from the floor's peak speed A_gamma/omega;
    :data:`RISE_MARGIN` times that rise and five diameters more are kept, so no
    sphere should ever leave the box. A run in which one does is reported
    invalid by the analysis.
    """
    g = config.primary.gravity_m_s2
    accel = drive.target_accel_g(config) * g
    w = config.omega_rad_s
    bed_top = (positions[:, 2].max() + config.material.radius_m) if len(positions) else 0.0
    rise = (accel / w) ** 2 / (2.0 * g)
    return bed_top + 2.0 * accel / w**2 + RISE_MARGIN * rise + 5.0 * config.material.diameter_m


def box_for(config: RunConfig, positions: np.ndarray) -> Box:
    wx, wy = config.box_size_m
    return Box(wx, wy, wall_height_m(config, positions))


def _quad(p0, p1, p2, p3, normal):
    return [(normal, (p0, p1, p2)), (normal, (p0, p2, p3))]


def floor_triangles(box: Box) -> list:
    """Two facets of the floor, normals pointing into the box (+z)."""
    wx, wy = box.width_x_m, box.width_y_m
    return _quad((0, 0, 0), (wx, 0, 0), (wx, wy, 0), (0, wy, 0), (0, 0, 1))


def wall_triangles(box: Box) -> list:
    """Eight facets of the four lateral walls, normals pointing into the box."""
    wx, wy, h = box.width_x_m, box.width_y_m, box.height_m
    return (
        _quad((0, 0, 0), (wx, 0, 0), (wx, 0, h), (0, 0, h), (0, 1, 0))
        + _quad((wx, 0, 0), (wx, wy, 0), (wx, wy, h), (wx, 0, h), (-1, 0, 0))
        + _quad((wx, wy, 0), (0, wy, 0), (0, wy, h), (wx, wy, h), (0, -1, 0))
        + _quad((0, wy, 0), (0, 0, 0), (0, 0, h), (0, wy, h), (1, 0, 0))
    )


def meshes(box: Box, strict_1d: bool) -> dict[str, list]:
    """The box's meshes, name -> facets: the floor, and the lateral walls unless the column is strict
    1D, whose spheres never touch them (section 3)."""
    out = {"floor": floor_triangles(box)}
    if not strict_1d:
        out["walls"] = wall_triangles(box)
    return out


def smallest_facet_angle_deg(facets: list) -> float:
    """The smallest interior angle of the triangles (normal, (p0, p1, p2)), degrees: LIGGGHTS refuses a
    mesh with an angle below its ``curvature`` (0.256 degrees by default), as tall walls of narrow
    boxes at low frequency have."""
    smallest = 180.0
    for _, points in facets:
        p = [np.asarray(v, dtype=float) for v in points]
        for k in range(3):
            a, b = p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]
            cos = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
            smallest = min(smallest, math.degrees(math.acos(max(-1.0, min(1.0, cos)))))
    return smallest
