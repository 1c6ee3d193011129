"""Render a :class:`RunConfig` into the text of a LIGGGHTS input deck and its meshes.

``render(config)`` returns ``{file name: text}`` and writes nothing; the run
directory code writes it. Jinja runs with ``StrictUndefined``, so a misspelt
name is an error here instead of a stray ``$name`` that LIGGGHTS would read as
one of its own variables.
"""

from __future__ import annotations

import math
import os
from functools import lru_cache
from pathlib import Path

import jinja2
import numpy as np

from . import __version__, geometry, primary
from .config import RunConfig

DECK_NAME = "in.pdsim"
SENTINEL = "PDSIM_COMPLETE"
"""Printed by the deck's last line: a run is complete when LIGGGHTS exits 0 *and* printed this."""

TEMPLATE_DIR = Path(os.environ.get("PDSIM_TEMPLATES", Path(__file__).resolve().parent.parent / "templates"))

PROGRESS_LINES = 200
"""Thermo lines per run, read back for the progress display."""


NEIGH_ONE = 100
"""Most neighbours of one sphere LIGGGHTS may list: spheres within d + skin and mesh triangles,
at most about 12 + 10 here; LIGGGHTS stops with an error, never silently, if it overflows."""
NEIGH_PAGE = 10 * NEIGH_ONE
"""Neighbour page size: LIGGGHTS requires at least ten times NEIGH_ONE and adds pages as needed."""


def _finite(value) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"non-finite number {value!r} in a deck")
    return value


def _num(value) -> str:
    """Shortest text that reads back as the same double."""
    return repr(_finite(value))


def _fast_num(value) -> str:
    """15 significant digits, for expressions LIGGGHTS parses every step.

    glibc's strtod takes a slow multi-precision path for the 17-digit texts of
    :func:`_num`; 15 digits are within a few units in the last place of the
    double, so a phase error stays below 1e-10 rad after 1e8 steps.
    """
    return f"{_finite(value):.15g}"


@lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["num"] = _num
    env.filters["fastnum"] = _fast_num
    return env


MODEL_MODULES = ("config.py", "contact.py", "primary.py", "geometry.py", "deck.py")
"""The modules that turn a RunConfig into the numbers of the deck (and of the native engine's
parameters): a change in any of them changes what a run computes."""


def template_digest() -> str:
    """Hash of the templates and of :data:`MODEL_MODULES`: part of a run's identity.

    A new template, or a new wall height or contact conversion, is a new run, never a
    silently reused one.
    """
    import hashlib

    h = hashlib.sha256()
    package = Path(__file__).resolve().parent
    for path in [*sorted(TEMPLATE_DIR.glob("*.j2")), *(package / name for name in MODEL_MODULES)]:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _matrix(pp: float, pw: float) -> str:
    """2x2 per-type-pair table: 1-1 particle pair, 1-2 particle-wall (2-2 is never used)."""
    m = np.full((2, 2), pp)
    m[0, 1] = m[1, 0] = pw
    return " ".join(_num(v) for v in m.ravel())


def initial_state(config: RunConfig) -> tuple[float, float]:
    """Box position and velocity (lab frame) at the start of the drive, t = 0.

    Coupled: the linear steady state of the rigidly loaded oscillator (so the
    transient is short). Kinematic: z = z0 + A sin(w t) with z0 the rest
    position, so z'(0) = A w.
    """
    load = config.particles_mass_kg
    if config.drive == "coupled":
        return primary.steady_state(config.primary, load, config.omega_rad_s, config.drive_amplitude_m, 0.0)
    return primary.static_position_m(config.primary, load), config.drive_amplitude_m * config.omega_rad_s


def context(config: RunConfig) -> dict:
    """Every value the templates use, computed from the configuration."""
    positions_box = geometry.initial_positions(config)
    box = geometry.box_for(config, positions_box)
    z0, v0 = initial_state(config)
    d = config.material.diameter_m
    excursion = 3.0 * config.target_accel_g * config.primary.gravity_m_s2 / config.omega_rad_s**2
    positions = positions_box + np.array([0.0, 0.0, z0])
    pp, pw = config.pair_particle.liggghts_table(), config.pair_wall.liggghts_table()
    proxy_x = box.width_x_m + 3.0 * d
    steps_per_period = config.steps_per_period
    phase_per_step = 2.0 * math.pi / steps_per_period
    omega = config.omega_rad_s
    phase0 = math.fmod(phase_per_step * config.settle_steps, 2.0 * math.pi)
    K, C = config.primary.stiffness_N_m, config.primary.damping_N_s_m
    psi = math.atan2(C * omega, K)
    return {
        "version": __version__,
        "confinement": config.confinement,
        "drive": config.drive,
        "coupled": config.drive == "coupled",
        "strict_1d": config.strict_1d,
        "limit_force": config.limit_force,
        "n_particles": config.n_particles,
        "positions": positions.tolist(),
        "diameter_m": d,
        "density_kg_m3": config.material.density_kg_m3,
        "tables": {name: _matrix(pp[name], pw[name]) for name in pp},
        "domain": {
            "xlo": -2.0 * d,
            "xhi": proxy_x + 2.0 * d,
            "ylo": -2.0 * d,
            "yhi": box.width_y_m + 2.0 * d,
            "zlo": z0 - excursion - 0.01,
            "zhi": z0 + excursion + box.height_m + 0.01,
        },
        "skin_m": 0.1 * d,
        "neigh_one": NEIGH_ONE,
        "neigh_page": NEIGH_PAGE,
        "floor_z0_m": z0,
        "v0_m_s": v0,
        "proxy": {
            "id": config.n_particles + 1,
            "x": proxy_x,
            "y": box.width_y_m / 2.0,
            "z": z0,
            "density": config.primary.mass_kg / (math.pi / 6.0 * d**3),
        },
        "K": config.primary.stiffness_N_m,
        "C": config.primary.damping_N_s_m,
        "U": config.drive_amplitude_m,
        "U_dot": config.drive_amplitude_m * omega,
        "A": config.drive_amplitude_m,
        "omega": omega,
        "g": config.primary.gravity_m_s2,
        "weight_N": config.primary.mass_kg * config.primary.gravity_m_s2,
        "phase_per_step": phase_per_step,
        "phase0": phase0,
        # K U cos(theta) - C U w sin(theta) = B cos(theta + psi): one cosine in the per-step expression
        "base_force_N": config.drive_amplitude_m * math.hypot(K, C * omega),
        "base_phase_rad": psi,
        "base_phase0": (phase0 - psi) % (2.0 * math.pi),
        "tether_z_m": -config.primary.mass_kg * config.primary.gravity_m_s2 / K,
        "period_s": config.period_s,
        "dt_s": config.dt_s,
        "settle_steps": config.settle_steps,
        "settle_drag_N_s_m": (
            config.material.particle_mass_kg / config.settle_drag_s if config.settle_drag_s > 0 else 0.0
        ),
        "drive_steps": config.drive_steps,
        "drive_periods": config.drive_periods,
        "steps_per_period": steps_per_period,
        "steps_per_sample": config.steps_per_sample,
        "thermo_every": max(config.steps_per_sample, config.total_steps // PROGRESS_LINES),
        "sentinel": SENTINEL,
        "box": box,
    }


def render(config: RunConfig) -> dict[str, str]:
    """The deck and its two mesh files, as ``{file name: text}``."""
    ctx = context(config)
    env = environment()
    box = ctx["box"]
    files = {
        DECK_NAME: env.get_template("damper.in.j2").render(ctx),
        "floor.stl": env.get_template("mesh.stl.j2").render(name="floor", facets=geometry.floor_triangles(box)),
    }
    if not config.strict_1d:
        files["walls.stl"] = env.get_template("mesh.stl.j2").render(
            name="walls", facets=geometry.wall_triangles(box)
        )
    return files
