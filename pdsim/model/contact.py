"""The contact law of the paper, Eqs. (6)-(7), and what follows from it.

One place converts the paper's material coefficients into the per-pair numbers
an engine needs; both engines use it, so the LIGGGHTS deck and the native
kernel cannot drift apart.

Eq. (6):  F_n = k_n a^{3/2} + gamma_n v_n sqrt(a)   (repulsive positive, v_n the
          approach speed), with k_n = (2E/3) sqrt(R*) / (1 - nu^2) for two
          spheres of one material, R* the effective radius (R/2 for two equal
          spheres, R for a sphere on a flat wall of the same material).
Eq. (7):  F_s = -min(|gamma_s v_s sqrt(a)|, |mu F_n|) sgn(v_s), no spring.

LIGGGHTS's ``hertz/stiffness`` model multiplies its table values by
sqrt(R* a) (stiffness) and by m* sqrt(R* a) (dampings), so the tables hold the
paper's coefficients divided by sqrt(R*) and, for the dampings, by m*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PairCoefficients:
    """Coefficients of Eqs. (6)-(7) for one kind of contact.

    ``k_n_N_m32``: F_n = k_n a^{3/2} (N m^-3/2); ``gamma_n``/``gamma_s``: the
    paper's damping coefficients (kg s^-1 m^-1/2); ``friction``: mu_d;
    ``r_eff_m`` and ``m_eff_kg``: R* and m* of the pair.
    """

    k_n_N_m32: float
    gamma_n: float
    gamma_s: float
    friction: float
    r_eff_m: float
    m_eff_kg: float

    def liggghts_table(self) -> dict[str, float]:
        """Values for ``fix property/global kn|kt|gamman|gammat|coefficientFriction``."""
        root = math.sqrt(self.r_eff_m)
        kn = self.k_n_N_m32 / root
        return {
            "kn": kn,
            # no_history ignores kt, but hertz/stiffness insists it is defined
            "kt": kn,
            "gamman": self.gamma_n / (self.m_eff_kg * root),
            "gammat": self.gamma_s / (self.m_eff_kg * root),
            "coefficientFriction": self.friction,
        }


def hertz_stiffness(youngs_modulus_pa: float, poisson_ratio: float, r_eff_m: float) -> float:
    """k_n of Eq. (6) for two bodies of the same material: (2E/3) sqrt(R*) / (1 - nu^2)."""
    return (2.0 * youngs_modulus_pa / 3.0) * math.sqrt(r_eff_m) / (1.0 - poisson_ratio**2)


def pair_coefficients(material, damping_factor: float, wall: bool) -> PairCoefficients:
    """Eq. (6)-(7) coefficients for particle-particle (``wall=False``) or particle-wall.

    ``material`` is a :class:`pdsim.model.material.Material`; ``damping_factor``
    multiplies gamma_n and gamma_s (the paper uses 10 for its quasi-1D column).
    """
    radius = material.radius_m
    mass = material.particle_mass_kg
    r_eff = radius if wall else radius / 2.0
    m_eff = mass if wall else mass / 2.0
    return PairCoefficients(
        k_n_N_m32=hertz_stiffness(material.youngs_modulus_pa, material.poisson_ratio, r_eff),
        gamma_n=material.gamma_n * damping_factor,
        gamma_s=material.gamma_s * damping_factor,
        friction=material.friction,
        r_eff_m=r_eff,
        m_eff_kg=m_eff,
    )


def effective_modulus_pa(a, b) -> float:
    """E* of two materials in contact (Hertz; Johnson, Contact Mechanics, 1985, section 4.2):
    1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b; F_n = (4/3) E* sqrt(R*) a^{3/2}."""
    return 1.0 / ((1.0 - a.poisson_ratio**2) / a.youngs_modulus_pa + (1.0 - b.poisson_ratio**2) / b.youngs_modulus_pa)


def between(a, b, wall_material, damping_factor: float) -> PairCoefficients:
    """Eqs. (6)-(7) coefficients between a sphere of class ``a`` (a :class:`~pdsim.model.grains.GrainClass`)
    and one of class ``b``, or the wall (``b`` None, of ``wall_material``).

    R* = R_a R_b/(R_a + R_b) (R_a on a wall) and m* = m_a m_b/(m_a + m_b) (m_a on a wall, which does not
    move under the contact); k_n = (4/3) E* sqrt(R*), which for one material is Eq. (6)'s
    (2E/3) sqrt(R*)/(1 - nu^2); gamma_n, gamma_s and mu the means of the two materials' (for one material
    its own). Equal partners take the one-material expressions as written, so that the paper's grains get
    the same numbers to the last bit as :func:`pair_coefficients`.
    """
    other = wall_material if b is None else b.material
    if b is None:
        r_eff, m_eff = a.radius_m, a.mass_kg
    else:
        r_eff = a.radius_m / 2.0 if a.radius_m == b.radius_m else a.radius_m * b.radius_m / (a.radius_m + b.radius_m)
        m_eff = a.mass_kg / 2.0 if a.mass_kg == b.mass_kg else a.mass_kg * b.mass_kg / (a.mass_kg + b.mass_kg)
    one = a.material
    if (one.youngs_modulus_pa, one.poisson_ratio) == (other.youngs_modulus_pa, other.poisson_ratio):
        k_n = hertz_stiffness(one.youngs_modulus_pa, one.poisson_ratio, r_eff)
    else:
        k_n = 4.0 / 3.0 * effective_modulus_pa(one, other) * math.sqrt(r_eff)
    return PairCoefficients(
        k_n_N_m32=k_n,
        gamma_n=_mean(one.gamma_n, other.gamma_n) * damping_factor,
        gamma_s=_mean(one.gamma_s, other.gamma_s) * damping_factor,
        friction=_mean(one.friction, other.friction),
        r_eff_m=r_eff,
        m_eff_kg=m_eff,
    )


def _mean(a: float, b: float) -> float:
    return a if a == b else 0.5 * (a + b)


def pair_table(config) -> list[list[PairCoefficients]]:
    """Coefficients of every pair of sphere classes (:meth:`~pdsim.model.grains.Grains.kinds`)."""
    classes = config.grain_classes
    return [[between(a, b, config.material, config.damping) for b in classes] for a in classes]


def wall_table(config) -> list[PairCoefficients]:
    """Coefficients of every sphere class on the walls (of ``material``)."""
    return [between(a, None, config.material, config.damping) for a in config.grain_classes]


def particle_pair(config) -> PairCoefficients:
    """The particle-particle coefficients of a run (its material and damping factor); of several classes,
    those of two spheres of the first (:func:`pair_table` has them all)."""
    return pair_coefficients(config.material, config.damping, wall=False) if config.grains.default \
        else pair_table(config)[0][0]


def wall_pair(config) -> PairCoefficients:
    """The particle-wall coefficients of a run (the walls share the spheres' material); of several classes,
    the first's (:func:`wall_table`)."""
    return pair_coefficients(config.material, config.damping, wall=True) if config.grains.default \
        else wall_table(config)[0]


def hertz_contact_time_s(pair: PairCoefficients, impact_speed_m_s: float) -> float:
    """Duration of an elastic Hertz impact: 3.2145 (m*/k_n)^{2/5} v^{-1/5}.

    The damping of Eq. (6) changes this by a few per cent; it is the scale the
    time step must resolve.
    """
    return 3.2145 * (pair.m_eff_kg / pair.k_n_N_m32) ** 0.4 * impact_speed_m_s ** -0.2


def normal_force(pair: PairCoefficients, overlap_m, approach_speed_m_s):
    """Eq. (6): repulsive normal force for overlap a > 0 and approach speed v_n.

    Not clipped at zero: near the end of a contact the damping term can make
    the force slightly attractive, as Eq. (6) is written (LIGGGHTS
    ``limitForce off``).
    """
    import numpy as np  # here, so that building a configuration (and the command line's help) needs no numpy

    root = np.sqrt(np.maximum(overlap_m, 0.0))
    return pair.k_n_N_m32 * overlap_m * root + pair.gamma_n * approach_speed_m_s * root


def restitution_coefficient(pair: PairCoefficients, impact_speed_m_s: float) -> float:
    """Restitution of one head-on impact under Eq. (6), by integrating the contact ODE.

    m* a'' = -F_n(a, a'), a(0) = 0, a'(0) = v; the contact ends when the
    overlap returns to zero; e = -a'(end)/v. Uses scipy's adaptive RK45 with
    tight tolerances, independent of any DEM time step.
    """
    from scipy.integrate import solve_ivp

    v0 = float(impact_speed_m_s)
    m = pair.m_eff_kg

    def rhs(_t, y):
        a, adot = y
        return [adot, -normal_force(pair, a, adot) / m]

    def separated(_t, y):
        return y[0]

    separated.terminal = True
    separated.direction = -1
    t_c = hertz_contact_time_s(pair, v0)
    sol = solve_ivp(
        rhs,
        (0.0, 20.0 * t_c),
        [0.0, v0],
        events=separated,
        rtol=1e-10,
        atol=[1e-15, 1e-12],
        max_step=t_c / 200.0,
        first_step=t_c / 1e5,
    )
    if not sol.t_events[0].size:
        return 0.0  # the pair sticks: no rebound within 20 contact times
    return float(-sol.y_events[0][0][1] / v0)
