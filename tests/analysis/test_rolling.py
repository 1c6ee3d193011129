"""The closed form of a sphere on a box's floor driven sideways (pdsim.analysis.rolling), checked against
a direct integration of its two equations of motion and against its limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pdsim.analysis import rolling
from pdsim.model.contact import pair_coefficients
from pdsim.model.material import Material
from pdsim.model.primary import GRAVITY_M_S2


def _sphere():
    material = Material()
    wall = pair_coefficients(material, 1.0, wall=True)
    mass, radius = material.particle_mass_kg, material.radius_m
    overlap = rolling.static_overlap_m(wall.k_n_N_m32, mass, GRAVITY_M_S2)
    return mass, radius, wall.gamma_s, overlap


def _integrated(omega, amplitude_m, mass, radius, gamma_s, overlap, periods=60):
    """The sphere's translation and spin under F = -gamma v_s, the box at x_b = X cos(w t), integrated
    from rest; the fundamentals of F and of the box's acceleration over the last 20 periods."""
    gamma = gamma_s * math.sqrt(overlap)
    inertia = 0.4 * mass * radius**2

    def shear(t, v, spin):
        v_box = -amplitude_m * omega * math.sin(omega * t)
        return -gamma * (v - radius * spin - v_box)

    def rhs(t, y):
        f = shear(t, y[0], y[1])
        return [f / mass, -radius * f / inertia]

    period = 2 * math.pi / omega
    t = np.linspace((periods - 20) * period, periods * period, 20 * 400, endpoint=False)
    sol = solve_ivp(rhs, (0.0, periods * period), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-14, method="DOP853")
    force = np.array([shear(ti, v, s) for ti, v, s in zip(t, *sol.y)])
    accel_box = -amplitude_m * omega**2 * np.cos(omega * t)
    phase = np.exp(-1j * omega * t)
    return (force * phase).mean() / (accel_box * phase).mean()


@pytest.mark.parametrize("omega_tau", [0.1, 1.0, 5.0])
def test_the_closed_form_is_the_integrated_motion(omega_tau):
    mass, radius, gamma_s, overlap = _sphere()
    omega = omega_tau / rolling.slip_time_s(mass, radius, gamma_s, overlap)
    direct = _integrated(omega, 1e-6, mass, radius, gamma_s, overlap)
    closed = rolling.apparent_mass_kg(omega, mass, radius, gamma_s, overlap)
    assert direct == pytest.approx(closed, rel=1e-5)


def test_its_limits_rolling_sliding_and_the_loss_peak():
    mass, radius, gamma_s, overlap = _sphere()
    tau = rolling.slip_time_s(mass, radius, gamma_s, overlap)
    m_r = rolling.rolling_mass_kg(mass, radius)
    assert m_r == pytest.approx(2 * mass / 7, rel=1e-14)
    slow = rolling.apparent_mass_kg(1e-6 / tau, mass, radius, gamma_s, overlap)
    fast = rolling.apparent_mass_kg(1e6 / tau, mass, radius, gamma_s, overlap)
    assert slow.real == pytest.approx(2 * mass / 7, rel=1e-9) and abs(slow.imag) < 1e-5 * mass
    assert abs(fast) < 1e-5 * mass
    # the loss is largest where w tau = 1, half the rolling mass, and the load lags: Im m~ < 0
    omegas = np.geomspace(0.01, 100, 2001) / tau
    imag = [rolling.apparent_mass_kg(w, mass, radius, gamma_s, overlap).imag for w in omegas]
    peak = int(np.argmin(imag))
    assert omegas[peak] * tau == pytest.approx(1.0, rel=0.01) and imag[peak] == pytest.approx(-m_r / 2, rel=1e-4)


def test_a_rigid_load_adds_its_mass_and_no_loss_and_a_lagging_one_a_positive_loss():
    assert rolling.apparent_mass_and_loss(2.37, complex(0.01, 0.0)) == pytest.approx((0.01, 0.0))
    m, eta = rolling.apparent_mass_and_loss(2.37, complex(0.01, -0.005))
    assert m == pytest.approx(abs(complex(2.38, -0.005)) - 2.37) and eta == pytest.approx(0.005 / 2.38)


def test_the_viscous_limit_is_where_the_shear_reaches_coulombs():
    mass, radius, gamma_s, overlap = _sphere()
    omega = 2 * math.pi * 40.0
    limit = rolling.viscous_limit_accel_m_s2(omega, mass, radius, gamma_s, overlap, 0.3, GRAVITY_M_S2)
    load = rolling.apparent_mass_kg(omega, mass, radius, gamma_s, overlap)
    assert abs(load) * limit == pytest.approx(0.3 * mass * GRAVITY_M_S2, rel=1e-12)
