"""A response objective's operating envelope, as its design file gives it (:mod:`pdsim.design.spec`): the
band and excitation the structure sees, and the grid of accelerations and frequencies each design's
surfaces are fitted over.

The envelope must lie inside the grid: the band inside its frequencies (a surface does not
extrapolate), and the band's edges, where the grains hardly change the response, inside its
accelerations. A design is then scored over the grid by :func:`pdsim.design.objectives.of_response`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from pdsim.errors import ConfigError

EDGE_MARGIN = 1.25
"""How far (a factor) the band's edges may move outside the grid's accelerations before a design file is
refused: the grains change the response there a little, not by this much."""


@dataclass(frozen=True)
class Envelope:
    """A response objective's operating envelope and each design's surface grid."""

    band_hz: tuple[float, float]
    excitation: str
    """base (``level`` the base amplitude U, m) or force (``level`` F_0, N)."""
    level: float
    accel_g: tuple[float, ...]
    frequency_hz: tuple[float, ...]
    modes: tuple = ()
    """The structure of several modes the damper is scored on (``objective.modes_file``, a modal table:
    :mod:`pdsim.model.modal_table`); empty: the primary its surfaces are measured on. Its band picks the
    objective: around one mode, that mode's peak; over several, the largest of their peaks."""
    adaptive: tuple | None = field(default=None, repr=False)
    """(target_peak_error, budget_runs) when each design's surfaces sample themselves to that error of its
    peak (``objective.surface.target_peak_error``, :mod:`pdsim.design.adaptive`) within the budget, over
    the grid's accelerations and the band, instead of running the grid; None: the grid is run. Out of the
    repr, so that a study of a grid keeps its fingerprint."""


def structure(envelope: Envelope, primary):
    """What the envelope's response is computed on: ``primary`` (a :class:`~pdsim.model.primary.PrimarySystem`)
    or, with modes, its structure of them."""
    if not envelope.modes:
        return primary
    from pdsim.design import response

    return response.structure_of(primary, envelope.excitation, envelope.modes)


def read(objective: dict, folder=None) -> Envelope:
    """A response objective's envelope, checked; the band inside the grid's frequencies; a modal table
    relative to ``folder`` (the design file's)."""
    known(objective, ("name", "band_hz", "base_amplitude_m", "force_N", "surface", "modes_file"))
    band = objective.get("band_hz")
    if not (isinstance(band, list) and len(band) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in band)
            and 0 < band[0] < band[1] < math.inf):
        raise ConfigError("objective.band_hz", f"must be [low, high] with 0 < low < high, got {band!r}")
    given = [k for k in ("base_amplitude_m", "force_N") if k in objective]
    if len(given) != 1:
        raise ConfigError("objective.base_amplitude_m", "give the excitation: base_amplitude_m or force_N, one of them")
    level = positive(objective[given[0]], f"objective.{given[0]}")
    grid = objective.get("surface")
    if not isinstance(grid, dict):
        raise ConfigError("objective.surface", "is missing: the accel_g and frequency_hz each design's surfaces are "
                          "fitted over")
    known(grid, ("accel_g", "frequency_hz", "target_peak_error", "budget"), "objective.surface")
    axes = {}
    for key in ("accel_g", "frequency_hz"):
        values = grid.get(key)
        if not (isinstance(values, list) and len(values) >= 2):
            raise ConfigError(f"objective.surface.{key}", f"must list at least two values, got {values!r}")
        axes[key] = tuple(sorted(positive(v, f"objective.surface.{key}") for v in values))
    from pdsim.design.surrogate import MIN_POINTS

    if len(axes["accel_g"]) * len(axes["frequency_hz"]) < MIN_POINTS:
        raise ConfigError("objective.surface", f"has {len(axes['accel_g']) * len(axes['frequency_hz'])} points; a "
                          f"surface needs at least {MIN_POINTS}")
    f_lo, f_hi = axes["frequency_hz"][0], axes["frequency_hz"][-1]
    if band[0] < f_lo or band[1] > f_hi:
        raise ConfigError("objective.band_hz", f"{band[0]:g}-{band[1]:g} Hz is outside the frequencies each design's "
                          f"surface samples ({f_lo:g}-{f_hi:g} Hz, objective.surface.frequency_hz): a surface does not "
                          "extrapolate")
    return Envelope((float(band[0]), float(band[1])), "base" if given[0] == "base_amplitude_m" else "force", level,
                    axes["accel_g"], axes["frequency_hz"], _modes(objective.get("modes_file"), folder),
                    _adaptive(grid))


def _adaptive(grid: dict):
    """``objective.surface``'s target_peak_error and budget (runs a design's surfaces may spend), checked; None
    without a target."""
    if "target_peak_error" not in grid:
        if "budget" in grid:
            raise ConfigError("objective.surface.budget", "is the budget of surfaces that sample themselves: give "
                              "objective.surface.target_peak_error with it")
        return None
    from pdsim.design.adaptive import BUDGET_RUNS

    target = grid["target_peak_error"]
    if isinstance(target, bool) or not isinstance(target, (int, float)) or not 0 < target < 1:
        raise ConfigError("objective.surface.target_peak_error", f"must be a relative error between 0 and 1 (0.02 is "
                          f"2 %), got {target!r}")
    budget = grid.get("budget", BUDGET_RUNS)
    if isinstance(budget, bool) or not isinstance(budget, int) or not 1 <= budget <= 100_000:
        raise ConfigError("objective.surface.budget", f"must be a whole number of runs, 1 to 100000, got {budget!r}")
    return float(target), budget


def _modes(name, folder) -> tuple:
    if name is None:
        return ()
    if not isinstance(name, str) or not name.strip():
        raise ConfigError("objective.modes_file", f"must name a modal table (CSV or TOML), got {name!r}")
    from pathlib import Path

    from pdsim.model import modal_table

    path = Path(name).expanduser()
    if folder is not None and not path.is_absolute():
        path = Path(folder) / path
    return tuple(modal_table.read(path))


def check_edges(envelope: Envelope, config, key: str | None = None,
                grid: str = "objective.surface.accel_g") -> None:
    """Refuse an excitation that puts the band's edges outside the grid's accelerations, for the structure
    alone and with the grains as a rigid mass alike: there, off the resonance, the grains cannot bring
    the response back inside (a level in millimetres given as metres lands here). ``key`` and ``grid``:
    how the refusal names the excitation and the accelerations (a design file's keys by default)."""
    from pdsim.design import response

    primary = structure(envelope, response.primary_of(config.primary.model_dump()))
    g = primary.gravity_m_s2
    lo, hi = envelope.accel_g[0], envelope.accel_g[-1]
    if key is None:
        key = "objective.base_amplitude_m" if envelope.excitation == "base" else "objective.force_N"
    for f in envelope.band_hz:
        w = 2.0 * math.pi * f
        a = [w**2 * abs(response.amplitude(primary, w, load, envelope.level, envelope.excitation)) / g
             for load in (0.0, config.particles_mass_kg)]
        if max(a) < lo / EDGE_MARGIN or min(a) > hi * EDGE_MARGIN:
            side = "below" if max(a) < lo else "above"
            raise ConfigError(key, f"at the band's edge {f:g} Hz the structure moves at about {min(a):.3g}-{max(a):.3g} "
                              f"g, {side} the accelerations the surface samples ({lo:g}-{hi:g} g, "
                              f"{grid}): the envelope lies outside the surface")


def known(table: dict, keys: tuple[str, ...], where: str = "objective") -> None:
    """A ConfigError naming the first key of ``table`` (at ``where`` in the file) not among ``keys``."""
    unknown = sorted(set(table) - set(keys))
    if unknown:
        kind = f" of a {table['name']} objective" if "name" in table else ""
        raise ConfigError(f"{where}.{unknown[0]}", f"is not a key{kind}; known: {', '.join(keys)}")


def positive(value, key: str) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not 0 < value < math.inf:
        raise ConfigError(key, f"must be a positive finite number, got {value!r}")
    return float(value)
