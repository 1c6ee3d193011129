"""A cavity from an STL file: reading and checking it, its lattice, its deck, the native engine's
triangle-mesh contact (closest point, which edges and corners take contacts, the Hertz push) and bad
input. Runs of both engines in a cavity are in test_enclosure_physics.py."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh

from pdsim import model
from pdsim.cli.main import main
from pdsim.engines.liggghts import deck
from pdsim.engines.native import kernels, mesh, params
from pdsim.errors import ConfigError
from pdsim.model import cavity, contact
from tests.conftest import small_config
from tests.paths import ROOT

HEX = ROOT / "campaigns" / "cavities" / "hexagonal_prism_mm.stl"
D = 0.006


def hex_enclosure(**more) -> dict:
    return {"shape": "mesh", "mesh_file": str(HEX), "mesh_scale": 0.001, **more}


def hex_config(**changes):
    return small_config(**{"confinement": "3d", "particles": 40, "enclosure": hex_enclosure(), **changes})


def test_a_cavity_in_millimetres_is_scaled_and_moved_to_the_box_frame_with_inward_normals():
    c = cavity.load(str(HEX), 0.001)
    # the hexagon's corners at 15 mm: 30 mm across its corners, 26 mm across its flats, 40 mm tall
    np.testing.assert_allclose(c.extents_m, (0.030, 0.015 * math.sqrt(3.0), 0.040), rtol=1e-12)
    assert c.triangles.reshape(-1, 3).min(axis=0) == pytest.approx((0.0, 0.0, 0.0), abs=1e-15)
    assert c.volume_m3 == pytest.approx(1.5 * math.sqrt(3.0) * 0.015**2 * 0.040, rel=1e-12)
    centre = np.array(c.extents_m) / 2.0
    for normal, corners in c.facets():
        # every normal points from its triangle towards the inside
        assert np.dot(normal, centre - np.mean(corners, axis=0)) > 0.0


def test_a_binary_stl_reads_as_the_same_cavity(tmp_path):
    binary = tmp_path / "hex.stl"
    trimesh.load_mesh(HEX).export(binary, file_type="stl")
    a, b = cavity.load(str(HEX), 0.001), cavity.load(str(binary), 0.001)
    assert a.volume_m3 == pytest.approx(b.volume_m3, rel=1e-6)  # binary STL holds 32-bit floats


def test_the_lattice_in_a_cavity_lies_inside_it_clear_of_its_walls():
    config = hex_config(particles=45)
    x = model.setup(config).positions_m - [0.0, 0.0, model.setup(config).drive.z0_m]
    clear = cavity.clearance_m(config.enclosure.cavity(), x)
    assert len(x) == 45 and clear.min() >= config.material.radius_m
    assert np.sort(np.linalg.norm(x[:, None] - x[None], axis=2), axis=1)[:, 1].min() >= D


def test_a_cavitys_deck_has_one_mesh_its_stl_coupled_like_the_floor():
    files = deck.render(model.setup(hex_config()))
    text = files["in.pdsim"]
    assert set(files) == {"in.pdsim", "cavity.stl"}
    assert "fix             cavity all mesh/surface/stress file cavity.stl" in text
    assert "f_cavity[3]" in text and "move/mesh mesh cavity" in text
    assert "f_floor" not in text and "mesh floor" not in text and "floor.stl" not in text
    assert files["cavity.stl"].count("facet normal") == 24


OPEN_BOX = trimesh.creation.box(extents=(30.0, 30.0, 40.0))


@pytest.mark.parametrize("damage, words", [
    ("open", "not closed and watertight"),
    ("missing", "cannot read"),
    ("garbage", "no closed surface"),
])
def test_a_cavity_that_is_not_a_closed_surface_is_refused_naming_its_file(tmp_path, damage, words):
    path = tmp_path / "cavity.stl"
    if damage == "open":
        box = OPEN_BOX.copy()
        box.update_faces(np.arange(10))  # the lid's two triangles gone: an open box
        box.export(path)
    elif damage == "garbage":
        path.write_text("solid nothing\nendsolid nothing\n")
    with pytest.raises(ConfigError) as err:
        hex_config(enclosure=hex_enclosure(mesh_file=str(path)))
    assert err.value.parameter == "enclosure.mesh_file" and words in err.value.reason


@pytest.mark.parametrize("changes, field, words", [
    ({"particles": 400}, "particles", "holds"),
    ({"enclosure": hex_enclosure(lid_gap_m=0.01)}, "enclosure.lid_gap_m", "closed by its own surface"),
    ({"enclosure": {"shape": "mesh"}}, "enclosure.mesh_file", "needs its STL file"),
    ({"enclosure": {"mesh_file": str(HEX)}}, "enclosure.mesh_file", "shape"),
    ({"box_m": (0.03, 0.03)}, "box_m", "STL"),
    ({"confinement": "1d", "particles": 5}, "enclosure.shape", "strict 1D"),
    ({"enclosure": hex_enclosure(native_mesh_walls=True)}, "enclosure.native_mesh_walls", "already"),
    ({"enclosure": {"native_mesh_walls": True, "lid_gap_m": 0.01}}, "enclosure.native_mesh_walls", "lid_height_m"),
    ({"confinement": "1d", "particles": 5, "enclosure": {"native_mesh_walls": True}},
     "enclosure.native_mesh_walls", "strict 1D"),
])
def test_a_bad_cavity_is_refused_naming_its_field(changes, field, words):
    with pytest.raises(ConfigError) as err:
        hex_config(**changes)
    assert err.value.parameter == field and words in err.value.reason


def test_the_command_line_refuses_a_leaky_cavity_before_anything_runs(tmp_path, capsys):
    leaky = tmp_path / "leaky.stl"
    box = OPEN_BOX.copy()
    box.update_faces(np.arange(11))
    box.export(leaky)
    code = main(["run", "--confinement", "3d", "--particles", "10", "--frequency", "40", "--accel", "3",
                 "--engine", "native", "--set", "enclosure.shape=mesh", "--set", f"enclosure.mesh_file={leaky}",
                 "--workdir", str(tmp_path / "run")])
    assert code == 2
    err = capsys.readouterr().err
    assert "enclosure.mesh_file" in err and "watertight" in err and "Traceback" not in err
    assert not (tmp_path / "run").exists()


# -- the native engine's triangle contact ------------------------------------------------------------

TRIANGLE = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])


@pytest.mark.engine
def test_the_closest_point_on_a_triangle_is_the_nearest_of_a_dense_sampling_of_it():
    rng = np.random.default_rng(4)
    t = np.array([[[0.1, -0.2, 0.3], [1.2, 0.1, -0.1], [0.3, 0.9, 0.2]]])
    a, b = rng.random((2, 40000))
    keep = a + b <= 1.0
    samples = t[0, 0] + a[keep, None] * (t[0, 1] - t[0, 0]) + b[keep, None] * (t[0, 2] - t[0, 0])
    regions = set()
    for p in rng.uniform(-1.0, 2.0, size=(300, 3)):
        *q, where = kernels._closest_on_triangle(p[0], p[1], p[2], t, 0)
        regions.add(where)
        best = np.linalg.norm(samples - p, axis=1).min()
        assert np.linalg.norm(p - q) <= best + 1e-12
        assert np.linalg.norm(p - q) >= best - 0.02  # the sampling's resolution
    assert regions == set(range(7))  # every face, edge and corner region was met


def test_a_cubes_edges_and_corners_take_contacts_once_its_diagonals_none():
    cube = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    t = np.asarray(cube.triangles)
    active = mesh._active(t)
    # 12 triangles: 18 distinct edges (12 of the cube, 6 face diagonals), 8 corners
    assert active[:, :3].sum() == 12 and active[:, 3:].sum() == 8
    for k, e in zip(*np.nonzero(active[:, :3])):
        a, b = t[k, e], t[k, (e + 1) % 3]
        assert np.count_nonzero(a != b) == 1  # an edge of the cube, not a diagonal


def touch(triangles: np.ndarray, centre, config) -> np.ndarray:
    """The force of the mesh ``triangles`` on one sphere at rest at ``centre`` (box frame)."""
    r = config.material.radius_m
    m = mesh.build(triangles, r, 1)
    pw = params.contact_of(contact.wall_pair(config), config.limit_force)
    touches, *force = kernels._cavity(0, *centre, r, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, pw, m)
    assert touches
    return np.array(force)


@pytest.mark.engine
@pytest.mark.parametrize("where", ["face", "ridge", "corner"])
def test_a_mesh_pushes_a_resting_overlap_back_once_with_the_hertz_force(where):
    # a sphere pressed 1 um into the middle of a face, onto the ridge between two faces, or onto a
    # pyramid's apex: one Hertz contact each, along the normal from the closest point, however many
    # triangles share that point
    config = hex_config()
    r, overlap = config.material.radius_m, 1e-6
    push = contact.wall_pair(config).k_n_N_m32 * overlap**1.5
    L = 0.02
    if where == "face":
        triangles = np.array([[[0, 0, 0], [L, 0, 0], [L, L, 0]], [[0, 0, 0], [L, L, 0], [0, L, 0]]], dtype=float)
        centre, normal = (0.3 * L, 0.6 * L, r - overlap), (0.0, 0.0, 1.0)
    elif where == "ridge":
        # a roof: two faces meeting at 90 degrees along y at x = L/2, z = L/2
        top, h = L / 2, L / 2
        triangles = np.array([[[0, 0, 0], [top, 0, h], [top, L, h]], [[0, 0, 0], [top, L, h], [0, L, 0]],
                              [[top, 0, h], [L, 0, 0], [L, L, 0]], [[top, 0, h], [L, L, 0], [top, L, h]]], dtype=float)
        centre, normal = (top, 0.4 * L, h + r - overlap), (0.0, 0.0, 1.0)
    else:
        apex = (L / 2, L / 2, L / 2)
        base = [(0, 0, 0), (L, 0, 0), (L, L, 0), (0, L, 0)]
        triangles = np.array([[base[k], base[(k + 1) % 4], apex] for k in range(4)], dtype=float)
        centre, normal = (L / 2, L / 2, L / 2 + r - overlap), (0.0, 0.0, 1.0)
    force = touch(triangles, centre, config)
    np.testing.assert_allclose(force[:3], push * np.array(normal), rtol=1e-6, atol=1e-9 * push)
    assert not force[3:].any()


def test_a_mesh_cavity_is_part_of_the_native_runs_key():
    problem = params.build(model.setup(hex_config()))
    assert len(problem.mesh.triangles) == 24
    moved = params.build(model.setup(hex_config(enclosure=hex_enclosure(mesh_scale=0.00101))))
    total = model.setup(hex_config()).time.total_steps
    assert params.digest(problem, total) != params.digest(moved, total)


def test_the_box_as_a_mesh_is_the_liggghts_triangles_in_one_mesh():
    config = small_config(confinement="3d", enclosure={"native_mesh_walls": True})
    problem = params.build(model.setup(config))
    assert len(problem.mesh.triangles) == 10  # floor and four walls, two triangles each
    assert params.build(model.setup(small_config(confinement="3d"))).mesh.triangles.shape == (0, 3, 3)


def _grid_is_complete(m, radius):
    # every point within a radius of a triangle finds it in its cell
    rng = np.random.default_rng(1)
    for k, tri in enumerate(m.triangles):
        for a, b in itertools.product(np.linspace(0, 1, 5), repeat=2):
            if a + b > 1:
                continue
            p = tri[0] + a * (tri[1] - tri[0]) + b * (tri[2] - tri[0]) + rng.uniform(-radius, radius, 3) / 2
            cell = np.floor((p - m.origin) / m.cell).astype(int)
            c = (cell[0] * m.dims[1] + cell[1]) * m.dims[2] + cell[2]
            assert k in m.items[m.start[c]:m.start[c + 1]]


def test_the_grid_of_a_cavity_lists_every_triangle_a_sphere_can_reach():
    config = hex_config()
    m = params.build(model.setup(config)).mesh
    _grid_is_complete(m, config.material.radius_m)


def test_a_runs_key_holds_its_cavitys_content_not_its_path(tmp_path):
    import shutil

    from pdsim.campaign import keys

    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        shutil.copy(HEX, tmp_path / folder / "pocket.stl")
    here, there = (hex_config(enclosure=hex_enclosure(mesh_file=str(tmp_path / f / "pocket.stl"))) for f in "ab")
    assert keys.run_key(keys.state_point(here, run_programs=False)) == keys.run_key(
        keys.state_point(there, run_programs=False))
    assert keys.point_key(here) == keys.point_key(there)
    bigger = trimesh.load_mesh(HEX)
    bigger.apply_scale(1.01)
    bigger.export(tmp_path / "b" / "pocket.stl", file_type="stl_ascii")
    changed = hex_config(enclosure=hex_enclosure(mesh_file=str(tmp_path / "b" / "pocket.stl")))
    assert keys.point_key(here) != keys.point_key(changed)


def test_a_cavity_file_named_in_a_configuration_file_is_relative_to_it(tmp_path):
    from pdsim.model.config import RunConfig

    folder = tmp_path / "damper"
    folder.mkdir()
    (folder / "pocket.stl").write_bytes(HEX.read_bytes())
    (folder / "run.toml").write_text('confinement = "3d"\nparticles = 10\nfrequency_hz = 40.0\naccel_g = 3.0\n'
                                     '[enclosure]\nshape = "mesh"\nmesh_file = "pocket.stl"\nmesh_scale = 0.001\n')
    config = RunConfig.from_toml(folder / "run.toml")
    assert Path(config.enclosure.mesh_file) == (folder / "pocket.stl").resolve()


@pytest.mark.parametrize("up, turn", [("y", [[1, 0, 0], [0, 0, 1], [0, -1, 0]]), ("x", [[0, 0, 1], [0, 1, 0], [-1, 0, 0]])])
def test_a_file_whose_up_axis_is_not_z_is_turned_upright(tmp_path, up, turn):
    lying = trimesh.load_mesh(HEX)
    matrix = np.eye(4)
    matrix[:3, :3] = turn  # the pocket's axis (z) laid along the file's `up` axis
    lying.apply_transform(matrix)
    lying.export(tmp_path / "lying.stl", file_type="stl_ascii")
    upright = cavity.load(str(HEX), 0.001)
    turned = cavity.load(str(tmp_path / "lying.stl"), 0.001, up)
    np.testing.assert_allclose(turned.extents_m, upright.extents_m, rtol=1e-12)
    assert turned.volume_m3 == pytest.approx(upright.volume_m3, rel=1e-12)
    with pytest.raises(ConfigError) as err:
        hex_config(enclosure=hex_enclosure(mesh_up="w"))
    assert err.value.parameter == "enclosure.mesh_up"
