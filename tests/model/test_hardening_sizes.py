"""Sizes that would exhaust the machine are refused before anything is built: a cavity in millimetres
read as metres, an STL of 1.3 million triangles, a million size classes, a billion spheres, a drive of
a million g, a FIFO given as a file. Each runs ``pdsim`` in a process whose address space is limited
to 2 GiB (:data:`LIMIT_BYTES`): the refusals of the configuration import trimesh and scipy but not
numba and peak at about 100 MB (the millimetre STL: 0.5 s, 103 MB); ``--seeds``, refused once the
engine is chosen, imports numba too and peaks at 113 MB. So a regression is a MemoryError in the child
(exit 7), never the machine. The bounds table of docs/cli.md is read against the constants of the code."""

from __future__ import annotations

import math
import os
import re
import struct
import time
from pathlib import Path

import numpy as np
import pytest

from campaign_util import cli
from pdsim.errors import ConfigError
from tests.paths import ROOT

HEX = ROOT / "campaigns" / "cavities" / "hexagonal_prism_mm.stl"
LIMIT_BYTES = 2 * 2**30
RUN = ["run", "--confinement", "3d", "--frequency", "40", "--accel", "3", "--engine", "native", "--periods", "2",
       "--transient", "0", "--workdir", "w"]


def _limited():
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (LIMIT_BYTES, LIMIT_BYTES))


def _refused(tmp_path, *args, timeout: float = 60):
    out = cli(*args, cwd=tmp_path, preexec_fn=_limited, timeout=timeout)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr and "MemoryError" not in out.stderr
    assert not (tmp_path / "w").exists()
    return out.stderr


def _mesh(path, scale=None) -> list[str]:
    return ["--particles", "10", "--set", "enclosure.shape=mesh", "--set", f"enclosure.mesh_file={path}"] + \
        (["--set", f"enclosure.mesh_scale={scale}"] if scale is not None else [])


@pytest.mark.slow
@pytest.mark.parametrize("scale", [None, 10])
def test_the_shipped_millimetre_stl_without_its_scale_is_refused_in_seconds_naming_mesh_scale(tmp_path, scale):
    start = time.monotonic()
    err = _refused(tmp_path, *RUN, *_mesh(HEX, scale))
    assert time.monotonic() - start < 20.0
    assert "enclosure.mesh_scale" in err and "millimetres" in err and "mesh_scale = 0.001" in err


@pytest.mark.slow
def test_a_cavity_scaled_smaller_than_a_sphere_is_refused_naming_mesh_scale(tmp_path):
    err = _refused(tmp_path, *RUN, *_mesh(HEX, 1e-6))
    assert "enclosure.mesh_scale" in err and "narrower than one sphere" in err and "mesh_scale = 0.001" in err


def _binary_stl(path: Path, triangles: int) -> Path:
    corners = np.random.default_rng(1).random((triangles, 12), dtype=np.float32) * 20.0
    records = np.zeros(triangles, dtype=[("f", "<f4", (12,)), ("attr", "<u2")])
    records["f"] = corners
    with open(path, "wb") as handle:
        handle.write(b"\0" * 80 + struct.pack("<I", triangles))
        handle.write(records.tobytes())
    return path


@pytest.mark.slow
def test_an_stl_of_more_triangles_than_the_bound_is_refused_from_its_header(tmp_path):
    path = _binary_stl(tmp_path / "fine.stl", 1_300_000)
    start = time.monotonic()
    err = _refused(tmp_path, *RUN, *_mesh(path, 0.001))
    assert time.monotonic() - start < 20.0
    assert "enclosure.mesh_file" in err and "1300000 triangles" in err and "100000" in err


def test_an_ascii_stl_of_more_triangles_than_the_bound_is_refused_before_it_is_parsed(tmp_path):
    from pdsim.model.bounds import MAX_TRIANGLES

    facet = b"facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
    path = tmp_path / "fine.stl"
    path.write_bytes(b"solid fine\n" + facet * (MAX_TRIANGLES + 1) + b"endsolid fine\n")
    err = _refused(tmp_path, *RUN, *_mesh(path, 0.001))
    assert "enclosure.mesh_file" in err and f"{MAX_TRIANGLES + 1} triangles" in err


def test_a_million_size_classes_are_refused_before_any_is_built(tmp_path):
    start = time.monotonic()
    err = _refused(tmp_path, *RUN, "--set", "grains.law=uniform", "--set", "grains.min_radius_m=0.002",
                   "--set", "grains.max_radius_m=0.003", "--set", "grains.classes=1000000")
    assert time.monotonic() - start < 20.0
    assert "grains.classes" in err and "100" in err


def test_a_mixture_of_too_many_classes_is_refused_naming_it(tmp_path):
    sizes = "[" + ", ".join(f"[{0.002 + 1e-5 * k:.5f}, 0.025]" for k in range(40)) + "]"
    err = _refused(tmp_path, *RUN, "--set", f"grains.sizes={sizes}", "--set",
                   "grains.mixture=[{fraction = 0.25}, {fraction = 0.25}, {fraction = 0.5}]",
                   "--set", "grains.packing=lattice")
    assert "grains.mixture" in err and "120 classes" in err


@pytest.mark.parametrize("packing", ["deposition", "lattice"])
def test_a_billion_spheres_are_refused_before_their_arrays_are_allocated(tmp_path, packing):
    err = _refused(tmp_path, *RUN[:-2], "--workdir", "w", "--particles", "1000000000", "--set",
                   f"grains.packing={packing}")
    assert "--particles" in err and "1e+07" in err


def test_a_bed_beyond_the_budget_is_refused_before_it_is_placed(tmp_path):
    # below the bound, above what 2 GiB of address space can hold
    err = _refused(tmp_path, *RUN, "--particles", "5000000", "--box", "1", "1", "--set", "grains.packing=deposition")
    assert "--particles" in err and "address-space limit" in err


def test_a_time_series_beyond_the_budget_is_refused_before_it_is_allocated(tmp_path):
    # 5e8 samples of the drive: 37 GiB of the engine's samples alone
    err = _refused(tmp_path, "run", "--confinement", "q1d", "--frequency", "160", "--accel", "3", "--engine", "native",
                   "--samples-per-period", "10000000", "--periods", "50", "--transient", "0", "--workdir", "w")
    assert "--samples-per-period/--set periods" in err or "--samples-per-period/--periods" in err, err
    assert "time series of 500000000 samples" in err


@pytest.mark.parametrize("flag, value, words", [
    ("--accel", "1e6", "throws a sphere"),
    ("--amplitude", "1e3", "throws a sphere"),
    ("--accel", "inf", "finite"),
    ("--accel", "nan", "finite"),
])
def test_a_drive_beyond_any_damper_is_refused_naming_its_flag(tmp_path, flag, value, words):
    err = _refused(tmp_path, "run", "--confinement", "q1d", "--frequency", "160", flag, value, "--engine", "native",
                   "--periods", "2", "--transient", "0", "--workdir", "w")
    assert f"invalid {flag}" in err and words in err


def test_a_primary_moved_beyond_its_springs_stroke_is_refused(tmp_path):
    # 30 g at 2 Hz throws a sphere 28 m, within the rise bound of the 3d box; it moves the paper's primary
    # 1.9 m, more than 1000 static deflections
    err = _refused(tmp_path, *RUN[:4], "2", "--accel", "30", *RUN[7:])
    assert "invalid --accel" in err and "static deflection" in err


def test_a_box_a_kilometre_wide_is_refused_naming_box_m(tmp_path):
    err = _refused(tmp_path, *RUN, "--box", "1000", "1000")
    assert "--box" in err and "sphere diameters" in err


def test_a_cylinder_of_a_hundred_thousand_sides_is_refused_before_its_triangles_are_built(tmp_path):
    err = _refused(tmp_path, *RUN, "--set", "enclosure.shape=cylinder", "--set", "enclosure.radius_m=0.012",
                   "--set", "enclosure.cylinder_facets=100000", "--set", "enclosure.native_mesh_walls=true")
    assert "enclosure.cylinder_facets" in err and "4096" in err


@pytest.mark.slow
def test_a_billion_seeds_are_refused_before_they_are_listed(tmp_path):
    err = _refused(tmp_path, *RUN, "--seeds", "1000000000")
    assert "--seeds" in err and "100,000" in err


CAMPAIGN = """description = "x"
output = "o"
[base]
engine = "native"
confinement = "q1d"
frequency_hz = 160
[sweep]
"""


@pytest.mark.parametrize("sweep, field", [
    ("accel_g = {start = 1, stop = 3, count = 1000000000}", "sweep.accel_g.count"),
    ("accel_g = [3.0]\nseeds = 1000000000", "sweep.seeds"),
])
def test_a_campaign_range_of_a_billion_values_is_refused_before_they_are_made(tmp_path, sweep, field):
    from pdsim.campaign.spec import MAX_RUNS
    from pdsim.model.bounds import MAX_REPLICAS

    assert MAX_REPLICAS == MAX_RUNS
    (tmp_path / "c.toml").write_text(CAMPAIGN + sweep + "\n")
    out = cli("campaign", "status", "c.toml", cwd=tmp_path, preexec_fn=_limited, timeout=60)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr and "MemoryError" not in out.stderr
    assert field in out.stderr and "100,000" in out.stderr


@pytest.mark.parametrize("field", ["mesh", "positions"])
def test_a_fifo_given_as_a_file_is_refused_not_waited_on(tmp_path, field):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    args = _mesh(fifo, 0.001) if field == "mesh" else \
        ["--particles", "2", "--set", "grains.packing=file", "--set", f"grains.positions_file={fifo}"]
    err = _refused(tmp_path, *RUN, *args, timeout=30)
    name = "enclosure.mesh_file" if field == "mesh" else "grains.positions_file"
    assert name in err and "FIFO" in err


def test_a_directory_given_as_a_positions_file_is_refused(tmp_path):
    (tmp_path / "bed").mkdir()
    err = _refused(tmp_path, *RUN, "--particles", "2", "--set", "grains.packing=file", "--set",
                   "grains.positions_file=bed")
    assert "grains.positions_file" in err and "directory" in err


# -- the bounds table of docs/cli.md against the code ---------------------------------------------------


def _bounds_table() -> list[tuple[str, str, str]]:
    text = (ROOT / "docs" / "cli.md").read_text()
    section = text.split("\n## Bounds\n", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| ") and not line.startswith("| ---")]
    return [tuple(cell.strip() for cell in row.strip("|").split(" | ")) for row in rows[1:]]


def _number(text: str) -> float:
    text = text.replace(",", "").strip()
    if "^" in text:
        base, power = text.split("^")
        return float(base) ** float(power)
    if text.endswith("%"):
        return float(text[:-1].strip()) / 100.0
    return float(text)


def test_the_bounds_section_sits_just_before_the_exit_statuses():
    text = (ROOT / "docs" / "cli.md").read_text()
    headings = re.findall(r"^## (.+)$", text, flags=re.M)
    assert headings[headings.index("Bounds") + 1] == "Exit statuses"


def test_every_bound_in_the_docs_is_the_codes_and_every_bound_of_the_code_is_in_the_docs():
    from pdsim.model import bounds, budget, resources

    modules = (bounds, budget, resources)
    shown = {}
    for quantity, bound, why in _bounds_table():
        assert why, quantity
        pairs = re.findall(r"(\d[\d,.^e+-]*\s*%?)\s*(?:[a-z ]*?)\(`([A-Z_]+)`\)", bound)
        assert pairs, f"the bound of {quantity!r} names no constant: {bound!r}"
        for number, name in pairs:
            shown[name] = _number(number)
    for name, value in shown.items():
        owner = next((m for m in modules if hasattr(m, name)), None)
        assert owner is not None, f"docs/cli.md names {name}, which the code does not have"
        assert getattr(owner, name) == pytest.approx(value, rel=1e-12), name
    constants = {n for n in dir(bounds) if re.match(r"(MAX|MIN)_[A-Z_]+$", n)}
    constants |= {n for n in dir(budget) if re.match(r"(BYTES_PER|FRACTION)[A-Z_]*$", n)}
    constants |= {"BYTES_PER_SPHERE"}
    assert constants <= set(shown), f"bounds missing from docs/cli.md: {sorted(constants - set(shown))}"


# -- finite numbers, and what a long mesh says --------------------------------------------------------


def _float_fields():
    from pdsim.model.config import RunConfig
    from pdsim.model.schema import leaf_fields, takes_float

    names = [name for name, info in leaf_fields(RunConfig).items() if takes_float(info)]
    return names + ["box_m", "grains.sizes", "grains.mixture.fraction", "grains.mixture.radius_m"]


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
@pytest.mark.parametrize("name", _float_fields())
def test_every_number_of_a_configuration_must_be_finite(name, value):
    from tests.conftest import small_config

    grains = {"packing": "lattice"}
    changes: dict = {"confinement": "3d", "particles": 10, "grains": grains}
    if name == "box_m":
        changes["box_m"] = (value, 0.05)
    elif name == "grains.sizes":
        grains["sizes"] = [[0.003, 0.5], [value, 0.5]]
    elif name.startswith("grains.mixture."):
        grains["mixture"] = [{"fraction": 1.0, name.rpartition(".")[2]: value}]
    elif "." in name:
        head, _, sub = name.partition(".")
        changes[head] = {**changes.get(head, {}), sub: value}
    else:
        changes[name] = value
        if name == "amplitude_m":
            changes["accel_g"] = None
    with pytest.raises(ConfigError) as err:
        small_config(**changes)
    assert err.value.parameter.split(".")[0] == name.split(".")[0], (name, err.value)


def test_a_mesh_of_many_triangles_says_what_it_is_doing(tmp_path, capsys):
    import trimesh

    from pdsim.model import cavity

    path = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=5, radius=20.0).export(path)  # 20,480 triangles
    cavity.load(str(path), 0.001)
    err = capsys.readouterr().err
    assert "20480 triangles" in err and "reading it" in err and "checking that it is closed" in err


def test_many_sites_tested_against_a_mesh_say_how_far_the_test_has_got(monkeypatch, capsys):
    from pdsim.model import cavity

    c = cavity.load(str(HEX), 0.001)
    points = np.random.default_rng(2).random((5000, 3)) * np.array(c.extents_m)
    quiet = cavity.clearance_m(c, points)
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(cavity, "PROGRESS_POINTS", 1000)
    monkeypatch.setattr(cavity, "CHUNK_POINTS", 512)
    np.testing.assert_array_equal(cavity.clearance_m(c, points), quiet)  # chunks give the same numbers
    err = capsys.readouterr().err
    assert "sites tested against its surface" in err and "5000 of 5000 sites" in err
