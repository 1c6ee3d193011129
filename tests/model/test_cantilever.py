"""The cantilever's bending modes (pdsim.model.cantilever) against their textbook values and quadrature of
their own shapes: roots, orthonormality, tip shapes, participation factors and modal mass shares."""

from __future__ import annotations

import math

import pytest
from scipy.integrate import quad

from pdsim.model import cantilever


def test_the_roots_are_the_textbooks():
    assert [round(cantilever.beta_l(n), 6) for n in (1, 2, 3, 4)] == [1.875104, 4.694091, 7.854757, 10.995541]


def test_the_shapes_are_orthonormal_and_their_tip_and_participation_are_the_closed_forms():
    mass = 0.8  # kg, rho A L
    found = cantilever.modes(4, 210e9, 1e-10, mass / 0.3, 0.3, 0.01)
    for i in range(1, 5):
        for j in range(1, 5):
            inner = quad(lambda s: cantilever.shape_at(i, s, mass) * cantilever.shape_at(j, s, mass), 0, 1,
                         limit=200)[0] * mass
            assert inner == pytest.approx(1.0 if i == j else 0.0, abs=1e-9)
        mode = found[i - 1]
        assert mode.shape == pytest.approx(cantilever.shape_at(i, 1.0, mass), rel=1e-9)
        integral = quad(lambda s: cantilever.shape_at(i, s, mass), 0, 1, limit=200)[0] * mass
        assert mode.participation == pytest.approx(integral, rel=1e-9)
    shares = [m.participation**2 / mass for m in found]
    assert [round(s, 4) for s in shares[:3]] == [0.6131, 0.1883, 0.0647]


def test_the_frequencies_scale_as_euler_bernoulli_says():
    e, i, mu, length = 210e9, 8.33e-11, 0.785, 0.25  # a 10 mm x 10 mm steel bar
    first, second = cantilever.modes(2, e, i, mu, length, 0.005)
    assert first.frequency_hz == pytest.approx(1.875104**2 / (2 * math.pi) * math.sqrt(e * i / (mu * length**4)), rel=1e-6)
    assert second.frequency_hz / first.frequency_hz == pytest.approx((4.694091 / 1.875104) ** 2, rel=1e-6)
    assert first.damping_ratio == 0.005


@pytest.mark.parametrize("field", ["youngs_modulus_pa", "second_moment_m4", "mass_per_length_kg_m", "length_m"])
def test_a_beam_that_cannot_be_is_refused_naming_the_field(field):
    values = {"youngs_modulus_pa": 210e9, "second_moment_m4": 1e-10, "mass_per_length_kg_m": 0.8, "length_m": 0.3,
              field: 0.0}
    with pytest.raises(ValueError, match=field):
        cantilever.modes(2, damping_ratio=0.01, **values)
