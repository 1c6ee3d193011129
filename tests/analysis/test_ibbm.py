"""Eqs. (12)-(14) against values worked by hand."""

import math

import pytest

from pdsim.analysis import ibbm


def test_eq12_at_three_g_by_hand():
    # (1/6) [1 + cos(asin(1/3) + 6)]^2
    by_hand = (1 + math.cos(math.asin(1 / 3) + 6)) ** 2 / 6
    assert ibbm.loss_factor_over_mass_ratio(3.0) == pytest.approx(by_hand, rel=1e-14)
    assert by_hand == pytest.approx(0.6656, abs=1e-4)


def test_eq12_never_exceeds_eq13():
    for g in [1.0 + 0.05 * k for k in range(300)]:
        assert ibbm.loss_factor_over_mass_ratio(g) <= ibbm.loss_factor_bound_over_mass_ratio(g) + 1e-15


def test_eq12_zeros_where_the_ball_lands_at_rest():
    zeros = ibbm.loss_factor_zeros(3)
    assert zeros[0] == pytest.approx(4.6, abs=0.02)
    assert zeros[1] == pytest.approx(7.8, abs=0.02)
    assert zeros[2] == pytest.approx(10.95, abs=0.02)  # the paper says 10.6
    for z in zeros:
        assert ibbm.loss_factor_over_mass_ratio(z) < 1e-12


def test_eq14_and_its_domain():
    assert ibbm.apparent_mass_over_mp(0.5) == 1.0
    assert ibbm.apparent_mass_over_mp(4.0) == 0.25
    with pytest.raises(ValueError):
        ibbm.loss_factor_over_mass_ratio(0.5)
