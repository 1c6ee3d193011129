"""Grains of several sizes and materials: the fields, the classes and their counts, the mixing rules of
the contact module, the deck's atom types, the native kernels' per-sphere values, bad input, and beds
of them on the real LIGGGHTS binary and the native engine."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from pdsim import model
from pdsim.engines.liggghts import deck
from pdsim.engines.native import kernels, params
from pdsim.errors import ConfigError
from pdsim.model import contact
from pdsim.model.grains import counts
from pdsim.model.material import Material
from pdsim.run import simulate
from tests.conftest import HAVE_LIGGGHTS, dumped_atoms, small_config

LOGNORMAL = {"law": "lognormal", "median_radius_m": 0.003, "sigma": 0.25, "min_radius_m": 0.002,
             "max_radius_m": 0.0045, "classes": 4}
GLASS = {"fraction": 0.5, "radius_m": 0.0025, "density_kg_m3": 2500.0, "youngs_modulus_pa": 6.3e10,
         "poisson_ratio": 0.23}
MIXTURE = {"mixture": [{"fraction": 0.5}, GLASS]}
ENGINES = [pytest.param("liggghts", marks=[pytest.mark.liggghts, pytest.mark.skipif(
    not HAVE_LIGGGHTS, reason="LIGGGHTS binary not installed")]), "native"]


def bed(grains, **changes):
    return small_config(**{"confinement": "3d", "particles": 60, "grains": grains, **changes})


def test_the_papers_grains_leave_the_configuration_and_its_key_as_they_were():
    config = small_config()
    assert "grains" not in config.to_dict()
    assert config.grains.default and len(config.grain_classes) == 1
    assert model.setup(config).spheres.single


def test_counts_share_the_spheres_by_their_fractions_and_sum_to_them():
    assert counts([0.25] * 4, 10) == [3, 3, 2, 2]
    assert counts([0.5, 0.3, 0.2], 7) == [4, 2, 1]
    assert sum(counts([1 / 3] * 3, 100)) == 100


def test_a_lognormal_law_is_cut_to_its_bounds_and_split_into_classes_of_equal_share_at_their_medians():
    config = bed(LOGNORMAL)
    law = stats.lognorm(s=0.25, scale=0.003)
    lo, hi = law.cdf(0.002), law.cdf(0.0045)
    radii = [c.radius_m for c in config.grain_classes]
    expected = [law.ppf(lo + (hi - lo) * (k + 0.5) / 4) for k in range(4)]
    np.testing.assert_allclose(radii, expected, rtol=1e-10)
    assert [c.fraction for c in config.grain_classes] == [0.25] * 4
    assert config.class_counts == [15, 15, 15, 15]
    assert config.max_radius_m == pytest.approx(max(expected))
    assert config.particles_mass_kg == pytest.approx(sum(15 * c.mass_kg for c in config.grain_classes))


def test_a_uniform_law_has_equal_classes_over_its_bounds():
    config = bed({"law": "uniform", "min_radius_m": 0.002, "max_radius_m": 0.004, "classes": 2})
    assert [c.radius_m for c in config.grain_classes] == pytest.approx([0.0025, 0.0035])


def test_each_sphere_gets_its_class_by_the_seed_and_the_lattice_is_sized_by_the_largest():
    a, b = model.setup(bed(LOGNORMAL, seed=1)), model.setup(bed(LOGNORMAL, seed=2))
    assert sorted(np.bincount(a.spheres.kinds)) == [15] * 4
    assert (a.spheres.kinds != b.spheres.kinds).any()
    x = a.positions_m
    gaps = np.linalg.norm(x[:, None] - x[None], axis=2) - (a.spheres.radii_m[:, None] + a.spheres.radii_m[None])
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() > 0.0  # no two spheres overlap
    # the jitter of the lattice is the one of the paper's grains: the classes draw from a stream of their own
    np.testing.assert_array_equal(a.positions_m, model.setup(bed(LOGNORMAL, seed=1)).positions_m)


def test_a_mixture_without_sizes_has_each_material_at_its_own_radius():
    config = bed(MIXTURE)
    steel, glass = config.grain_classes
    assert (steel.radius_m, glass.radius_m) == (0.003, 0.0025)
    assert glass.material.density_kg_m3 == 2500.0 and steel.material.density_kg_m3 == 8030.0


def test_the_mixing_rules_reduce_to_the_papers_pair_for_one_material_and_follow_hertz_for_two():
    config = bed(MIXTURE)
    steel, glass = config.grain_classes
    same = contact.between(steel, steel, config.material, config.damping)
    assert same == contact.pair_coefficients(config.material, config.damping, wall=False)
    assert contact.between(steel, None, config.material, config.damping) == contact.pair_coefficients(
        config.material, config.damping, wall=True)
    mixed = contact.between(steel, glass, config.material, config.damping)
    assert mixed == contact.between(glass, steel, config.material, config.damping)
    e_star = 1.0 / ((1 - 0.28**2) / 2.03e11 + (1 - 0.23**2) / 6.3e10)
    r_star = 0.003 * 0.0025 / 0.0055
    assert mixed.r_eff_m == pytest.approx(r_star)
    assert mixed.m_eff_kg == pytest.approx(steel.mass_kg * glass.mass_kg / (steel.mass_kg + glass.mass_kg))
    assert mixed.k_n_N_m32 == pytest.approx(4.0 / 3.0 * e_star * math.sqrt(r_star), rel=1e-12)
    # glass here keeps the paper's dampings and friction: their mean is the paper's
    assert (mixed.gamma_n, mixed.gamma_s, mixed.friction) == (3660.0, 10980.0, 0.3)
    rough = bed({"mixture": [{"fraction": 0.5}, {**GLASS, "friction": 0.5, "gamma_n": 1000.0}]})
    pair = contact.between(*rough.grain_classes, rough.material, rough.damping)
    assert (pair.friction, pair.gamma_n) == (pytest.approx(0.4), pytest.approx(2330.0))


def test_the_shortest_contact_of_any_pair_sets_the_time_step():
    paper, mixed = small_config(confinement="3d"), bed(MIXTURE)
    assert model.setup(mixed).time.dt_s < model.setup(paper).time.dt_s  # the glass-glass pair is lighter


def test_each_class_is_a_liggghts_atom_type_with_its_size_density_and_pair_tables():
    setup = model.setup(bed(MIXTURE))
    text = deck.render(setup)["in.pdsim"]
    assert "create_box      3 domain" in text
    assert "set             type 1 diameter 0.006 density 8030.0" in text
    assert "set             type 2 diameter 0.005 density 2500.0" in text
    assert "mesh/surface/stress file floor.stl type 3" in text
    kn = next(line for line in text.splitlines() if "property/global kn peratomtypepair 3" in line)
    values = [float(v) for v in kn.split()[7:]]
    expect = [[p.liggghts_table()["kn"] for p in row] for row in setup.pair_table]
    walls = [w.liggghts_table()["kn"] for w in setup.wall_table]
    assert values[:2] == pytest.approx(expect[0]) and values[3:5] == pytest.approx(expect[1])
    assert values[2] == pytest.approx(walls[0]) and values[5] == pytest.approx(walls[1])
    types = [int(line.split()[1]) for line in text.splitlines() if line.startswith("create_atoms") and "single" in line]
    assert types[:-1] == [int(k) + 1 for k in setup.spheres.kinds]  # the last is the primary mass


def test_the_native_kernels_get_each_spheres_radius_and_mass_and_each_pairs_law():
    config = bed(MIXTURE)
    setup = model.setup(config)
    problem = params.build(setup)
    kinds = problem.kinds
    np.testing.assert_array_equal(kinds.radius, setup.spheres.radii_m)
    np.testing.assert_array_equal(kinds.mass, setup.spheres.masses_kg)
    assert kinds.k_n[0, 1] == setup.pair_table[0][1].k_n_N_m32 and kinds.wall_k_n[1] == setup.wall_table[1].k_n_N_m32
    paper = params.build(model.setup(small_config(confinement="3d", particles=60)))
    total = setup.time.total_steps
    assert params.digest(problem, total) != params.digest(
        params.build(model.setup(bed({"mixture": [{"fraction": 0.5}, {**GLASS, "friction": 0.31}]}))), total)
    assert isinstance(paper.kinds, kernels.OneKind) and paper.kinds.radius == 0.003


@pytest.mark.engine
def test_two_unequal_spheres_push_each_other_back_with_their_pairs_hertz_force_and_their_own_arms():
    # a steel and a glass sphere overlapping by 1 um, the steel one spinning about y: the normal force is
    # the mixed pair's k_n a^3/2, equal and opposite; the friction torques are r - a/2 of each times the
    # same tangential force
    config = bed(MIXTURE, particles=2)
    setup = model.setup(config)
    problem = params.build(setup)
    r = problem.kinds.radius
    overlap = 1e-6
    z = problem.drive.z0 + 0.05
    x = np.array([[0.0, 0.0, z], [0.0, 0.0, z + r[0] + r[1] - overlap]])
    if problem.kinds.kind[0] != 0:
        x = x[::-1].copy()
    top, low = (1, 0) if x[1, 2] > x[0, 2] else (0, 1)
    w = np.zeros((2, 3))
    w[low, 1] = 10.0
    f, tq, v = np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3))
    pairs = np.array([[0, 1]], dtype=np.int64)
    kernels.compute_forces(x, v, w, f, tq, np.zeros_like(f), np.ones(2, dtype=np.bool_), pairs, 1, problem.drive.z0, 0.0, 0.0,
                           problem.spheres, problem.kinds, problem.pair, problem.wall, problem.walls, problem.mesh)
    k = problem.kinds.kind
    push = problem.kinds.k_n[k[0], k[1]] * overlap**1.5
    weight = problem.kinds.mass * problem.spheres.gravity
    assert f[top, 2] + weight[top] == pytest.approx(push, rel=1e-9)
    assert f[low, 2] + weight[low] == pytest.approx(-push, rel=1e-9)
    arms = r - overlap / 2.0
    assert tq[0, 1] / arms[0] == pytest.approx(tq[1, 1] / arms[1], rel=1e-12) and tq[0, 1] != 0.0


@pytest.mark.parametrize("changes, field, words", [
    ({"sizes": [(0.003, 0.5), (-0.002, 0.5)]}, "grains.sizes", "not positive"),
    ({"sizes": [(0.003, 0.5), (0.002, 0.4)]}, "grains.sizes", "sum to 0.9"),
    ({"sizes": []}, "grains.sizes", "empty"),
    ({"sizes": [(0.003, 1.0)], "law": "uniform", "min_radius_m": 0.002, "max_radius_m": 0.003},
     "grains.sizes/law", "not both"),
    ({"law": "gaussian", "min_radius_m": 0.002, "max_radius_m": 0.003}, "grains.law", "unknown"),
    ({"law": "uniform", "min_radius_m": 0.002}, "grains.min_radius_m/max_radius_m", "both bounds"),
    ({"law": "uniform", "min_radius_m": 0.003, "max_radius_m": 0.002}, "grains.min_radius_m", "not below"),
    ({"law": "lognormal", "min_radius_m": 0.002, "max_radius_m": 0.003}, "grains.median_radius_m/sigma", "median"),
    ({"sigma": 0.2}, "grains.sigma", "set law"),
    ({"law": "uniform", "min_radius_m": 0.0, "max_radius_m": 0.003}, "grains.min_radius_m", "> 0"),
    ({"mixture": []}, "grains.mixture", "empty"),
    ({"mixture": [{"fraction": 0.5}, {"fraction": 0.6}]}, "grains.mixture", "sum to 1.1"),
    ({"mixture": [{"fraction": 1.0, "radius_m": -0.001}]}, "grains.mixture", "> 0"),
    ({"packing": "poured"}, "grains.packing", "unknown"),
])
def test_bad_grains_are_refused_naming_their_field(changes, field, words):
    with pytest.raises(ConfigError) as err:
        bed(changes)
    assert err.value.parameter.startswith(field) and words in err.value.reason


def test_grains_of_several_kinds_are_refused_in_the_strict_1d_column():
    with pytest.raises(ConfigError) as err:
        small_config(confinement="1d", particles=5, grains=LOGNORMAL)
    assert err.value.parameter == "grains"


def test_the_command_line_refuses_fractions_that_do_not_sum_to_one(tmp_path, capsys):
    from pdsim.cli.main import main

    code = main(["run", "--confinement", "3d", "--particles", "10", "--frequency", "40", "--accel", "3",
                 "--engine", "native", "--set", "grains.sizes=[[0.003, 0.5], [0.002, 0.2]]",
                 "--workdir", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert code == 2 and "grains.sizes" in err and "sum to 0.7" in err and "Traceback" not in err
    assert not (tmp_path / "run").exists()


@pytest.mark.engine
@pytest.mark.parametrize("grains", [LOGNORMAL, MIXTURE], ids=["lognormal", "mixture"])
@pytest.mark.parametrize("engine", ENGINES)
def test_a_bed_of_several_kinds_rests_on_the_structure_with_its_whole_weight(tmp_path, engine, grains):
    # the structure carries the classes' summed weight on average and sits at the static deflection of
    # M + m_p: each engine gives each sphere its class's mass (LIGGGHTS: its type's diameter and density)
    config = small_config(confinement="3d", particles=60, accel_g=0.3, periods=12, transient=2, blocks=4,
                          settle_s=0.3, engine=engine, grains=grains)
    result = simulate(config, tmp_path)
    assert result.valid
    assert -result.weight_N == pytest.approx(config.particles_mass_kg * config.primary.gravity_m_s2)
    assert result.mean_fp_N == pytest.approx(result.weight_N, rel=0.02)
    assert result.mean_z_m == pytest.approx(result.static_z_m, rel=0.01)
    assert Material().particle_mass_kg * 60 != pytest.approx(config.particles_mass_kg, rel=1e-3)


@pytest.mark.engine
def test_particle_output_gives_each_sphere_its_own_radius(tmp_path):
    config = small_config(confinement="3d", particles=30, periods=2, transient=0, blocks=2, engine="native",
                          grains=MIXTURE)
    simulate(config, tmp_path, dump_every=50)
    radii = model.setup(config).spheres.radii_m
    rows = [(int(fields[0]), float(fields[-1])) for fields in dumped_atoms(tmp_path)]
    assert rows and all(radius == radii[i - 1] for i, radius in rows)
    assert {radius for _, radius in rows} == {0.003, 0.0025}
