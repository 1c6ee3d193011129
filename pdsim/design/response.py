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
from pdsim.model.primary import GRAVITY_M_S2, PrimarySystem

GRID = 240
"""A_gamma values searched for fixed points at each frequency."""
DRAWS = 48
"""Posterior draws of the surfaces for the band."""


LARGEST = 1e12
"""The largest mass (kg), stiffness (N/m), damping (N s/m) or g (m/s^2) a primary is taken with: far above
any structure's, far below where w^2 M overflows."""


def number(value, where: str, positive: bool = True, largest: float = LARGEST) -> float:
    """``value`` as a float, checked to be a finite number (not a bool, not a string) above zero (or at
    least zero) and at most ``largest``; a ConfigError naming ``where`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(where, f"must be a number, got {type(value).__name__} {value!r}")
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x) or not (x > 0 if positive else x >= 0) or x > largest:
        raise ConfigError(where, f"must be {'above' if positive else 'at least'} zero and at most {largest:g}, "
                          f"got {value!r}")
    return x


def primary_of(fields: dict) -> PrimarySystem:
    """The structure of a configuration's ``primary`` fields (``RunConfig.primary.model_dump()``, as a
    surface keeps them in ``damper["primary"]``), the runs' own :class:`~pdsim.model.primary.PrimarySystem`;
    a ConfigError naming the field missing or wrong. Fields it does not know are left alone (a surface
    file may carry more), and without g it takes the runs' (:data:`~pdsim.model.primary.GRAVITY_M_S2`, the
    paper's 9.8 m/s^2), so the response is computed with the g its surfaces were measured under."""
    if not isinstance(fields, dict):
        raise ConfigError("primary", "must be a table of mass_kg, stiffness_N_m, damping_N_s_m (and gravity_m_s2), "
                          f"got {type(fields).__name__}")
    for name in ("mass_kg", "stiffness_N_m", "damping_N_s_m"):
        if name not in fields:
            raise ConfigError(f"primary.{name}", "is missing")
    return PrimarySystem(mass_kg=number(fields["mass_kg"], "primary.mass_kg"),
                         stiffness_N_m=number(fields["stiffness_N_m"], "primary.stiffness_N_m"),
                         damping_N_s_m=number(fields["damping_N_s_m"], "primary.damping_N_s_m", positive=False),
                         gravity_m_s2=number(fields.get("gravity_m_s2", GRAVITY_M_S2), "primary.gravity_m_s2"))


def structure_of(primary: PrimarySystem, excitation: str = "base", modes=()):
    """What a run's ``primary`` drives the damper with, for the harmonic balance: the primary itself, or its
    structure of modes (:class:`pdsim.model.modes.Structure`; ``modes``, a modal table's, in place of its
    own), whose participations are the force's shapes psi under a force, as in the runs (docs/model.md)."""
    if modes:
        primary = primary.replace(modes=tuple(modes))
    if not primary.modes:
        return primary
    from pdsim.model import modes

    shapes = tuple(m.participation for m in primary.modes) if excitation == "force" else None
    return modes.Structure(primary.modes, primary.gravity_m_s2, shapes)


def damper_mass(m_kg, eta, measured_on_kg: float):
    """The damper's complex mass m_d = (M + m) e^{-i atan eta} - M (M: the primary it was measured on)."""
    return (measured_on_kg + np.asarray(m_kg)) * np.exp(-1j * np.arctan(np.asarray(eta))) - measured_on_kg


def amplitude(primary, omega, load, level: float, excitation: str):
    """Z of the primary carrying the complex mass ``load`` (0: none), at angular frequency ``omega``; a
    structure of several modes (:class:`pdsim.model.modes.Structure`) answers for its damper's point."""
    if not isinstance(primary, PrimarySystem):
        return primary.response(omega, load, level, excitation)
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


def _predicted_g(surface, primary, w: float, accel_g, f: float, m_over_mp, eta_ratio, level: float,
                 excitation: str):
    """The A_gamma/g the surfaces' (m, eta) at ``accel_g`` make the primary move with: the harmonic
    balance's map, whose fixed points are the response."""
    load = _load(surface, accel_g, f, m_over_mp, eta_ratio)
    return w**2 * np.abs(amplitude(primary, w, load, level, excitation)) / primary.gravity_m_s2


def fixed_points(surface, primary, f: float, accel_g, m_over_mp, eta_ratio, level: float, excitation: str):
    """(A_gamma/g, stable) of every fixed point at ``f`` on the grid ``accel_g``, the surfaces' values there
    being ``m_over_mp`` and ``eta_ratio`` (their means, a draw, or a surface bent by a design's what-if)."""
    w = 2.0 * math.pi * f
    return _crossings(accel_g, _predicted_g(surface, primary, w, accel_g, f, m_over_mp, eta_ratio, level, excitation))


def means(surface, accel_g, f: float):
    """(m/m_p, eta/(m_p/M)) of the surfaces' means at ``accel_g``, all at frequency ``f``."""
    freq = np.full(np.shape(accel_g), f)
    return (surface.predict("m_over_mp", accel_g, freq, std=False, check=False),
            surface.predict("eta_over_mass_ratio", accel_g, freq, std=False, check=False))


def searched(surface, f: float) -> np.ndarray:
    """The A_gamma/g searched for fixed points at ``f``: the grid's part inside the sampled region."""
    grid = np.geomspace(surface.accel_g.min(), surface.accel_g.max(), GRID)
    inside = surface.inside(grid, np.full(GRID, f))
    if inside.sum() < 2:
        raise ConfigError("band", f"{f:.4g} Hz is outside the frequencies the surface sampled "
                          f"({surface.frequency_hz.min():.4g}-{surface.frequency_hz.max():.4g} Hz)")
    return grid[inside]


def predict(surface, primary, frequencies_hz, level: float, excitation: str = "base",
            draws: int = DRAWS, seed: int = 0, progress=None):
    """The predicted response at each frequency: a table (pandas) of every fixed point, with the
    undamped and the rigid-mass responses, and the band of each fixed point over the draws. ``primary``: a
    :class:`~pdsim.model.primary.PrimarySystem` or a structure of several modes
    (:class:`~pdsim.model.modes.Structure`), whose damper point's A_gamma is balanced against the surfaces.
    ``progress``: called with (frequencies done, frequencies in all) after each."""
    import pandas as pd

    if excitation not in ("base", "force"):
        raise ConfigError("excitation", f"must be base or force, got {excitation!r}")
    if not level > 0:
        raise ConfigError("level", f"must be positive, got {level!r}")
    g = primary.gravity_m_s2
    mp = surface.damper["mp_kg"]
    rows = []
    frequencies = np.asarray(frequencies_hz, dtype=float)
    for done, f in enumerate(frequencies):
        if progress is not None and done:
            progress(done, len(frequencies))
        w = 2.0 * math.pi * f
        none = abs(amplitude(primary, w, 0.0, level, excitation))
        rigid = abs(amplitude(primary, w, mp, level, excitation))
        base = {"frequency_hz": f, "undamped_z_m": none, "rigid_z_m": rigid}
        a = searched(surface, f)
        freq = np.full(len(a), f)
        m_mean, e_mean = means(surface, a, f)
        roots = _crossings(a, _predicted_g(surface, primary, w, a, f, m_mean, e_mean, level, excitation))
        m_draws = surface.sample("m_over_mp", a, freq, draws, seed)
        e_draws = surface.sample("eta_over_mass_ratio", a, freq, draws, seed + 1)
        drawn = [[r for r, _ in _crossings(a, _predicted_g(surface, primary, w, a, f, m_d, e_d, level, excitation))]
                 for m_d, e_d in zip(m_draws, e_draws)]
        if not roots:
            rows.append({**base, "branch": 0, "accel_g": math.nan, "z_m": math.nan, "phase_rad": math.nan,
                         "accel_lo_g": math.nan, "accel_hi_g": math.nan, "stable": False,
                         "note": f"no fixed point in A_gamma/g {a.min():.3g}-{a.max():.3g}: the response lies "
                                 "outside the sampled accelerations"})
            continue
        for branch, (root, stable) in enumerate(roots):
            near = [min(d, key=lambda r: abs(r - root)) for d in drawn if d]
            lo, hi = (np.percentile(near, [16, 84]) if near else (math.nan, math.nan))
            m_r, e_r = map(float, means(surface, root, f))
            z = amplitude(primary, w, _load(surface, root, f, m_r, e_r), level, excitation)
            rows.append({**base, "branch": branch, "accel_g": root, "z_m": root * g / w**2,
                         "phase_rad": float(np.angle(z)), "accel_lo_g": float(lo), "accel_hi_g": float(hi),
                         "stable": stable, "m_over_mp": m_r, "eta_over_mass_ratio": e_r, "note": ""})
    if progress is not None:
        progress(len(frequencies), len(frequencies))
    return pd.DataFrame(rows)


PEAK_POINTS = 81
"""Frequencies across a band searched for its peak."""
PEAK_WINDOW = 4
"""Grid steps either side of the mean peak over which the surfaces are drawn jointly for its error."""
DRAW_GRID = 60
"""A_gamma/g values a frequency's fixed points are searched on in each joint draw."""


@dataclass(frozen=True)
class Peak:
    """The highest stable response in a band: its frequency (Hz), amplitude Z (m) and A_gamma/g, the
    first two with their errors (half the 16-84 % spread over joint draws of the surfaces: the draws'
    peaks have a long upper tail where a draw moves a jump, which a standard deviation would follow);
    and the primary alone's peak in the band."""

    frequency_hz: float
    frequency_err_hz: float
    z_m: float
    z_err_m: float
    accel_g: float
    alone_z_m: float
    alone_frequency_hz: float

    @property
    def reduction(self) -> float:
        """1 - Z/Z_alone: the share of the primary alone's peak the damper takes off."""
        return 1.0 - self.z_m / self.alone_z_m


def top(surface, primary, grids: dict, level, excitation, draw=None):
    """(f, A_gamma/g, Z) of the highest stable fixed point over the frequencies of ``grids`` (f -> the
    A_gamma/g searched there) under the mean surfaces, or under ``draw`` (f -> (m/m_p, eta ratio) on
    that grid); (f, None, None) at the first frequency that has none."""
    best = None
    for f, a in grids.items():
        w = 2.0 * math.pi * f
        m, e = means(surface, a, f) if draw is None else draw[f]
        roots = [r for r, stable in fixed_points(surface, primary, f, a, m, e, level, excitation) if stable]
        if not roots:
            return f, None, None
        z = max(roots) * primary.gravity_m_s2 / w**2
        if best is None or z > best[2]:
            best = (f, max(roots), z)
    return best


def _side(surface, primary, f: float, level: float, excitation: str) -> str:
    """Where the response at ``f`` lies when no fixed point is inside the surface: below or above it."""
    a = searched(surface, f)
    m, e = means(surface, a, f)
    h = _predicted_g(surface, primary, 2.0 * math.pi * f, a, f, m, e, level, excitation) - a
    if (h < 0).all():
        return "below"
    return "above" if (h > 0).all() else "at an unstable crossing of"


def peak(surface, primary, band_hz, level: float, excitation: str = "base", points: int = PEAK_POINTS,
         draws: int = DRAWS, seed: int = 0) -> Peak:
    """The response's peak in ``band_hz`` = (low, high): the highest stable fixed point over ``points``
    frequencies (the top of the upper branch where the response jumps). Its error is the spread of the
    same peak over ``draws`` joint draws of both surfaces on the frequencies near it, so that a draw is
    one consistent surface, not a new one at each frequency. A ConfigError naming ``band`` if the band,
    or the response anywhere in it, lies outside the sampled region."""
    lo, hi = map(float, band_hz)
    if not 0 < lo < hi:
        raise ConfigError("band", f"needs 0 < low < high, got {band_hz!r}")
    if not level > 0:
        raise ConfigError("level", f"must be positive, got {level!r}")
    frequencies = np.linspace(lo, hi, points)
    mean = top(surface, primary, {f: searched(surface, f) for f in frequencies}, level, excitation)
    if mean[1] is None:
        raise ConfigError("band", f"at {mean[0]:.4g} Hz the response has no stable fixed point inside the sampled "
                          f"accelerations (A_gamma/g {surface.accel_g.min():.3g}-{surface.accel_g.max():.3g}): it "
                          f"lies {_side(surface, primary, mean[0], level, excitation)} the surface")
    f_peak, a_peak, z_peak = mean
    k = int(np.argmin(np.abs(frequencies - f_peak)))
    near = frequencies[max(0, k - PEAK_WINDOW): k + PEAK_WINDOW + 1]
    # a coarser search for the draws: the joint draw's cost grows as the cube of its points
    grids = {f: a[:: max(1, len(a) // DRAW_GRID)] for f, a in ((f, searched(surface, f)) for f in near)}
    a_all = np.concatenate([grids[f] for f in near])
    f_all = np.concatenate([np.full(len(grids[f]), f) for f in near])
    m_draws = surface.sample("m_over_mp", a_all, f_all, draws, seed)
    e_draws = surface.sample("eta_over_mass_ratio", a_all, f_all, draws, seed + 1)
    bounds = np.cumsum([0] + [len(grids[f]) for f in near])
    tops = []
    for m_d, e_d in zip(m_draws, e_draws):
        draw = {f: (m_d[bounds[i]:bounds[i + 1]], e_d[bounds[i]:bounds[i + 1]]) for i, f in enumerate(near)}
        found = top(surface, primary, grids, level, excitation, draw)
        if found[1] is not None:
            tops.append((found[0], found[2]))
    if len(tops) > 2:
        lo_q, hi_q = np.percentile(np.array(tops), [16, 84], axis=0)
        f_err, z_err = 0.5 * (hi_q - lo_q)
    else:
        f_err = z_err = math.nan
    # the peak's frequency is known to the search's step at best
    f_err = max(f_err, (hi - lo) / (points - 1) / math.sqrt(12.0))
    fine = np.linspace(lo, hi, 20 * points)
    alone = np.abs(amplitude(primary, 2.0 * math.pi * fine, 0.0, level, excitation))
    return Peak(float(f_peak), float(f_err), float(z_peak), float(z_err), float(a_peak), float(alone.max()),
                float(fine[int(alone.argmax())]))
