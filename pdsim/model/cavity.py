"""A cavity given as a closed triangle mesh (an STL file): ``enclosure.shape = "mesh"``.

A damper cast or machined into a structure is not a box. The user's STL file is read and checked
with trimesh, the field's well-kept mesh library (it reads ASCII and binary STL, merges the
vertices the format repeats, and tells whether a surface is closed, watertight and consistently
wound): a cavity that is not a closed surface has no inside to hold the spheres, and is refused.

Placement: the file's axes are the box frame's (z up, gravity along -z), or turned by a quarter
turn so that its axis ``mesh_up`` points up; its lengths are times ``mesh_scale`` (0.001 for a file
in millimetres); the mesh is moved so that its bounding box starts at the box frame's origin, so the cavity's lowest point is the floor's height, z = 0, and the box
of :mod:`pdsim.model.geometry` is the cavity's bounding box.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from pdsim.errors import ConfigError

MESH_FILE = "enclosure.mesh_file"


@dataclass(frozen=True)
class Cavity:
    """The cavity's triangles in the box frame, metres: ``triangles[k]`` holds triangle k's three
    corners (T, 3, 3), wound so that their normals point into the cavity."""

    triangles: np.ndarray = field(compare=False, repr=False)
    source: str
    """The file it was read from, as given."""

    @property
    def extents_m(self) -> tuple[float, float, float]:
        """The bounding box's size (x, y, z)."""
        span = self.triangles.reshape(-1, 3).max(axis=0)
        return float(span[0]), float(span[1]), float(span[2])

    @property
    def volume_m3(self) -> float:
        """The enclosed volume (divergence theorem over the inward-wound triangles)."""
        a, b, c = self.triangles[:, 0], self.triangles[:, 1], self.triangles[:, 2]
        return float(-np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)

    def facets(self) -> list:
        """The triangles as (normal, (p0, p1, p2)) with inward unit normals, as the box's meshes."""
        a, b, c = self.triangles[:, 0], self.triangles[:, 1], self.triangles[:, 2]
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n, axis=1)[:, None]
        return [(tuple(map(float, n[k])), tuple(tuple(map(float, p)) for p in self.triangles[k]))
                for k in range(len(n))]


UP = {"z": ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
      "y": ((1, 0, 0), (0, 0, -1), (0, 1, 0)),   # a quarter turn about x: the file's y to z
      "x": ((0, 0, -1), (0, 1, 0), (1, 0, 0))}   # a quarter turn about y: the file's x to z
"""Rotations (rows: the box frame's x, y, z in the file's axes) that bring the file's up axis to z."""


def load(path: str, scale: float, up: str = "z") -> Cavity:
    """The cavity of the STL file ``path`` (relative to the current directory) at ``scale`` metres per
    file unit, turned so that its axis ``up`` points up (z); a ConfigError naming ``enclosure.mesh_file`` if it cannot be read or is not a closed,
    watertight, consistently wound surface."""
    resolved = Path(path).expanduser()
    try:
        stat = resolved.stat()
    except OSError as err:
        raise ConfigError(MESH_FILE, f"cannot read {str(path)!r}: {err.strerror or err}") from None
    if not resolved.is_file():
        raise ConfigError(MESH_FILE, f"{str(path)!r} is not a file")
    return _load(str(resolved), stat.st_mtime_ns, stat.st_size, float(scale), str(path), up)


@lru_cache(maxsize=8)
def _load(resolved: str, mtime_ns: int, size: int, scale: float, given: str, up: str) -> Cavity:
    # keyed on the file's time and size too: a file edited between two runs is read again
    import trimesh  # heavy, and only a mesh cavity needs it

    try:
        mesh = trimesh.load_mesh(resolved, file_type="stl", process=True)
    except Exception as err:  # trimesh raises many kinds for a damaged file
        raise ConfigError(MESH_FILE, f"{given!r} is not a readable STL file ({type(err).__name__}: {err})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) < 4:
        raise ConfigError(MESH_FILE, f"{given!r} holds no closed surface (no STL triangles, or fewer than 4)")
    if not mesh.is_watertight:
        raise ConfigError(MESH_FILE, f"{given!r} is not closed and watertight: some edges belong to one "
                          "triangle, or to more than two, so the surface has a hole and no inside to hold "
                          "the spheres (an open box needs enclosure.shape = \"box\")")
    if not mesh.is_winding_consistent:
        raise ConfigError(MESH_FILE, f"{given!r} is not consistently wound: neighbouring triangles' "
                          "normals point to opposite sides")
    if (mesh.area_faces <= 0).any():
        raise ConfigError(MESH_FILE, f"{given!r} has triangles of zero area")
    corners = np.asarray(mesh.triangles, dtype=float) @ np.array(UP[up], dtype=float).T * scale
    if mesh.volume > 0:
        # the file's normals point out of its solid, which is the cavity: turn them inwards
        corners = corners[:, ::-1, :]
    corners = corners - corners.reshape(-1, 3).min(axis=0)
    corners.setflags(write=False)
    return Cavity(triangles=corners, source=given)


def clearance_m(cavity: Cavity, points: np.ndarray) -> np.ndarray:
    """For each point (N, 3, box frame), its distance to the cavity's surface, positive inside and
    negative outside (trimesh's signed distance)."""
    import trimesh
    from trimesh import proximity

    if not len(points):
        return np.zeros(0)
    t = cavity.triangles
    n = len(t)
    # wound outwards again, as trimesh expects a solid
    mesh = trimesh.Trimesh(vertices=t.reshape(-1, 3), faces=np.arange(3 * n).reshape(n, 3)[:, ::-1], process=True)
    return np.asarray(proximity.signed_distance(mesh, np.asarray(points, dtype=float)))
