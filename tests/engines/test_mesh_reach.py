"""A sphere's reach of a mesh (its list of the triangles near it, kept while it moves less than the
margin) finds the contacts a scan of every triangle finds, summed in the same order, bit for bit:
for spheres at random, on and near the triangles, on the grid's cell boundaries, at the mesh's edges
and corners, moving in small and large steps, and when a reach overflows."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from pdsim import model
from pdsim.engines.native import kernels, mesh, params
from pdsim.model import contact
from pdsim.model.config import RunConfig

from tests.paths import ROOT

# every test calls the native engine's numba kernels (the reach, the grid, the closest points)
pytestmark = pytest.mark.engine
HEX = ROOT / "campaigns" / "cavities" / "hexagonal_prism_mm.stl"
R = 0.003


def _config(**changes) -> RunConfig:
    return RunConfig(confinement="3d", particles=40, frequency_hz=160.0, accel_g=3.0, **changes)


def _triangles(name: str) -> np.ndarray:
    if name == "hexagonal pocket":
        config = _config(enclosure={"shape": "mesh", "mesh_file": str(HEX), "mesh_scale": 0.001})
    elif name == "384-sided cylinder":
        config = _config(enclosure={"shape": "cylinder", "radius_m": 0.0205, "native_mesh_walls": True})
    else:
        # a cube's faces, edges and corners, and a bumpy ball's many small triangles at all angles
        cube = np.asarray(trimesh.creation.box(extents=(0.02, 0.02, 0.02)).triangles) + 0.01
        ball = trimesh.creation.icosphere(subdivisions=2, radius=0.008)
        bumps = ball.vertices * (1.0 + 0.15 * np.sin(7.0 * ball.vertices[:, :1] / 0.008))
        return np.concatenate([cube, bumps[ball.faces] + [0.04, 0.01, 0.01]])
    return params.build(model.setup(config)).mesh.triangles


MESHES = ("hexagonal pocket", "384-sided cylinder", "cube and bumpy ball")
CONTACT = params.contact_of(contact.wall_pair(_config()), False)


def _scan(p, v, w, m):
    """The contacts of a scan of every triangle in the mesh's order, summed as the kernel sums them
    (a triangle whose bounding box is clearly more than a radius away is skipped, to keep the test fast)."""
    sums = [0.0] * 9
    touched = []
    gap = np.maximum(m.triangles.min(axis=1) - p, 0.0) + np.maximum(p - m.triangles.max(axis=1), 0.0)
    for k in np.flatnonzero(np.linalg.norm(gap, axis=1) < R * (1.0 + 1e-6)):
        touch, *parts = kernels._triangle(k, *p, R, *v, *w, CONTACT, m)
        if touch:
            touched.append(k)
            # the kernel's order of the sums: dissipative force, force, torque
            for slot, value in zip((6, 7, 8, 0, 1, 2, 3, 4, 5), parts[6:] + parts[:6]):
                sums[slot] += value
    return touched, sums


def _points(m, rng, count):
    """Centres at random in the grid, on and near the triangles (within a reach), on the grid's cell
    boundaries, and near the mesh's corners and along its edges."""
    t = m.triangles
    lo, hi = m.origin, m.origin + m.cell * m.dims
    out = [rng.uniform(lo, hi, (count, 3))]
    k = rng.integers(len(t), size=count)
    a, b = rng.random((2, count))
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    on = t[k, 0] + a[:, None] * (t[k, 1] - t[k, 0]) + b[:, None] * (t[k, 2] - t[k, 0])
    out.append(on + rng.normal(0.0, R * 0.6, (count, 3)))
    corner = t[k, rng.integers(3, size=count)]
    out.append(corner + rng.normal(0.0, R * 0.6, (count, 3)))
    s = rng.random(count)[:, None]
    edge = t[k, 0] + s * (t[k, 1] - t[k, 0])
    out.append(edge + rng.normal(0.0, R * 0.6, (count, 3)))
    snapped = on + rng.normal(0.0, R * 0.6, (count, 3))
    axis = rng.integers(3, size=count)
    rows = np.arange(count)
    cells = np.round((snapped[rows, axis] - m.origin[axis]) / m.cell[axis])
    snapped[rows, axis] = m.origin[axis] + cells * m.cell[axis] + rng.choice([-1e-15, 0.0, 1e-15], size=count)
    out.append(snapped)
    return np.concatenate(out)


def _reach_equals_scan(m, points, rng, walk=False):
    """The kernel's contacts at each point equal the scan's, bit for bit: each point seen by a sphere of
    its own (a fresh reach), or with ``walk`` by sphere 0 walking through them (a reach kept or rebuilt)."""
    for i, p in enumerate(points):
        i = 0 if walk else i
        v, w = rng.normal(0.0, 0.1, 3), rng.normal(0.0, 30.0, 3)
        touched, sums = _scan(p, v, w, m)
        touches, *got = kernels._cavity(i, *p, R, *v, *w, CONTACT, m)
        assert touches == bool(touched)
        assert got == sums, (i, p, touched)
        count = m.reach_count[i]
        assert count == -1 or set(touched) <= set(m.reach[i, :count])


@pytest.mark.parametrize("name", MESHES)
def test_a_fresh_reach_finds_the_contacts_of_a_scan_of_every_triangle(name):
    rng = np.random.default_rng(11)
    triangles = _triangles(name)
    probe = mesh.build(triangles, R, 1)
    points = _points(probe, rng, 400)
    m = mesh.build(triangles, R, len(points))
    _reach_equals_scan(m, points, rng)
    touching = sum(bool(_scan(p, np.zeros(3), np.zeros(3), m)[0]) for p in points[::7])
    assert touching > 20  # the points do meet the mesh


@pytest.mark.parametrize("name", MESHES)
def test_a_reach_kept_while_the_sphere_moves_finds_the_contacts_of_a_scan(name):
    rng = np.random.default_rng(12)
    triangles = _triangles(name)
    m = mesh.build(triangles, R, 1)
    for start in _points(m, rng, 30):
        # steps from a tenth to three times the margin: the reach is kept, culled or rebuilt
        steps = rng.normal(0.0, 1.0, (25, 3)) * m.margin * rng.choice([0.1, 0.5, 3.0], (25, 1))
        m.reach_at[0] = np.nan  # a new sphere
        _reach_equals_scan(m, start + np.cumsum(steps, axis=0), rng, walk=True)


def test_a_reach_that_overflows_scans_its_cell_with_the_same_contacts():
    rng = np.random.default_rng(13)
    triangles = _triangles("384-sided cylinder")
    full = mesh.build(triangles, R, 1)
    points = _points(full, rng, 200)
    small = mesh.build(triangles, R, len(points))
    small = small._replace(reach=np.zeros((len(points), 1), dtype=np.int64),
                           reach_distance=np.zeros((len(points), 1)))
    _reach_equals_scan(small, points, rng)
    assert (small.reach_count == -1).sum() > 20  # the cell scan did run


def test_a_sphere_outside_the_grid_has_an_empty_reach():
    m = mesh.build(_triangles("hexagonal pocket"), R, 1)
    far = m.origin - 2.0 * R
    assert kernels._cavity(0, *far, R, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, CONTACT, m)[0] is False
    assert m.reach_count[0] == 0


def test_the_grid_lists_every_triangle_within_a_reach_of_its_cells():
    rng = np.random.default_rng(14)
    for name in MESHES:
        m = mesh.build(_triangles(name), R, 1)
        reach = R + m.margin
        for p in _points(m, rng, 200):
            c = kernels._cell_of(*p, m)
            listed = set() if c < 0 else set(m.items[m.start[c]:m.start[c + 1]])
            gap = np.maximum(m.triangles.min(axis=1) - p, 0.0) + np.maximum(p - m.triangles.max(axis=1), 0.0)
            for k in np.flatnonzero(np.linalg.norm(gap, axis=1) < reach):
                q = np.array(kernels._closest_on_triangle(*p, m.triangles, k)[:3])
                if np.linalg.norm(p - q) < reach:
                    assert k in listed, (name, k, p)
