"""Initial packings: the seeded random sequential placement in every enclosure, the user's positions
and their checks, and that both engines start from the same spheres."""

from __future__ import annotations


import numpy as np
import pytest

from pdsim import model
from pdsim.engines.liggghts import deck
from pdsim.engines.native import params
from pdsim.errors import ConfigError
from pdsim.model import cavity
from pdsim.run import simulate
from tests.conftest import HAVE_LIGGGHTS, small_config
from tests.paths import ROOT

HEX = ROOT / "campaigns" / "cavities" / "hexagonal_prism_mm.stl"
UNIFORM = {"law": "uniform", "min_radius_m": 0.002, "max_radius_m": 0.003, "classes": 3}
ENCLOSURES = {
    "box": {},
    "closed box": {"lid_height_m": 0.08},
    "cylinder": {"shape": "cylinder", "radius_m": 0.0205},
    "mesh": {"shape": "mesh", "mesh_file": str(HEX), "mesh_scale": 0.001},
}
ENGINES = [pytest.param("liggghts", marks=[pytest.mark.liggghts, pytest.mark.skipif(
    not HAVE_LIGGGHTS, reason="LIGGGHTS binary not installed")]), "native"]


def deposited(enclosure, n=120, **changes):
    return small_config(confinement="3d", particles=n, enclosure=enclosure,
                        grains={"packing": "deposition", **UNIFORM}, **changes)


@pytest.mark.parametrize("name", ENCLOSURES)
def test_a_deposition_places_every_sphere_inside_the_cavity_clear_of_the_others(name):
    config = deposited(ENCLOSURES[name], n=80 if name == "mesh" else 120)
    setup = model.setup(config)
    x = setup.positions_m - [0.0, 0.0, setup.drive.z0_m]
    r = setup.spheres.radii_m
    gaps = np.linalg.norm(x[:, None] - x[None], axis=2) - (r[:, None] + r[None])
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() > 0.0
    box = setup.box
    if name == "mesh":
        assert (cavity.clearance_m(box.cavity, x) >= r).all()
    elif name == "cylinder":
        assert (np.hypot(x[:, 0] - 0.0205, x[:, 1] - 0.0205) <= 0.0205 - r).all()
    else:
        assert (x[:, :2] >= r[:, None]).all() and (x[:, :2] <= np.array([box.width_x_m, box.width_y_m]) - r[:, None]).all()
    assert (x[:, 2] >= r).all()
    if name == "closed box":
        assert (x[:, 2] <= 0.08 - r).all()
    # loose: below random sequential addition's limit, far from a settled bed
    volume = (4.0 / 3.0 * np.pi * r**3).sum()
    assert volume / (box.width_x_m * box.width_y_m * (x[:, 2] + r).max()) < 0.4


def test_a_deposition_is_the_seeds_and_both_engines_start_from_it():
    a, b = model.setup(deposited({})), model.setup(deposited({}, seed=2))
    assert not np.allclose(a.positions_m, b.positions_m)
    np.testing.assert_array_equal(a.positions_m, model.setup(deposited({})).positions_m)
    native = params.build(a).positions
    text = deck.render(a)["in.pdsim"]
    rows = [line.split() for line in text.splitlines() if line.startswith("create_atoms") and " single " in line]
    from_deck = np.array([[float(v) for v in row[3:6]] for row in rows[:-1]])  # the last is the primary mass
    np.testing.assert_array_equal(native, from_deck)
    np.testing.assert_array_equal(native, a.positions_m)


def test_a_cavity_too_small_for_a_deposition_is_refused_naming_the_spheres():
    with pytest.raises(ConfigError) as err:
        deposited({"lid_height_m": 0.012}, n=200)
    assert err.value.parameter == "particles" and "do not fit" in err.value.reason


def positions_config(tmp_path, rows, n=None, **changes):
    path = tmp_path / "positions.txt"
    np.savetxt(path, np.asarray(rows, dtype=float))
    return small_config(confinement="3d", particles=len(rows) if n is None else n,
                        grains={"packing": "file", "positions_file": str(path)}, **changes)


def test_the_users_positions_are_where_both_engines_start(tmp_path):
    rows = [[0.01, 0.01, 0.004], [0.02, 0.02, 0.004], [0.015, 0.015, 0.012]]
    setup = model.setup(positions_config(tmp_path, rows))
    np.testing.assert_allclose(setup.positions_m - [0.0, 0.0, setup.drive.z0_m], rows, rtol=0, atol=1e-15)


@pytest.mark.parametrize("rows, n, words", [
    ([[0.01, 0.01, 0.004], [0.012, 0.01, 0.004]], None, "spheres 1 and 2 (rows 1, 2) overlap"),
    ([[0.01, 0.01, 0.004], [0.001, 0.02, 0.004]], None, "sphere 2 (row 2"),
    ([[0.01, 0.01, 0.002]], None, "is not inside the cavity"),
    ([[0.01, 0.01, 0.004]], 2, "1 positions for 2 spheres"),
])
def test_positions_that_overlap_lie_outside_or_miscount_are_refused_naming_the_file(tmp_path, rows, n, words):
    with pytest.raises(ConfigError) as err:
        positions_config(tmp_path, rows, n)
    assert err.value.parameter == "grains.positions_file" and words in err.value.reason


def test_positions_outside_a_mesh_cavity_are_refused(tmp_path):
    enclosure = {"shape": "mesh", "mesh_file": str(HEX), "mesh_scale": 0.001}
    with pytest.raises(ConfigError) as err:
        positions_config(tmp_path, [[0.015, 0.013, 0.02], [0.001, 0.001, 0.02]], enclosure=enclosure)
    assert err.value.parameter == "grains.positions_file" and "sphere 2" in err.value.reason


def test_a_positions_file_that_is_not_a_table_is_refused(tmp_path):
    path = tmp_path / "positions.txt"
    path.write_text("0.01 0.01\n")
    with pytest.raises(ConfigError) as err:
        small_config(confinement="3d", particles=1, grains={"packing": "file", "positions_file": str(path)})
    assert err.value.parameter == "grains.positions_file" and "columns" in err.value.reason
    with pytest.raises(ConfigError) as err:
        small_config(confinement="3d", particles=1, grains={"packing": "file"})
    assert err.value.parameter == "grains.positions_file"


@pytest.mark.engine
@pytest.mark.parametrize("engine", ENGINES)
def test_a_deposited_bed_settles_and_rests_on_the_structure(tmp_path, engine):
    config = small_config(confinement="3d", particles=60, accel_g=0.3, periods=12, transient=2, blocks=4,
                          settle_s=0.3, engine=engine, grains={"packing": "deposition", **UNIFORM})
    result = simulate(config, tmp_path)
    assert result.valid
    assert result.mean_fp_N == pytest.approx(result.weight_N, rel=0.02)
    assert result.mean_z_m == pytest.approx(result.static_z_m, rel=0.01)
