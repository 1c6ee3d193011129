"""The run-time arguments of the native kernels, built from a :class:`~pdsim.config.RunConfig`.

Every number comes from the same functions that render the LIGGGHTS deck
(:func:`pdsim.deck.context`: initial lattice, box, domain, initial state,
neighbour skin; :mod:`pdsim.contact`: the coefficients of Eqs. 6-7), so the two
engines cannot be set up differently. The namedtuples are plain data that
numba passes into compiled code by value; all fields are converted to one
type (float, int or bool) so the cached compiled signatures stay the same.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from .. import deck
from ..config import RunConfig
from ..contact import PairCoefficients

INERTIA_FACTOR = 0.4
"""I = 0.4 m R^2, a solid sphere (LIGGGHTS's fix nve/sphere)."""

Spheres = namedtuple("Spheres", "radius mass inertia gravity strict_1d")
"""Identical spheres; ``strict_1d``: no rotation and no lateral force (section 3)."""

Contact = namedtuple("Contact", "k_n gamma_n gamma_s friction limit_force")
"""Eq. (6)-(7) coefficients of one kind of pair: F_n = k_n a^3/2 - gamma_n sqrt(a) v_n,
F_t = -min(gamma_s sqrt(a) |v_t|, mu |F_n|) along v_t; ``limit_force`` clips F_n at zero."""

Walls = namedtuple("Walls", "width_x width_y height lateral")
"""Inner size of the open box; ``lateral`` False in strict 1D (floor only)."""

Domain = namedtuple("Domain", "xlo xhi ylo yhi zlo zhi")
"""Fixed lab-frame region; a sphere that leaves it is lost, as in LIGGGHTS."""

Drive = namedtuple(
    "Drive",
    "coupled dt settle_steps steps_per_period steps_per_sample mass stiffness damping gravity "
    "amplitude omega z0 v0 skin settle_drag",
)
"""The primary system of Eqs. (1)-(4) (M, K, C, g, U, w) or the kinematic drive (amplitude A),
the time grid, the state (z0, v0) at the start of the drive, the neighbour-list skin and the
settling drag coefficient c of -c v (N s/m, settling phase only)."""


def contact_of(pair: PairCoefficients, limit_force: bool) -> Contact:
    return Contact(float(pair.k_n_N_m32), float(pair.gamma_n), float(pair.gamma_s), float(pair.friction),
                   bool(limit_force))


@dataclass(frozen=True)
class Problem:
    """Everything the kernels need for one run."""

    spheres: Spheres
    pair: Contact
    wall: Contact
    walls: Walls
    domain: Domain
    drive: Drive
    positions: np.ndarray
    """Initial sphere centres (N, 3), lab frame."""

    @property
    def arguments(self) -> tuple:
        """The trailing parameter arguments of :func:`pdsim.native.kernels.advance`."""
        return self.spheres, self.pair, self.wall, self.walls, self.domain, self.drive


def build(config: RunConfig) -> Problem:
    ctx = deck.context(config)
    material = config.material
    mass = float(material.particle_mass_kg)
    radius = float(material.radius_m)
    box = ctx["box"]
    p = config.primary
    spheres = Spheres(radius, mass, INERTIA_FACTOR * mass * radius**2, float(p.gravity_m_s2), bool(config.strict_1d))
    walls = Walls(float(box.width_x_m), float(box.width_y_m), float(box.height_m), not config.strict_1d)
    domain = Domain(*(float(ctx["domain"][k]) for k in ("xlo", "xhi", "ylo", "yhi", "zlo", "zhi")))
    drive = Drive(
        coupled=config.drive == "coupled",
        dt=float(config.dt_s),
        settle_steps=int(config.settle_steps),
        steps_per_period=int(config.steps_per_period),
        steps_per_sample=int(config.steps_per_sample),
        mass=float(p.mass_kg),
        stiffness=float(p.stiffness_N_m),
        damping=float(p.damping_N_s_m),
        gravity=float(p.gravity_m_s2),
        amplitude=float(config.drive_amplitude_m),
        omega=float(config.omega_rad_s),
        z0=float(ctx["floor_z0_m"]),
        v0=float(ctx["v0_m_s"]),
        skin=float(ctx["skin_m"]),
        settle_drag=float(ctx["settle_drag_N_s_m"]) if config.n_particles else 0.0,
    )
    positions = np.array(ctx["positions"], dtype=float).reshape(-1, 3)
    return Problem(
        spheres=spheres,
        pair=contact_of(config.pair_particle, config.limit_force),
        wall=contact_of(config.pair_wall, config.limit_force),
        walls=walls,
        domain=domain,
        drive=drive,
        positions=positions,
    )
