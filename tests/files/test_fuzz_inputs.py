"""Damaged STL and positions files are refused with an error naming the file and what is wrong, and
nothing else comes out: the damage a disk, a transfer or a wrong file makes (cut short, bytes changed,
another kind of file, numbers that are not numbers), first as cases, then as hypothesis draws of
them from the shipped STL and a positions file. Only a :class:`~pdsim.errors.ConfigError` (exit 2) may
come out of the readers, never another exception."""

from __future__ import annotations

import itertools
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings, strategies as st

from pdsim.errors import ConfigError, MeshFileError, PositionsFileError
from pdsim.model import cavity, packing
from tests.conftest import small_config
from tests.paths import ROOT

HEX = ROOT / "campaigns" / "cavities" / "hexagonal_prism_mm.stl"
HEX_TEXT = HEX.read_bytes()
HEX_BINARY = trimesh.load_mesh(HEX).export(file_type="stl")
POSITIONS = b"# x y z, m\n0.01 0.01 0.004\n0.02 0.02 0.004\n0.015 0.015 0.012\n"
FUZZ = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
_names = itertools.count()


def _write(folder: Path, data: bytes, suffix: str) -> Path:
    # a new name each time: the cavity's cache is keyed on the file's name, time and size
    path = folder / f"f{next(_names)}{suffix}"
    path.write_bytes(data)
    return path


def _load_mesh(data: bytes):
    with tempfile.TemporaryDirectory() as folder:
        return cavity.load(str(_write(Path(folder), data, ".stl")), 0.001)


def _read_positions(data: bytes, n: int = 3):
    with tempfile.TemporaryDirectory() as folder:
        return packing.read_positions(str(_write(Path(folder), data, ".txt")), n)


def _positions_config(data: bytes, n: int = 3):
    with tempfile.TemporaryDirectory() as folder:
        path = _write(Path(folder), data, ".txt")
        return small_config(confinement="3d", particles=n, grains={"packing": "file", "positions_file": str(path)})


# -- cases ----------------------------------------------------------------------------------------------


def _hex_with(corner_text: str) -> bytes:
    return HEX_TEXT.replace(b"vertex 15.0 0.0 0.0", f"vertex {corner_text}".encode(), 1)


def _sliver() -> bytes:
    """The hexagon with one edge split near its middle and the sliver that keeps it closed: the new corner
    lies 1e-8 of the edge off it, so the sliver's area is tiny but not zero."""
    mesh = trimesh.load_mesh(HEX)
    faces, v = mesh.faces.tolist(), mesh.vertices.tolist()
    a, b, c = faces[0]
    v.append([(v[a][i] + v[b][i]) / 2.0 + 1e-8 * (v[c][i] - (v[a][i] + v[b][i]) / 2.0) for i in range(3)])
    m = len(v) - 1
    faces[0:1] = [[a, m, c], [m, b, c], [b, m, a]]
    return trimesh.Trimesh(vertices=v, faces=faces, process=False).export(file_type="stl")


def _flat() -> bytes:
    """A tetrahedron whose fourth corner lies in the plane of the other three: closed and consistently
    wound, enclosing nothing."""
    corners = [[0.0, 0.0, 0.0], [30.0, 0.0, 0.0], [0.0, 30.0, 0.0], [7.5, 7.5, 0.0]]
    faces = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
    return trimesh.Trimesh(vertices=corners, faces=faces, process=False).export(file_type="stl")


def _open() -> bytes:
    """A box without its lid: its rim's edges belong to one triangle each."""
    box = trimesh.creation.box(extents=(30.0, 30.0, 40.0))
    box.update_faces(np.arange(10))
    return box.export(file_type="stl")


@pytest.mark.parametrize("data, words", [
    (_open(), "not closed and watertight"),
    (b"", "is empty"),
    (b"   \n\n", "only blanks"),
    (HEX_BINARY[:200], "cut short"),
    (HEX_BINARY[:50], "shorter than a binary STL"),
    (bytes(range(256)) * 8, "not an STL file"),
    (HEX_TEXT[: len(HEX_TEXT) // 2], "not"),
    (_hex_with("nan 0.0 0.0"), "not a finite number"),
    (_hex_with("inf 0.0 0.0"), "not a finite number"),
    (_hex_with("1e999 0.0 0.0"), "not a finite number"),
    (_hex_with("abc 0.0 0.0"), "not a readable STL"),
    (_sliver(), "sliver"),
    (_flat(), "encloses no volume"),
])
def test_a_damaged_stl_is_refused_naming_the_file_and_the_damage(data, words):
    with pytest.raises(MeshFileError) as err:
        _load_mesh(data)
    assert "the mesh file" in str(err.value) and words in str(err.value), str(err.value)


def test_a_damaged_stl_seen_from_the_configuration_names_its_field_and_the_file(tmp_path):
    path = _write(tmp_path, HEX_BINARY[:200], ".stl")
    with pytest.raises(ConfigError) as err:
        small_config(confinement="3d", particles=10,
                     enclosure={"shape": "mesh", "mesh_file": str(path), "mesh_scale": 0.001})
    assert err.value.parameter == "enclosure.mesh_file" and str(path) in err.value.reason
    assert "cut short" in err.value.reason


@pytest.mark.parametrize("data, words", [
    (b"", "0 positions for 3 spheres"),
    (b"0.01 0.01\n0.02 0.02\n0.03 0.03\n", "2 columns"),
    (b"0.01 0.01 0.004 1\n0.02 0.02 0.004 1\n0.015 0.015 0.012 1\n", "4 columns"),
    (b"0.01 0.01 0.004\n0.02 0.02\n0.015 0.015 0.012\n", "not a table of numbers"),
    (b"0.01 0.01 nan\n0.02 0.02 0.004\n0.015 0.015 0.012\n", "row 1 holds a number that is not finite"),
    (b"0.01 0.01 0.004\n0.02 1e999 0.004\n0.015 0.015 0.012\n", "row 2"),
    (b"0.01 0.01 0.004\n0.02 0x20 0.004\n0.015 0.015 0.012\n", "not a table of numbers"),
    (bytes(range(128, 256)) * 4, "not UTF-8"),
    (b"# only a comment\n" + b"#" * (2**21), "more than"),
])
def test_a_damaged_positions_file_is_refused_naming_the_file_and_the_damage(data, words):
    with pytest.raises(ConfigError) as err:
        _positions_config(data)
    assert err.value.parameter == "grains.positions_file" and words in err.value.reason, err.value.reason


def test_a_positions_file_that_is_a_directory_is_a_positions_file_error(tmp_path):
    with pytest.raises(PositionsFileError) as err:
        packing.read_positions(str(tmp_path), 3)
    assert "directory" in str(err.value)


# -- draws ----------------------------------------------------------------------------------------------


def _damaged(base: bytes):
    """Strategies of damaged versions of ``base``: cut short, bytes changed, inserted or removed, a number
    replaced by something that is not one, or another kind of file altogether."""
    n = len(base)
    cut = st.integers(0, n - 1).map(lambda k: base[:k])
    flips = st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, 255)), min_size=1, max_size=8).map(
        lambda changes: _flip(base, changes))
    spliced = st.tuples(st.integers(0, n), st.integers(0, 64), st.binary(max_size=64)).map(
        lambda t: base[: t[0]] + t[2] + base[t[0] + t[1]:])
    words = st.sampled_from([b"nan", b"inf", b"-inf", b"1e999", b"abc", b"", b"0x1p3", b"\x00", b"1,5", b"--1"])
    number = st.tuples(st.integers(0, 200), words).map(lambda t: _replace_number(base, *t))
    other = st.one_of(st.binary(max_size=600), st.text(max_size=300).map(lambda s: s.encode("utf-8")),
                      st.just(b"solid x\n" + b"facet normal 0 0 1\n" * 40))
    return st.one_of(cut, flips, spliced, number, other)


def _flip(base: bytes, changes) -> bytes:
    data = bytearray(base)
    for where, value in changes:
        data[where] = value
    return bytes(data)


def _replace_number(base: bytes, k: int, word: bytes) -> bytes:
    import re

    numbers = list(re.finditer(rb"-?\d+(\.\d+)?(e-?\d+)?", base))
    if not numbers:
        return base
    m = numbers[k % len(numbers)]
    return base[: m.start()] + word + base[m.end():]


def _only_config_errors(read, data: bytes) -> None:
    try:
        read(data)
    except ConfigError:
        pass
    except Exception as err:  # what the test is for: nothing else may come out
        pytest.fail(f"{type(err).__name__}: {err} from {len(data)} bytes {data[:80]!r}")


@FUZZ
@given(_damaged(HEX_TEXT))
def test_a_damaged_ascii_stl_gives_a_config_error_or_a_cavity(data):
    _only_config_errors(_load_mesh, data)


@FUZZ
@given(_damaged(HEX_BINARY))
def test_a_damaged_binary_stl_gives_a_config_error_or_a_cavity(data):
    _only_config_errors(_load_mesh, data)


@FUZZ
@given(_damaged(POSITIONS))
def test_a_damaged_positions_file_gives_a_config_error_or_positions(data):
    _only_config_errors(_read_positions, data)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_damaged(POSITIONS))
def test_a_damaged_positions_file_in_a_configuration_gives_a_config_error_or_a_bed(data):
    _only_config_errors(_positions_config, data)


def test_a_cavity_that_survives_damage_is_still_a_closed_surface_of_finite_corners():
    # a change that leaves a valid STL (a digit of a corner) must give a cavity the checks accepted
    c = _load_mesh(_hex_with("15.5 0.0 0.0").replace(b"vertex 15.0 0.0 0.0", b"vertex 15.5 0.0 0.0"))
    assert np.isfinite(c.triangles).all() and math.isfinite(c.volume_m3) and c.volume_m3 > 0


@pytest.mark.parametrize("path, words", [("/dev/zero", "character device"), ("/", "directory")])
def test_a_device_or_a_directory_is_no_stl_and_no_positions_file(path, words):
    with pytest.raises(MeshFileError) as err:
        cavity.load(path, 0.001)
    assert words in str(err.value)
    with pytest.raises(PositionsFileError) as err:
        packing.read_positions(path, 3)
    assert words in str(err.value)
