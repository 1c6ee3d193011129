"""A single sphere resting on the floor of a box driven sideways: its complex apparent mass in closed form.

The box moves horizontally, x_b = X cos(w t); gravity holds the sphere on the floor with the normal force
m g, so its overlap stays at the static a0 of Eq. (6), k_n a0^{3/2} = m g. In Eq. (7)'s viscous regime
(the shear below mu m g) the floor's force on the sphere is F = -gamma v_s with gamma = gamma_s sqrt(a0)
and v_s the slip of the contact point against the floor, v_s = v - R Omega - v_b, where v is the centre's
velocity and Omega the spin (positive when rolling without slip, v = R Omega). The force moves the
centre, m dv/dt = F, and spins the sphere against it, I dOmega/dt = -R F; so the contact point
accelerates as F / m_r with

    1/m_r = 1/m + R^2/I,   m_r = 2m/7 for a solid sphere (I = 2 m R^2 / 5),

and the slip obeys m_r dv_c/dt = -gamma (v_c - v_b), v_c = v - R Omega: a first-order lag of time
constant tau = m_r / gamma. In the steady state the force the box must add to drive the sphere, per
unit acceleration of the box, is

    m~(w) = F / a_b = m_r / (1 + i w tau).

At low frequency (w tau << 1) the sphere rolls without slip and weighs 2m/7 on the box, the textbook
rolling result; at high frequency it slides and weighs nothing. What a run of the paper's primary reads
of it is Eqs. (8) and (11) applied to F = (M + m~) gamma (:func:`apparent_mass_and_loss`).

The closed form holds while the shear stays below Coulomb's limit, |m~| w^2 X < mu m g
(:func:`viscous_limit_accel_m_s2`), and while the sphere, which moves by |m~/m - 1| X against the box,
stays clear of the walls.
"""

from __future__ import annotations

import math


def static_overlap_m(k_n_N_m32: float, mass_kg: float, gravity_m_s2: float) -> float:
    """a0 of Eq. (6) at rest under the sphere's weight: k_n a0^{3/2} = m g."""
    return (mass_kg * gravity_m_s2 / k_n_N_m32) ** (2.0 / 3.0)


def rolling_mass_kg(mass_kg: float, radius_m: float, inertia_kg_m2: float | None = None) -> float:
    """m_r = 1 / (1/m + R^2/I): the mass the contact point carries; 2m/7 for a solid sphere (I None)."""
    inertia = 0.4 * mass_kg * radius_m**2 if inertia_kg_m2 is None else inertia_kg_m2
    return 1.0 / (1.0 / mass_kg + radius_m**2 / inertia)


def slip_time_s(mass_kg: float, radius_m: float, gamma_s: float, overlap_m: float) -> float:
    """tau = m_r / (gamma_s sqrt(a0)), the slip's time constant; gamma_s in kg s^-1 m^-1/2 (Eq. 7)."""
    return rolling_mass_kg(mass_kg, radius_m) / (gamma_s * math.sqrt(overlap_m))


def apparent_mass_kg(omega_rad_s: float, mass_kg: float, radius_m: float, gamma_s: float,
                     overlap_m: float) -> complex:
    """m~(w) = m_r / (1 + i w tau): the sphere's force on the box over the box's acceleration, as complex
    amplitudes (time dependence e^{i w t})."""
    tau = slip_time_s(mass_kg, radius_m, gamma_s, overlap_m)
    return rolling_mass_kg(mass_kg, radius_m) / complex(1.0, omega_rad_s * tau)


def apparent_mass_and_loss(primary_mass_kg: float, load: complex) -> tuple[float, float]:
    """(m, eta) of Eqs. (11) and (8) for a primary of mass M carrying a load of complex apparent mass
    ``load``: the spring's force is F = (M + m~) gamma, so m = |M + m~| - M and
    eta = tan(phi_z - phi_F) = -Im(M + m~) / Re(M + m~)."""
    from pdsim.analysis.apparent import Fundamentals

    # per unit acceleration: the spring's force is M + m~ itself
    read = Fundamentals(force=complex(primary_mass_kg + load), accel=complex(1.0))
    return read.apparent_mass_kg(primary_mass_kg), read.loss_factor


def viscous_limit_accel_m_s2(omega_rad_s: float, mass_kg: float, radius_m: float, gamma_s: float,
                             overlap_m: float, friction: float, gravity_m_s2: float) -> float:
    """The box's acceleration amplitude up to which the shear stays below mu m g, where Eq. (7) is
    viscous and :func:`apparent_mass_kg` holds: mu m g / |m~(w)|."""
    load = apparent_mass_kg(omega_rad_s, mass_kg, radius_m, gamma_s, overlap_m)
    return friction * mass_kg * gravity_m_s2 / abs(load)
