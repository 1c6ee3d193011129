"""The box, open (section 2) or closed by a lid, a vertical cylinder, or a mesh cavity, and their meshes.

Coordinates are in the box frame: the inner floor spans [0, W_x] x [0, W_y]
at z = 0, the four lateral walls (or a cylinder on the box's axis) rise from
it, a lid may close them. The engines place the box at the primary mass position z(t), so a
particle at box height h is at lab height z(t) + h. Where the spheres start inside it is
:mod:`pdsim.model.placement`'s.

A configuration is taken as its own check hands it over (placing a packing, that check sizes its box
here), so, like :mod:`~pdsim.model.drive` and :mod:`~pdsim.model.timestep`, this module imports no
:mod:`~pdsim.model.config`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pdsim.model import drive


@dataclass(frozen=True)
class Box:
    """Inner size of the box, metres, and its lid if it is closed.

    ``lid_height_m``: a lid at this height above the floor from the start. ``lid_gap_m``: a lid
    placed this far above the bed's highest sphere at the end of settling (it waits at the walls'
    top, ``height_m``, until then).
    """

    width_x_m: float
    width_y_m: float
    height_m: float
    lid_height_m: float | None = None
    lid_gap_m: float | None = None
    cylinder_radius_m: float | None = None
    """A vertical cylinder of this inner radius on the box's axis instead of the four walls (the box is
    its bounding square: the floor and lid span it)."""
    cylinder_facets: int = 384
    """Sides of the cylinder's polygon in LIGGGHTS's mesh (:class:`~pdsim.model.enclosure.Enclosure`)."""
    native_mesh_walls: bool = False
    """The native engine meets the triangles of :func:`meshes` instead of its analytic walls."""
    cavity: object | None = None
    """A mesh cavity (:class:`~pdsim.model.cavity.Cavity`) instead of the floor and walls: the box is its
    bounding box, ``height_m`` its height."""

    @property
    def closed(self) -> bool:
        return self.lid_height_m is not None or self.lid_gap_m is not None


RISE_MARGIN = 16.0
"""Walls leave room for 16 times the floor's ballistic rise, i.e. a sphere launched at 4 times the
floor's peak speed: the top sphere of a 15-sphere column at 8 Hz is thrown at 2.5 times it
(q1d, 6 g: 0.45 m above the floor), so 4 (twice the speed) made such runs invalid."""


def wall_height_m(config, positions: np.ndarray) -> float:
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
    bed_top = (positions[:, 2].max() + config.max_radius_m) if len(positions) else 0.0
    rise = (accel / w) ** 2 / (2.0 * g)
    return bed_top + 2.0 * accel / w**2 + RISE_MARGIN * rise + 5.0 * (2.0 * config.max_radius_m)


def box_for(config, positions: np.ndarray) -> Box:
    """The box: walls as high as :func:`wall_height_m`, or up to a lid at a given height; a lid at a
    gap waits at the walls' top, which leaves room for the lattice under it while the bed settles."""
    wx, wy = config.box_size_m
    enclosure = config.enclosure
    lid_height, gap = enclosure.lid_height_m, enclosure.lid_gap_m
    cylinder = enclosure.radius_m if enclosure.shape == "cylinder" else None
    facets = enclosure.cylinder_facets
    cavity = enclosure.cavity()
    if cavity is not None:
        return Box(wx, wy, cavity.extents_m[2], cavity=cavity)
    as_mesh = enclosure.native_mesh_walls
    if lid_height is not None:
        return Box(wx, wy, lid_height, lid_height_m=lid_height, cylinder_radius_m=cylinder, cylinder_facets=facets,
                   native_mesh_walls=as_mesh)
    height = wall_height_m(config, positions)
    if gap is not None:
        top = (positions[:, 2].max() + config.max_radius_m) if len(positions) else 0.0
        height = max(height, top + gap + (2.0 * config.max_radius_m))
    return Box(wx, wy, height, lid_gap_m=gap, cylinder_radius_m=cylinder, cylinder_facets=facets,
               native_mesh_walls=as_mesh)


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


STRIP_MIN_ANGLE_DEG = 0.2
"""A cylinder's strips are cut into rows where a whole-height strip's triangles would have a smaller
angle: LIGGGHTS refuses a mesh with an angle below 0.057 degrees (a 384-sided cylinder of 12 mm radius
with 0.2 m walls has 0.056). 0.2 keeps 3.5 times that margin and leaves the decks LIGGGHTS accepted
as they were (the 20.5 mm cylinder at 160 Hz: 0.227); below 0.256 the deck sets a smaller curvature."""


def cylinder_triangles(box: Box) -> list:
    """The cylinder's side as ``box.cylinder_facets`` flat strips, normals pointing to the axis, each cut
    into as many rows as keep its triangles' angles above :data:`STRIP_MIN_ANGLE_DEG`. The flats are
    tangent to the cylinder (their vertices at R / cos(pi/sides)), so a sphere meeting a flat's middle
    meets the wall where it meets the analytic cylinder; at a strip's edge the polygon is
    1/cos(pi/sides) - 1 of R wider (3.3e-5 R for 384 sides)."""
    radius, h, sides = box.cylinder_radius_m, box.height_m, box.cylinder_facets
    cx, cy = box.width_x_m / 2.0, box.width_y_m / 2.0
    corner = radius / math.cos(math.pi / sides)
    width = 2.0 * corner * math.sin(math.pi / sides)
    rows = max(1, math.ceil(h * math.tan(math.radians(STRIP_MIN_ANGLE_DEG)) / width))
    out = []
    for k in range(sides):
        a0, a1 = 2.0 * math.pi * k / sides, 2.0 * math.pi * (k + 1) / sides
        p0 = (cx + corner * math.cos(a0), cy + corner * math.sin(a0))
        p1 = (cx + corner * math.cos(a1), cy + corner * math.sin(a1))
        mid = 0.5 * (a0 + a1)
        normal = (-math.cos(mid), -math.sin(mid), 0.0)
        for j in range(rows):
            z0, z1 = (0.0 if j == 0 else h * j / rows), (h if j == rows - 1 else h * (j + 1) / rows)
            out += _quad((p0[0], p0[1], z0), (p1[0], p1[1], z0), (p1[0], p1[1], z1), (p0[0], p0[1], z1), normal)
    return out


def lid_start_m(box: Box) -> float:
    """Height of the lid above the floor at the start: its own, or the walls' top until it is placed."""
    return box.lid_height_m if box.lid_height_m is not None else box.height_m


def lid_triangles(box: Box) -> list:
    """Two facets of the lid (:func:`lid_start_m`), normals pointing into the box (-z)."""
    wx, wy, h = box.width_x_m, box.width_y_m, lid_start_m(box)
    return _quad((0, 0, h), (0, wy, h), (wx, wy, h), (wx, 0, h), (0, 0, -1))


def meshes(box: Box, strict_1d: bool) -> dict[str, list]:
    """The box's meshes, name -> facets: the floor; the lateral walls unless the column is strict 1D,
    whose spheres never touch them (section 3); the lid of a closed box. A mesh cavity is one mesh,
    ``cavity``."""
    if box.cavity is not None:
        return {"cavity": box.cavity.facets()}
    out = {"floor": floor_triangles(box)}
    if not strict_1d:
        out["walls"] = wall_triangles(box) if box.cylinder_radius_m is None else cylinder_triangles(box)
    if box.closed:
        out["lid"] = lid_triangles(box)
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
