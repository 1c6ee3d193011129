"""The structure's frequency response with the damper, by harmonic balance on the surfaces of m and eta.

At the fundamental, Eqs. (8)-(11) make the force through the spring and dashpot F = (M + m) e^{-i delta}
times the acceleration, tan delta = eta, M the primary mass the surfaces were measured on. So the
damper acts as the complex mass m_d = (M + m) e^{-i delta} - M (its real part the apparent mass, its
imaginary part the loss), which a primary (M', K', C') carries. With z = Z e^{i w t}:

    base excitation u = U cos w t:   Z = (K' + i w C') U / (K' + i w C' - w^2 (M' + m_d))
    a force F_0 cos w t on the mass: Z = F_0 / (K' + i w C' - w^2 (M' + m_d))

m and eta depend on the motion, A_gamma = w^2 |Z|, so at each frequency the response is a fixed point:
every A_gamma in the sampled region at which w^2 |Z(m(A_gamma), eta(A_gamma))| = A_gamma. There can be
several (the branches of a jump); a branch is stable where the predicted A_gamma grows more slowly
than A_gamma itself through the crossing. The band is the spread of the fixed points over draws of the
surfaces' posterior.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pdsim.errors import ConfigError

GRID = 240
"""A_gamma values searched for fixed points at each frequency."""
DRAWS = 48
"""Posterior draws of the surfaces for the band."""


@dataclass(frozen=True)
class Primary:
    """The structure: M (kg), K (N/m), C (N s/m), g (m/s^2)."""

    mass_kg: float
    stiffness_N_m: float
    damping_N_s_m: float
    gravity_m_s2: float = 9.81


def damper_mass(m_kg, eta, measured_on_kg: float):
    """The damper's complex mass m_d = (M + m) e^{-i atan eta} - M (M: the primary it was measured on)."""
    return (measured_on_kg + np.asarray(m_kg)) * np.exp(-1j * np.arctan(np.asarray(eta))) - measured_on_kg


def amplitude(primary: Primary, omega, load, level: float, excitation: str):
    """Z of the primary carrying the complex mass ``load`` (0: none), at angular frequency ``omega``."""
    k = primary.stiffness_N_m + 1j * omega * primary.damping_N_s_m
    dynamic = k - omega**2 * (primary.mass_kg + load)
    return (k * level if excitation == "base" else level) / dynamic


def _load(surface, accel_g, frequency_hz, m_over_mp, eta_ratio):
    damper = surface.damper
    mp, measured_on = damper["mp_kg"], damper["primary"]["mass_kg"]
    return damper_mass(m_over_mp * mp, eta_ratio * mp / measured_on, measured_on)


def _crossings(accel_g: np.ndarray, predicted_g: np.ndarray):
    """(A_gamma, stable) where ``predicted_g`` - A_gamma changes sign on the grid, by linear interpolation."""
    h = predicted_g - accel_g
    out = []
    for k in np.flatnonzero(np.sign(h[:-1]) * np.sign(h[1:]) <= 0):
        if h[k] == h[k + 1]:
            continue
        s = h[k] / (h[k] - h[k + 1])
        root = accel_g[k] + s * (accel_g[k + 1] - accel_g[k])
        slope = (predicted_g[k + 1] - predicted_g[k]) / (accel_g[k + 1] - accel_g[k])
        if not out or abs(root - out[-1][0]) > 1e-9:
            out.append((float(root), bool(slope < 1.0)))
    return out


def predict(surface, primary: Primary, frequencies_hz, level: float, excitation: str = "base",
            draws: int = DRAWS, seed: int = 0):
    """The predicted response at each frequency: a table (pandas) of every fixed point, with the
    undamped and the rigid-mass responses, and the band of each fixed point over the draws."""
    import pandas as pd

    if excitation not in ("base", "force"):
        raise ConfigError("excitation", f"must be base or force, got {excitation!r}")
    if not level > 0:
        raise ConfigError("level", f"must be positive, got {level!r}")
    g = primary.gravity_m_s2
    mp = surface.damper["mp_kg"]
    rows = []
    for f in np.asarray(frequencies_hz, dtype=float):
        w = 2.0 * math.pi * f
        none = abs(amplitude(primary, w, 0.0, level, excitation))
        rigid = abs(amplitude(primary, w, mp, level, excitation))
        base = {"frequency_hz": f, "undamped_z_m": none, "rigid_z_m": rigid}
        grid = np.geomspace(surface.accel_g.min(), surface.accel_g.max(), GRID)
        inside = surface.inside(grid, np.full(GRID, f))
        if inside.sum() < 2:
            raise ConfigError("band", f"{f:.4g} Hz is outside the frequencies the surface sampled "
                              f"({surface.frequency_hz.min():.4g}-{surface.frequency_hz.max():.4g} Hz)")
        a = grid[inside]
        freq = np.full(len(a), f)
        m_mean = surface.predict("m_over_mp", a, freq, std=False, check=False)
        e_mean = surface.predict("eta_over_mass_ratio", a, freq, std=False, check=False)
        predicted = w**2 * np.abs(amplitude(primary, w, _load(surface, a, f, m_mean, e_mean), level, excitation)) / g
        roots = _crossings(a, predicted)
        m_draws = surface.sample("m_over_mp", a, freq, draws, seed)
        e_draws = surface.sample("eta_over_mass_ratio", a, freq, draws, seed + 1)
        drawn = []
        for m_d, e_d in zip(m_draws, e_draws):
            p = w**2 * np.abs(amplitude(primary, w, _load(surface, a, f, m_d, e_d), level, excitation)) / g
            drawn.append([r for r, _ in _crossings(a, p)])
        if not roots:
            rows.append({**base, "branch": 0, "accel_g": math.nan, "z_m": math.nan, "phase_rad": math.nan,
                         "accel_lo_g": math.nan, "accel_hi_g": math.nan, "stable": False,
                         "note": f"no fixed point in A_gamma/g {a.min():.3g}-{a.max():.3g}: the response lies "
                                 "outside the sampled accelerations"})
            continue
        for branch, (root, stable) in enumerate(roots):
            near = [min(d, key=lambda r: abs(r - root)) for d in drawn if d]
            lo, hi = (np.percentile(near, [16, 84]) if near else (math.nan, math.nan))
            m_r = float(surface.predict("m_over_mp", root, f, std=False, check=False))
            e_r = float(surface.predict("eta_over_mass_ratio", root, f, std=False, check=False))
            z = amplitude(primary, w, _load(surface, root, f, m_r, e_r), level, excitation)
            rows.append({**base, "branch": branch, "accel_g": root, "z_m": root * g / w**2,
                         "phase_rad": float(np.angle(z)), "accel_lo_g": float(lo), "accel_hi_g": float(hi),
                         "stable": stable, "m_over_mp": m_r, "eta_over_mass_ratio": e_r, "note": ""})
    return pd.DataFrame(rows)
