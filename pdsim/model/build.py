"""The engine-neutral model of one run, derived from a RunConfig once.

:func:`setup` turns a configuration into everything an engine needs to
integrate Eqs. (1)-(7): the spheres and their initial lattice, the box and its
walls, the pair coefficients of Eqs. (6)-(7), the primary system of
Eqs. (1)-(4) and its drive, the time grid, the settling drag, the region in
which a sphere counts as present, the neighbour skin. The LIGGGHTS deck
renderer and the native engine both read a :class:`Setup` and nothing else of
each other, so they cannot be set up differently.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from pdsim.model import contact, drive, geometry, placement, primary, timestep
from pdsim.model.config import RunConfig
from pdsim.model.contact import PairCoefficients
from pdsim.model.geometry import Box
from pdsim.model.primary import PrimarySystem
from pdsim.model.timegrid import TimeGrid

INERTIA_FACTOR = 0.4
"""I = 0.4 m R^2, a solid sphere (LIGGGHTS's fix nve/sphere)."""

SKIN_DIAMETERS = 0.1
"""Neighbour-list skin, in sphere diameters."""

PROXY_GAP_DIAMETERS = 3.0
"""The LIGGGHTS engine keeps the primary mass as an atom this far beyond the box's x wall; the
region below leaves room for it, and the native engine uses the same region, so a sphere that
flies off is lost at the same place in both."""


@dataclass(frozen=True)
class Spheres:
    """The spheres: identical (the paper's), or of several classes (:mod:`pdsim.model.grains`);
    ``strict_1d``: no rotation and no lateral force (section 3).

    ``radius_m`` is the largest sphere's, ``mass_kg`` the mean mass; ``kinds`` the class of each sphere
    (None: all of one class) and ``classes`` each class's :class:`~pdsim.model.grains.GrainClass`.
    """

    count: int
    radius_m: float
    mass_kg: float
    density_kg_m3: float
    strict_1d: bool
    kinds: np.ndarray | None = field(default=None, compare=False, repr=False)
    classes: tuple = ()

    @property
    def diameter_m(self) -> float:
        return 2.0 * self.radius_m

    @property
    def inertia_kg_m2(self) -> float:
        return INERTIA_FACTOR * self.mass_kg * self.radius_m**2

    @property
    def single(self) -> bool:
        """All of one class (the paper's grains)."""
        return self.kinds is None

    @property
    def radii_m(self) -> np.ndarray:
        """Each sphere's radius (N,)."""
        if self.single:
            return np.full(self.count, self.radius_m)
        return np.array([c.radius_m for c in self.classes])[self.kinds]

    @property
    def masses_kg(self) -> np.ndarray:
        """Each sphere's mass (N,)."""
        if self.single:
            return np.full(self.count, self.mass_kg)
        return np.array([c.mass_kg for c in self.classes])[self.kinds]


@dataclass(frozen=True)
class Domain:
    """Fixed lab-frame region (m); a sphere that leaves it is lost."""

    xlo: float
    xhi: float
    ylo: float
    yhi: float
    zlo: float
    zhi: float


@dataclass(frozen=True)
class ModalDof:
    """One mode of the structure the box rides on (:mod:`pdsim.model.modes`), as the engines integrate it: in
    the modal coordinate of the absolute motion p = q + Gamma u_b (q the modal form's, relative to the base),

        p'' = w^2 (Gamma u_b - p) + 2 zeta w (Gamma u_b' - p') + psi F cos(w t) + gravity_load + shape F_p,

    the primary's Eq. (2) in form (U = 0 for a force, F = 0 for the base; ``excitation`` is Gamma or psi).
    The box moves with sum shape p + (1 - sum shape Gamma) u_b."""

    omega_rad_s: float
    damping_ratio: float
    shape: float
    """phi at the damper's point, 1/sqrt(kg)."""
    excitation: float
    """Gamma (base, sqrt(kg)) or psi at the force's point (force, 1/sqrt(kg))."""
    gravity_load: float
    """The constant modal load of the structure's own weight along the drive axis, -Gamma g (base
    excitation along z; else 0), sqrt(kg) m/s^2."""
    q0: float
    """p and p' at t = 0 (sqrt(kg) m, sqrt(kg) m/s): the rigidly loaded steady state."""
    v0: float


@dataclass(frozen=True)
class Drive:
    """How the box moves: coupled through the primary system of Eqs. (1)-(4), or prescribed.

    ``amplitude_m``: U of Eq. (4) (coupled) or the box amplitude A (kinematic,
    z = z0 + A sin(w t)); ``z0_m``, ``v0_m_s``: box position and velocity at
    t = 0, the start of the drive, along ``axis`` (0, 1, 2: x, y, z). ``force_N``: the amplitude of a
    force F cos(w t) on the primary (its base then rests, ``amplitude_m`` 0); ``modes``: the structure's
    modes in place of the primary (empty: the primary of Eqs. 1-2).
    """

    kind: str
    amplitude_m: float
    omega_rad_s: float
    period_s: float
    z0_m: float
    v0_m_s: float
    axis: int = 2
    force_N: float = 0.0
    modes: tuple = ()
    gravity_m_s2: float = primary.GRAVITY_M_S2
    """g along the drive axis: what the primary's own weight M g pulls it with (0 sideways)."""

    @property
    def coupled(self) -> bool:
        return self.kind == "coupled"

    @property
    def modal(self) -> bool:
        return bool(self.modes)

    @property
    def base_share(self) -> float:
        """1 - sum phi Gamma: the share of the base's motion u_b the modes do not carry (the box moves with
        sum phi p + (1 - sum phi Gamma) u_b), summed in the native kernels' order; 0 for a force (u_b = 0)."""
        if self.force_N or not self.amplitude_m:
            return 0.0
        carried = 0.0
        for m in self.modes:
            carried += m.shape * m.excitation
        return 1.0 - carried


@dataclass(frozen=True)
class Setup:
    """Everything an engine integrates, in SI units; positions in the lab frame at the start."""

    confinement: str
    spheres: Spheres
    positions_m: np.ndarray
    """Initial sphere centres (N, 3), lab frame (the box floor at ``drive.z0_m`` along the drive axis; driven
    sideways, the floor is at z = 0 and the box's wall at ``drive.z0_m`` along the axis)."""
    box: Box
    pair: PairCoefficients
    """Eqs. (6)-(7) between two spheres."""
    wall: PairCoefficients
    """Eqs. (6)-(7) between a sphere and a wall."""
    limit_force: bool
    primary: PrimarySystem
    drive: Drive
    time: TimeGrid
    settle_drag_N_s_m: float
    """c of the drag -c v on every sphere while the bed settles (0: none)."""
    domain: Domain
    skin_m: float
    pair_table: tuple = ()
    """Of several classes of spheres: Eqs. (6)-(7) between each two classes (K x K), and"""
    wall_table: tuple = ()
    """between each class and a wall (K); empty for the paper's grains (``pair``, ``wall``)."""
    transient_periods: int = 0
    """Drive periods discarded before the analysed ones (where the energy audit starts)."""
    settle_auto: bool = False
    """Settle until measured settled (``settle_s = "auto"``, :mod:`pdsim.model.settling`): ``time`` then
    holds the cap, and the engine ends the settling where the bed has settled."""


def initial_state(config: RunConfig) -> tuple[float, float]:
    """Box position and velocity (lab frame, along the drive axis) at the start of the drive, t = 0.

    Coupled: the linear steady state of the rigidly loaded oscillator (so the
    transient is short), or of the modes (:func:`modal_start`). Kinematic: z = z0 + A sin(w t) with z0 the rest
    position, so z'(0) = A w. Sideways the primary's rest is 0: gravity does not act along the axis.
    """
    load = config.particles_mass_kg
    if config.primary.modes:
        start = modal_start(config)
        return start.point_m, start.point_m_s
    rest = drive.rest_position_m(config)
    if config.drive == "coupled":
        if drive.force_driven(config):
            z_hat = complex(drive.rigid_response(config)) * drive.force_amplitude_N(config)
            return rest + z_hat.real, -config.omega_rad_s * z_hat.imag
        z, zdot = primary.steady_state(config.primary, load, config.omega_rad_s, drive.amplitude_m(config), 0.0)
        if config.drive_axis == "z":
            return z, zdot
        # sideways the spring rests at 0: the same motion without the static deflection
        return z - primary.static_position_m(config.primary, load), zdot
    return rest, drive.amplitude_m(config) * config.omega_rad_s


def modal_start(config: RunConfig):
    """The modes' rigidly loaded steady state at t = 0 (:func:`pdsim.model.modes.rigid_start`)."""
    from pdsim.model import modes

    return modes.rigid_start(config.primary.modes, config.omega_rad_s, config.particles_mass_kg,
                             drive.level(config), config.primary.excitation, drive.axis_gravity_m_s2(config))


def modal_dofs(config: RunConfig) -> tuple:
    """The modes as the engines integrate them (:class:`ModalDof`), empty for the primary of Eqs. (1)-(2)."""
    modes = config.primary.modes
    if not modes:
        return ()
    start = modal_start(config)
    base = not drive.force_driven(config)
    g = drive.axis_gravity_m_s2(config)
    u0 = drive.amplitude_m(config)  # u_b(0) = U; u_b'(0) = 0
    return tuple(ModalDof(m.omega_rad_s, m.damping_ratio, m.shape, m.participation,
                          -m.participation * g if base else 0.0, float(q + m.participation * u0) if base else float(q),
                          float(v))
                 for m, q, v in zip(modes, start.q, start.qdot))


def setup(config: RunConfig) -> Setup:
    """The model of ``config``: computed here once, for every engine."""
    material = config.material
    d = 2.0 * config.max_radius_m
    positions_box = placement.initial_positions(config)
    box = geometry.box_for(config, positions_box)
    z0, v0 = initial_state(config)
    # the box's excursion from z0 is at most A_gamma/w^2; three times that leaves room for the transient
    excursion = 3.0 * drive.target_accel_g(config) * config.primary.gravity_m_s2 / config.omega_rad_s**2
    proxy_x = box.width_x_m + PROXY_GAP_DIAMETERS * d
    axis = drive.axis_index(config)
    # along z the floor rests at z0; sideways at z = 0, and the box's travel widens the domain along its axis
    floor_z = z0 if axis == 2 else 0.0
    low = [-2.0 * d, -2.0 * d, floor_z - excursion - 0.01]
    high = [proxy_x + 2.0 * d, box.width_y_m + 2.0 * d, floor_z + excursion + box.height_m + 0.01]
    if axis != 2:
        low[axis] += z0 - excursion
        high[axis] += z0 + excursion
    domain = Domain(xlo=low[0], xhi=high[0], ylo=low[1], yhi=high[1], zlo=low[2], zhi=high[2])
    offset = np.zeros(3)
    offset[axis] = z0
    spheres = spheres_of(config)
    return Setup(
        confinement=config.confinement,
        spheres=spheres,
        positions_m=positions_box + offset,
        box=box,
        pair=contact.particle_pair(config),
        wall=contact.wall_pair(config),
        pair_table=() if spheres.single else tuple(map(tuple, contact.pair_table(config))),
        wall_table=() if spheres.single else tuple(contact.wall_table(config)),
        limit_force=config.limit_force,
        primary=config.primary,
        drive=Drive(config.drive, drive.amplitude_m(config), config.omega_rad_s, config.period_s, z0, v0, axis,
                    drive.force_amplitude_N(config), modal_dofs(config), drive.axis_gravity_m_s2(config)),
        time=timestep.time_grid(config),
        # one drag for all (LIGGGHTS's fix viscous), of the mean sphere
        settle_drag_N_s_m=spheres.mass_kg / config.settle_drag_s if config.settle_drag_s > 0 else 0.0,
        domain=domain,
        skin_m=SKIN_DIAMETERS * d,
        settle_auto=config.settle_auto,
        transient_periods=int(config.transient),
    )


def settled(setup: Setup, meta: dict) -> Setup:
    """``setup`` with the settling its engine recorded in a series' ``meta`` (an automatic settling ends
    where the bed settled; a fixed one where it was planned)."""
    steps = meta.get("settle_steps")
    if steps is None or int(steps) == setup.time.settle_steps:
        return setup
    from pdsim.model.timestep import settled_grid

    return dataclasses.replace(setup, time=settled_grid(setup.time, int(steps)))


def spheres_of(config: RunConfig) -> Spheres:
    """The spheres of ``config``: the paper's identical ones, or its classes drawn over the lattice."""
    material = config.material
    if not (config.grains.polydisperse or config.grains.mixed):
        return Spheres(config.n_particles, material.radius_m, material.particle_mass_kg, material.density_kg_m3,
                       config.strict_1d)
    classes = tuple(config.grain_classes)
    kinds = placement.sphere_kinds(config)
    n = config.n_particles
    mean_mass = config.particles_mass_kg / n if n else classes[0].mass_kg
    return Spheres(n, config.max_radius_m, mean_mass, material.density_kg_m3, config.strict_1d, kinds, classes)


def lid_placing_steps(setup: Setup) -> int:
    """Steps an automatic settling takes after the bed is measured settled: a lid at a gap above the bed is
    placed in the last step of settling, so one more sample's steps (0 without such a lid)."""
    return setup.time.steps_per_sample if setup.box.lid_gap_m is not None else 0


def bed_weight_N(setup: Setup) -> float:
    """m_p g, the spheres' weight."""
    return float(setup.spheres.masses_kg.sum()) * setup.primary.gravity_m_s2


def without_settling_if_empty(setup: Setup) -> Setup:
    """An automatic settling of a box without spheres has nothing to wait for: the drive starts at once."""
    if not setup.settle_auto or setup.spheres.count:
        return setup
    return dataclasses.replace(settled(setup, {"settle_steps": 0}), settle_auto=False)


def floor_z_m(setup: Setup) -> float:
    """The floor's lab height at the start of the drive: ``drive.z0_m`` along z; driven sideways, 0."""
    return setup.drive.z0_m if setup.drive.axis == 2 else 0.0
