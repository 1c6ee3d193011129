"""A triangle mesh as the native kernels meet it: the triangles, which of their edges and corners
take contacts, and a grid of cells listing the triangles a sphere in each cell can reach.

A sphere touches a triangle where the triangle's closest point to its centre lies: inside the face,
on an edge or at a corner (:func:`pdsim.engines.native.kernels._closest_on_triangle`). As in
LIGGGHTS's ``mesh/surface``, an edge or corner shared by several triangles takes a contact from one
of them only (the first in the mesh's order), and none where the triangles around it are one flat
surface (there a neighbour's face takes it); otherwise a sphere touching a ridge would be pushed
once by each of its triangles.

The grid is built once, in the box frame, where the mesh is at rest: a cell lists every triangle whose
bounding box, grown by a sphere radius, overlaps it, so a sphere whose centre is in the cell can
touch no other.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

Mesh = namedtuple("Mesh", "triangles active origin cell dims start items")
"""``triangles`` (T, 3, 3) corners A, B, C in the box frame, m; ``active`` (T, 6): whether edges AB, BC,
CA and corners A, B, C take contacts; the grid's ``origin`` (3), cell size ``cell`` (3), cells per axis
``dims`` (3), and for cell c (index (ix dims[1] + iy) dims[2] + iz) the triangles
``items[start[c]:start[c+1]]``."""

MAX_CELLS_PER_AXIS = 64
FLAT_DEG = 0.256235
"""Triangles meeting at less than this angle are one flat surface (LIGGGHTS's default ``curvature``)."""


def empty() -> Mesh:
    """No mesh (the box's analytic walls), with the array types of a real one: one compiled kernel."""
    return Mesh(np.zeros((0, 3, 3)), np.zeros((0, 6), dtype=np.bool_), np.zeros(3), np.ones(3),
                np.ones(3, dtype=np.int64), np.zeros(2, dtype=np.int64), np.zeros(0, dtype=np.int64))


def build(triangles: np.ndarray, radius_m: float) -> Mesh:
    """The kernels' mesh of ``triangles`` (T, 3, 3, box frame) for spheres of radius ``radius_m``."""
    t = np.ascontiguousarray(triangles, dtype=float)
    active = _active(t)
    lo = t.reshape(-1, 3).min(axis=0) - radius_m
    hi = t.reshape(-1, 3).max(axis=0) + radius_m
    span = hi - lo
    # cells of about half a diameter: most cells of a bed away from the walls list no triangle
    dims = np.minimum(MAX_CELLS_PER_AXIS, np.maximum(1, np.floor(span / radius_m))).astype(np.int64)
    cell = span / dims
    first = np.floor((t.min(axis=1) - radius_m - lo) / cell).astype(np.int64).clip(0, dims - 1)
    last = np.floor((t.max(axis=1) + radius_m - lo) / cell).astype(np.int64).clip(0, dims - 1)
    cells, owners = [], []
    for k in range(len(t)):
        ix, iy, iz = (np.arange(first[k, a], last[k, a] + 1) for a in range(3))
        index = ((ix[:, None, None] * dims[1] + iy[None, :, None]) * dims[2] + iz[None, None, :]).ravel()
        cells.append(index)
        owners.append(np.full(len(index), k, dtype=np.int64))
    cells = np.concatenate(cells) if cells else np.zeros(0, dtype=np.int64)
    owners = np.concatenate(owners) if owners else np.zeros(0, dtype=np.int64)
    order = np.lexsort((owners, cells))  # by cell, and within a cell in the mesh's order
    start = np.zeros(int(np.prod(dims)) + 1, dtype=np.int64)
    np.add.at(start, cells + 1, 1)
    return Mesh(t, active, lo, cell, dims, np.cumsum(start), np.ascontiguousarray(owners[order]))


def _active(t: np.ndarray) -> np.ndarray:
    """(T, 6): edges AB, BC, CA and corners A, B, C that take contacts (see the module's docstring)."""
    n = len(t)
    normals = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    _, corner_id = np.unique(t.reshape(-1, 3), axis=0, return_inverse=True)
    corner_id = corner_id.reshape(n, 3)
    flat = math.cos(math.radians(FLAT_DEG))
    active = np.ones((n, 6), dtype=np.bool_)
    edges: dict[tuple[int, int], list[tuple[int, int]]] = {}
    corners: dict[int, list[tuple[int, int]]] = {}
    for k in range(n):
        for e in range(3):
            a, b = corner_id[k, e], corner_id[k, (e + 1) % 3]
            edges.setdefault((min(a, b), max(a, b)), []).append((k, e))
            corners.setdefault(int(corner_id[k, e]), []).append((k, 3 + e))
    for shared in (*edges.values(), *corners.values()):
        around = [k for k, _ in shared]
        one_surface = all(float(normals[around[0]] @ normals[k]) >= flat for k in around)
        for rank, (k, slot) in enumerate(shared):
            active[k, slot] = rank == 0 and not (len(shared) > 1 and one_surface)
    return active
