"""The completely inelastic bouncing-ball model (IBBM), Eqs. (12)-(14).

All of the particle mass m_p moves as one ball that lands with zero
restitution, periodically, on the floor (Masmoudi et al., section 6.2).
Functions take the dimensionless acceleration Gamma = A_gamma/g and return
values scaled by the mass ratio m_p/M (loss factor) or by m_p (mass).
"""

from __future__ import annotations

import numpy as np


def loss_factor_over_mass_ratio(accel_g):
    """Eq. (12): eta/(m_p/M) = (1/(2 Gamma)) [1 + cos(arcsin(1/Gamma) + 2 Gamma)]^2, for Gamma >= 1.

    The paper states it valid for Gamma >~ 3.
    """
    gamma = np.asarray(accel_g, dtype=float)
    if np.any(gamma < 1.0):
        raise ValueError("Eq. (12) needs A_gamma/g >= 1 (the ball never leaves the floor below)")
    value = (1.0 + np.cos(np.arcsin(1.0 / gamma) + 2.0 * gamma)) ** 2 / (2.0 * gamma)
    return float(value) if value.ndim == 0 else value


def loss_factor_bound_over_mass_ratio(accel_g):
    """Eq. (13): the upper bound of Eq. (12), eta/(m_p/M) = 2/Gamma."""
    gamma = np.asarray(accel_g, dtype=float)
    value = 2.0 / gamma
    return float(value) if value.ndim == 0 else value


def apparent_mass_over_mp(accel_g):
    """Eq. (14) with unit prefactor, as drawn in Figs. 2 and 4: m/m_p = 1 for Gamma < 1, else 1/Gamma."""
    gamma = np.asarray(accel_g, dtype=float)
    value = np.where(gamma < 1.0, 1.0, 1.0 / np.maximum(gamma, 1e-300))
    return float(value) if value.ndim == 0 else value


def loss_factor_zeros(count: int = 3) -> list[float]:
    """Gamma where Eq. (12) vanishes: arcsin(1/Gamma) + 2 Gamma = (2k + 1) pi, k = 1, 2, ...

    The paper quotes 4.6, 7.8 and 10.6; the formula as printed puts the third
    at 10.95.
    """
    from scipy.optimize import brentq  # scipy.optimize takes a second to import; only this needs it

    zeros = []
    k = 1
    while len(zeros) < count:
        target = (2 * k + 1) * np.pi

        def f(g, target=target):
            return np.arcsin(1.0 / g) + 2.0 * g - target

        lo, hi = max(1.0, (target - np.pi / 2) / 2.0), target / 2.0
        if f(lo) < 0 < f(hi):
            zeros.append(float(brentq(f, lo, hi, xtol=1e-12)))
        k += 1
    return zeros
