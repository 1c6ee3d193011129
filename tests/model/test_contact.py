"""Eqs. (6)-(7): the coefficient conversion and the contact ODE."""

import math

import pytest

from pdsim.model import contact
from pdsim.model.material import Material

STEEL = Material()


def test_stiffness_is_hertz_for_equal_spheres_and_for_a_wall():
    e_star = STEEL.youngs_modulus_pa / (2 * (1 - STEEL.poisson_ratio**2))
    for wall, r_eff in ((False, STEEL.radius_m / 2), (True, STEEL.radius_m)):
        pair = contact.pair_coefficients(STEEL, 1.0, wall=wall)
        assert pair.r_eff_m == r_eff
        # textbook Hertz: F = (4/3) E* sqrt(R*) a^{3/2}
        assert pair.k_n_N_m32 == pytest.approx(4 / 3 * e_star * math.sqrt(r_eff), rel=1e-12)


def test_liggghts_table_times_hertz_stiffness_factors_gives_back_the_paper_coefficients():
    for wall in (False, True):
        pair = contact.pair_coefficients(STEEL, 10.0, wall=wall)
        table = pair.liggghts_table()
        overlap = 1e-6
        poly = math.sqrt(pair.r_eff_m * overlap)  # what hertz/stiffness multiplies by
        assert table["kn"] * poly * overlap == pytest.approx(pair.k_n_N_m32 * overlap**1.5, rel=1e-12)
        assert table["gamman"] * pair.m_eff_kg * poly == pytest.approx(10 * STEEL.gamma_n * math.sqrt(overlap))
        assert table["gammat"] * pair.m_eff_kg * poly == pytest.approx(10 * STEEL.gamma_s * math.sqrt(overlap))
        assert table["coefficientFriction"] == STEEL.friction
        assert table["kt"] > 0  # hertz/stiffness insists on it


def test_particle_wall_pair_uses_the_particle_mass_and_radius():
    pp = contact.pair_coefficients(STEEL, 1.0, wall=False)
    pw = contact.pair_coefficients(STEEL, 1.0, wall=True)
    assert pw.m_eff_kg == pytest.approx(2 * pp.m_eff_kg)
    assert pw.m_eff_kg == pytest.approx(STEEL.particle_mass_kg)


def test_elastic_contact_returns_all_its_speed_in_the_hertz_time():
    pair = contact.PairCoefficients(1e10, 0.0, 0.0, 0.3, 1.5e-3, 4.5e-4)
    assert contact.restitution_coefficient(pair, 0.5) == pytest.approx(1.0, abs=1e-6)


def test_restitution_falls_with_speed_and_damping():
    slow, fast = (contact.restitution_coefficient(contact.pair_coefficients(STEEL, 1.0, True), v) for v in (0.05, 1.0))
    assert 0.8 < fast < slow < 1.0  # Kuwabara-Kono: e decreases with v^{1/5}
    column = contact.restitution_coefficient(contact.pair_coefficients(STEEL, 10.0, True), 1.0)
    assert column < fast


def test_contact_time_scales_as_v_to_minus_one_fifth():
    pair = contact.pair_coefficients(STEEL, 1.0, wall=False)
    t1, t2 = contact.hertz_contact_time_s(pair, 1.0), contact.hertz_contact_time_s(pair, 32.0)
    assert t1 / t2 == pytest.approx(2.0, rel=1e-12)
    assert 15e-6 < t1 < 25e-6  # steel, R = 3 mm, 1 m/s: about 19 microseconds
