"""The bending modes of a uniform Euler-Bernoulli cantilever, as the modes of a structure carrying a damper at
its tip (:class:`~pdsim.model.modes.Mode`), driven through its clamped base along the bending direction.

With E I the bending stiffness, rho A the mass per length and L the length, the n-th mode has
w_n = (beta_n L)^2 sqrt(E I / (rho A L^4)), where beta_n L solves cos(beta L) cosh(beta L) = -1
(1.8751, 4.6941, 7.8548, ...), and the shape

    phi_n(x) = [cosh(b x) - cos(b x) - s_n (sinh(b x) - sin(b x))] / sqrt(rho A L),
    s_n = (cosh(b L) + cos(b L)) / (sinh(b L) + sin(b L)),  b = beta_n,

normalised to int_0^L rho A phi_n^2 dx = 1. At the tip phi_n(L) = 2 (-1)^(n+1) / sqrt(rho A L), and the
participation factor of a base motion along the bending direction is Gamma_n = int_0^L rho A phi_n dx =
2 s_n sqrt(rho A L) / (beta_n L); Gamma_n^2 over the beam's mass is the mode's share of it (0.613, 0.188,
0.065 for the first three), the shares summing to 1 over all modes.
"""

from __future__ import annotations

import math

from scipy.optimize import brentq

from pdsim.model.mode import Mode


def beta_l(n: int) -> float:
    """beta_n L, the n-th root of cos(x) cosh(x) = -1 (n >= 1), near (n - 1/2) pi."""
    if n < 1:
        raise ValueError(f"n: modes count from 1, got {n}")
    guess = (n - 0.5) * math.pi
    # cos x + 1/cosh x changes sign once within a quarter period of the guess, for every n
    return brentq(lambda x: math.cos(x) + 1.0 / math.cosh(x), guess - 0.25 * math.pi, guess + 0.25 * math.pi,
                  xtol=1e-15, rtol=1e-15)


def _sigma(bl: float) -> float:
    return (math.cosh(bl) + math.cos(bl)) / (math.sinh(bl) + math.sin(bl))


def modes(count: int, youngs_modulus_pa: float, second_moment_m4: float, mass_per_length_kg_m: float,
          length_m: float, damping_ratio: float) -> tuple[Mode, ...]:
    """The first ``count`` bending modes, their tip shapes and base participation factors, each with
    ``damping_ratio``."""
    for name, value in (("youngs_modulus_pa", youngs_modulus_pa), ("second_moment_m4", second_moment_m4),
                        ("mass_per_length_kg_m", mass_per_length_kg_m), ("length_m", length_m)):
        if not value > 0:
            raise ValueError(f"{name}: must be > 0, got {value!r}")
    root_mass = math.sqrt(mass_per_length_kg_m * length_m)
    scale = math.sqrt(youngs_modulus_pa * second_moment_m4 / (mass_per_length_kg_m * length_m**4))
    out = []
    for n in range(1, count + 1):
        bl = beta_l(n)
        out.append(Mode(frequency_hz=bl**2 * scale / (2.0 * math.pi), damping_ratio=damping_ratio,
                        shape=2.0 * (-1) ** (n + 1) / root_mass,
                        participation=2.0 * _sigma(bl) * root_mass / bl))
    return tuple(out)


def shape_at(n: int, x_over_l: float, mass_kg: float) -> float:
    """phi_n at x = x_over_l L of a beam of ``mass_kg`` = rho A L, 1/sqrt(kg) (for checks and pictures)."""
    bl = beta_l(n)
    b = bl * x_over_l
    return (math.cosh(b) - math.cos(b) - _sigma(bl) * (math.sinh(b) - math.sin(b))) / math.sqrt(mass_kg)
