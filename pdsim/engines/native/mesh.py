"""A triangle mesh as the native kernels meet it: the triangles, which of their edges and corners
take contacts, and a grid of cells listing the triangles a sphere in each cell can reach.

A sphere touches a triangle where the triangle's closest point to its centre lies: inside the face,
on an edge or at a corner (:func:`pdsim.engines.native.kernels._closest_on_triangle`). An edge or
corner shared by several triangles takes a contact from one of them only, and none where the
triangles around it are one flat surface (there a neighbour's face takes it); otherwise a sphere
touching a ridge would be pushed once by each of its triangles. Which one, and when none, follows
LIGGGHTS 3.8's ``mesh/surface`` (``SurfaceMesh::handleSharedEdge`` and ``handleCorner``, read in its
source): a shared edge is active on the later triangle unless the two are flat (their normals within
``curvature`` of parallel, 0.256 degrees by default); a corner is active on the last triangle meeting
at it, unless two edges through it are in line or none of its edges is active.

One consequence both engines share: in a shallow valley (a polygonal cylinder seen from inside), a
sphere pressing on one face near the edge also reaches the edge of its neighbour if the neighbour
holds the edge, and is pushed by both.

The grid is built once, in the box frame, where the mesh is at rest: a cell lists every triangle whose
bounding box, grown by a sphere radius and a margin, overlaps it. A sphere does not scan its cell every
step: it keeps the list of the triangles within a radius and the margin of where its centre was (its
*reach*, built from the cell, in the mesh's order, with each one's distance), and builds it again when
its centre has moved more than the margin in the box frame, as LIGGGHTS's mesh neighbour lists are
rebuilt with a skin. Within the margin no triangle outside the reach can be touched, and a triangle
whose distance then, less the distance moved since, is a radius or more is skipped without its closest
point. A step's work per sphere so grows with the triangles near it, not with the mesh, and the
contacts are those of a scan of every triangle, summed in the same order (the mesh's).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

Mesh = namedtuple("Mesh", "triangles active origin cell dims start items margin reach reach_distance reach_count "
                   "reach_at")
"""``triangles`` (T, 3, 3) corners A, B, C in the box frame, m; ``active`` (T, 6): whether edges AB, BC,
CA and corners A, B, C take contacts; the grid's ``origin`` (3), cell size ``cell`` (3), cells per axis
``dims`` (3), and for cell c (index (ix dims[1] + iy) dims[2] + iz) the triangles
``items[start[c]:start[c+1]]``, all within reach of a sphere (a radius and the ``margin``) in the cell.
Each sphere i's reach (workspaces the kernels fill, valid for any state: a reach is a function of where it
was built): ``reach_count[i]`` triangles ``reach[i]`` (-1: more than it holds, so each step scans the
cell), their distances ``reach_distance[i]`` from ``reach_at[i]``, the box-frame centre it was built at
(NaN: never)."""

MAX_CELLS_PER_AXIS = 64
FLAT_DEG = 0.256235
"""Triangles meeting at less than this angle are one flat surface (LIGGGHTS's default ``curvature``)."""
MARGIN_RADII = 0.01
"""How far, in sphere radii, a centre moves from where its reach was built before it is built again: the
reach of a sphere on a curved wall grows as the square root of the margin, and the builds fall as the
margin; 0.005-0.01 was fastest of 0.002-0.2 for the 384-sided cylinder and the STL pocket (docs/benchmarks.md,
"Mesh cavities and grains of several sizes")."""
REACH_CAPACITY = 64
"""Most triangles a sphere's reach holds (fewer if no cell lists as many): a sphere with more in reach
scans its cell every step instead, with the same contacts."""


def empty() -> Mesh:
    """No mesh (the box's analytic walls), with the array types of a real one: one compiled kernel."""
    return Mesh(np.zeros((0, 3, 3)), np.zeros((0, 6), dtype=np.bool_), np.zeros(3), np.ones(3),
                np.ones(3, dtype=np.int64), np.zeros(2, dtype=np.int64), np.zeros(0, dtype=np.int64), 0.0,
                np.zeros((0, 1), dtype=np.int64), np.zeros((0, 1)), np.zeros(0, dtype=np.int64), np.zeros((0, 3)))


def build(triangles: np.ndarray, radius_m: float, spheres: int) -> Mesh:
    """The kernels' mesh of ``triangles`` (T, 3, 3, box frame) for ``spheres`` spheres of radius at most
    ``radius_m``."""
    # a copy, writable: a mesh cavity's triangles are shared read-only (pdsim.model.cavity), and a read-only
    # array is another type to numba, so another compilation of every kernel (a minute on 2 cores)
    t = np.array(triangles, dtype=float, order="C")
    active = _active(t)
    margin = MARGIN_RADII * radius_m
    # a little more than a reach, so that rounding never leaves a triangle in reach out of a cell
    grow = (radius_m + margin) * (1.0 + 1e-6)
    lo = t.reshape(-1, 3).min(axis=0) - grow
    hi = t.reshape(-1, 3).max(axis=0) + grow
    span = hi - lo
    # cells of about half a diameter: most cells of a bed away from the walls list no triangle
    dims = np.minimum(MAX_CELLS_PER_AXIS, np.maximum(1, np.floor(span / radius_m))).astype(np.int64)
    cell = span / dims
    first = np.floor((t.min(axis=1) - grow - lo) / cell).astype(np.int64).clip(0, dims - 1)
    last = np.floor((t.max(axis=1) + grow - lo) / cell).astype(np.int64).clip(0, dims - 1)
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
    start = np.cumsum(start)
    capacity = int(max(1, min(REACH_CAPACITY, np.diff(start).max(initial=0))))
    return Mesh(t, active, lo, cell, dims, start, np.ascontiguousarray(owners[order]), float(margin),
                np.zeros((spheres, capacity), dtype=np.int64), np.zeros((spheres, capacity)),
                np.zeros(spheres, dtype=np.int64), np.full((spheres, 3), np.nan))


def _active(t: np.ndarray) -> np.ndarray:
    """(T, 6): edges AB, BC, CA and corners A, B, C that take contacts, by LIGGGHTS's rules (see the
    module's docstring): an edge of one triangle is active; an edge two triangles share is inactive on
    both if they are one flat surface, else active on the later one only; a corner is inactive where two
    of the edges meeting at it are in line or none of them is active, else active on the last triangle
    meeting there."""
    n = len(t)
    normals = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    _, corner_id = np.unique(t.reshape(-1, 3), axis=0, return_inverse=True)
    corner_id = corner_id.reshape(n, 3)
    flat = math.cos(math.radians(FLAT_DEG))
    active = np.zeros((n, 6), dtype=np.bool_)
    edges: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for k in range(n):
        for e in range(3):
            a, b = int(corner_id[k, e]), int(corner_id[k, (e + 1) % 3])
            edges.setdefault((min(a, b), max(a, b)), []).append((k, e))
    live = set()
    for key, shared in edges.items():
        if len(shared) == 1:
            active[shared[0]] = True
        elif abs(float(normals[shared[0][0]] @ normals[shared[1][0]])) < flat:
            k, e = max(shared)
            active[k, e] = True
        else:
            continue
        live.add(key)
    position = {int(c): t[k, j] for k in range(n) for j, c in enumerate(corner_id[k])}
    meeting: dict[int, list[tuple[int, int]]] = {}
    for (a, b) in edges:
        meeting.setdefault(a, []).append((a, b))
        meeting.setdefault(b, []).append((a, b))
    last: dict[int, tuple[int, int]] = {}
    for k in range(n):
        for j in range(3):
            last[int(corner_id[k, j])] = (k, 3 + j)
    for node, around in meeting.items():
        if not any(edge in live for edge in around):
            continue
        ways = []
        for a, b in around:
            d = position[b if a == node else a] - position[node]
            ways.append(d / np.linalg.norm(d))
        ways = np.array(ways)
        cos = np.abs(ways @ ways.T)
        np.fill_diagonal(cos, 0.0)
        if (cos >= flat).any():
            continue  # two edges in line through it: a corner of no shape
        active[last[node]] = True
    return active
