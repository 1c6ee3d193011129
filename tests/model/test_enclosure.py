"""The closed box: its fields, the lattice under a lid, the deck and the kernel parameters, bad input.

The physics of the lid, with the real LIGGGHTS binary and the native engine, is in
test_enclosure_physics.py.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from pdsim import model
from pdsim.campaign import keys
from pdsim.cli.main import main
from pdsim.engines.liggghts import deck
from pdsim.engines.native import params
from pdsim.errors import ConfigError
from pdsim.model import geometry, placement
from tests.conftest import small_config

D = 0.006  # the default sphere diameter, m


def test_an_open_box_has_no_enclosure_in_its_state_so_every_earlier_run_keeps_its_key():
    config = small_config()
    assert "enclosure" not in config.to_dict()
    closed = small_config(enclosure={"lid_gap_m": 2 * D})
    assert closed.to_dict()["enclosure"] == {"shape": "box", "radius_m": None, "lid_height_m": None,
                                             "lid_gap_m": 2 * D}
    assert keys.point_key(config) != keys.point_key(closed)
    # the native kernels' arguments hash as before while the lid is unset
    problem = params.build(model.setup(config))
    assert problem.walls.lid == 0.0 and problem.walls.lid_gap == 0.0
    assert "lid" not in deck.render(model.setup(config))["in.pdsim"]


def test_a_lid_is_its_own_mesh_coupled_like_the_walls():
    files = deck.render(model.setup(small_config(enclosure={"lid_height_m": 20 * D})))
    text = files["in.pdsim"]
    assert set(files) == {"in.pdsim", "floor.stl", "walls.stl", "lid.stl"}
    assert "n_meshes 3 meshes floor walls lid" in text
    assert "+f_walls[3]+f_lid[3]" in text and "f_fmean[2]+f_fmean[3]" in text
    assert "move/mesh mesh lid linear/variable" in text
    assert "place_lid" not in text  # at its height from the start
    assert "facet normal 0.0 0.0 -1.0" in files["lid.stl"]
    assert files["lid.stl"].count(f"{20 * D!r}") == 6  # every vertex at the lid's height


def test_a_lid_at_a_gap_waits_at_the_walls_top_and_comes_down_in_the_last_settling_step():
    config = small_config(enclosure={"lid_gap_m": 3 * D}, settle_s=0.01, settle_check=False)
    setup = model.setup(config)
    text = deck.render(setup)["in.pdsim"]
    steps = setup.time.settle_steps
    assert f"run             {steps - 1}\n" in text and "run             1\n" in text
    assert "bound(grains,zmax)" in text
    assert setup.box.height_m >= placement.initial_positions(config)[:, 2].max() + 3.5 * D
    problem = params.build(setup)
    assert problem.walls.lid == 0.0 and problem.walls.lid_gap == 3 * D
    assert params.with_placed_lid(problem, 0.05).walls.lid == pytest.approx(0.05 + 3 * D)


def test_a_strict_1d_column_has_a_lid_without_lateral_walls():
    files = deck.render(model.setup(small_config(confinement="1d", enclosure={"lid_height_m": 20 * D})))
    assert "walls.stl" not in files and "lid.stl" in files
    assert "n_meshes 2 meshes floor lid" in files["in.pdsim"]
    assert "+f_floor[3]+f_lid[3]" in files["in.pdsim"]


@pytest.mark.parametrize("confinement", ["1d", "q1d", "3d"])
def test_a_lid_at_the_beds_top_closes_the_lattice_up_without_overlaps(confinement):
    config = small_config(confinement=confinement)
    open_top = placement.initial_positions(config)[:, 2].max() + D / 2
    n = config.n_particles
    # the column's layers 1.0001 d apart; the 3d bed's BCC cells closed from 1.05 d to 1.0 d neighbours
    lid = {"1d": (n + 1e-4) * D, "q1d": (n + 1e-4) * D, "3d": D + (open_top - 0.51 * D - D / 2) / 1.05}[confinement]
    points = placement.initial_positions(config.replace(enclosure={"lid_height_m": lid}))
    assert points[:, 2].min() == pytest.approx(D / 2)
    assert points[:, 2].max() == pytest.approx(lid - D / 2)
    assert placement.closest_distance_m(points) >= D
    # a lid well above the lattice leaves it as it is
    roomy = config.replace(enclosure={"lid_height_m": open_top + D})
    np.testing.assert_array_equal(placement.initial_positions(roomy), placement.initial_positions(config))


@pytest.mark.parametrize("enclosure, field, words", [
    ({"lid_gap_m": 0.5 * D}, "enclosure.lid_gap_m", "less than a sphere diameter"),
    ({"lid_height_m": 14.5 * D}, "enclosure.lid_height_m", "too low for 15 spheres"),
    ({"lid_height_m": 0.5 * D}, "enclosure.lid_height_m", "no room for a sphere"),
    ({"lid_height_m": 20 * D, "lid_gap_m": 2 * D}, "enclosure.lid_height_m/lid_gap_m", "not both"),
    ({"lid_gap_m": -D}, "enclosure.lid_gap_m", "must be > 0"),
    ({"lid_size": 1.0}, "enclosure.lid_size", "not a known field"),
])
def test_a_bad_lid_is_refused_naming_its_field(enclosure, field, words):
    with pytest.raises(ConfigError) as err:
        small_config(enclosure=enclosure)
    assert err.value.parameter == field and words in err.value.reason


def test_a_lid_at_a_gap_needs_a_settling_phase():
    with pytest.raises(ConfigError) as err:
        small_config(enclosure={"lid_gap_m": 2 * D}, settle_s=0.0)
    assert err.value.parameter == "settle_s"


def test_the_command_line_refuses_a_bad_lid_before_anything_runs(tmp_path, capsys):
    code = main(["run", "--confinement", "q1d", "--frequency", "160", "--accel", "3", "--engine", "native",
                 "--set", "enclosure.lid_gap_m=0.001", "--workdir", str(tmp_path / "run")])
    assert code == 2
    err = capsys.readouterr().err
    assert "enclosure.lid_gap_m" in err and "Traceback" not in err
    assert not (tmp_path / "run").exists()


def test_a_campaign_sweeps_the_gap(tmp_path):
    from pdsim.campaign import spec

    path = tmp_path / "gap.toml"
    path.write_text('[base]\nconfinement = "q1d"\nfrequency_hz = 16.0\naccel_g = 3.0\nengine = "native"\n'
                    '[sweep]\n"enclosure.lid_gap_m" = [0.012, 0.024]\n')
    _, points = spec.load(path)
    assert [p.config.enclosure.lid_gap_m for p in points] == [0.012, 0.024]
    assert json.loads(json.dumps(points[0].config.to_dict()["enclosure"]))["lid_gap_m"] == 0.012


CYLINDER = {"shape": "cylinder", "radius_m": 0.0205}


def test_a_cylinders_lattice_fits_inside_it_and_its_mesh_is_tangent_to_it():
    config = small_config(confinement="3d", enclosure=CYLINDER)
    points = placement.initial_positions(config)
    R = CYLINDER["radius_m"]
    assert config.box_size_m == (2 * R, 2 * R) and len(points) == 250
    rho = np.hypot(points[:, 0] - R, points[:, 1] - R)
    assert rho.max() <= R - D / 2 - 0.01 * D + 1e-12
    assert placement.closest_distance_m(points) >= D
    setup = model.setup(config)
    facets = geometry.meshes(setup.box, strict_1d=False)["walls"]
    assert len(facets) == 2 * 384
    for normal, (p0, p1, p2) in facets:
        # every flat is R from the axis along its inward normal
        assert -(np.dot(np.subtract(p0, (R, R, 0.0)), normal)) == pytest.approx(R, rel=1e-12)
        assert normal[2] == 0.0
    assert params.build(setup).walls.cylinder == R
    assert len(deck.render(setup)["walls.stl"].split("facet normal")) - 1 == 2 * 384
    coarser = model.setup(small_config(confinement="3d", enclosure={**CYLINDER, "cylinder_facets": 96}))
    assert len(geometry.meshes(coarser.box, strict_1d=False)["walls"]) == 2 * 96
    assert "cylinder_facets" not in small_config(confinement="3d", enclosure=CYLINDER).to_dict()["enclosure"]


@pytest.mark.parametrize("changes, field, words", [
    ({"enclosure": {"shape": "cylinder"}}, "enclosure.radius_m", "needs its inner radius"),
    ({"enclosure": {"radius_m": 0.02}}, "enclosure.radius_m", "is a cylinder's"),
    ({"enclosure": {"shape": "sphere"}}, "enclosure.shape", "unknown 'sphere'"),
    ({"enclosure": CYLINDER, "box_m": (0.04, 0.04)}, "box_m", "a cylinder's size is enclosure.radius_m"),
    ({"enclosure": CYLINDER, "confinement": "1d"}, "enclosure.shape", "strict 1D"),
    ({"enclosure": {"shape": "cylinder", "radius_m": 0.003}}, "enclosure.radius_m", "not wider than a sphere"),
])
def test_a_bad_cylinder_is_refused_naming_its_field(changes, field, words):
    with pytest.raises(ConfigError) as err:
        small_config(**changes)
    assert err.value.parameter == field and words in err.value.reason


@pytest.mark.slow
def test_a_narrow_cylinders_tall_strips_are_cut_into_rows_liggghts_accepts():
    # 384 strips of 0.2 mm round a 12 mm cylinder, walls some 0.2 m tall at 20 Hz and 6 g: whole-height
    # strips have 0.056 degree triangles, below LIGGGHTS's hard limit of 0.057 (it stopped: "Bad mesh")
    config = small_config(confinement="3d", particles=80, frequency_hz=20.0, accel_g=6.0,
                          enclosure={"shape": "cylinder", "radius_m": 0.012, "lid_gap_m": 0.009})
    box = model.setup(config).box
    facets = geometry.meshes(box, strict_1d=False)["walls"]
    assert len(facets) > 2 * 384 and len(facets) % (2 * 384) == 0
    assert geometry.smallest_facet_angle_deg(facets) >= geometry.STRIP_MIN_ANGLE_DEG * 0.99
    # every row spans the walls' height without gaps
    heights = sorted({round(v[2], 12) for _, corners in facets for v in corners})
    assert heights[0] == 0.0 and heights[-1] == pytest.approx(box.height_m)
    # some 35 strips of two rows lie within a sphere's reach: more mesh neighbours than the default 100
    # (LIGGGHTS stopped: "mesh neighbor list overflow")
    assert "neigh_modify    one 188 page 1880" in deck.render(model.setup(config))["in.pdsim"]
    assert "neigh_modify    one 100 page 1000" in deck.render(model.setup(small_config()))["in.pdsim"]
