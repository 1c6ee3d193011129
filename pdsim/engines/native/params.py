"""The run-time arguments of the native kernels, built from a :class:`~pdsim.model.build.Setup`.

Every number comes from the engine-neutral model (:func:`pdsim.model.build.setup`)
that the LIGGGHTS deck is rendered from, so the two engines cannot be set up
differently. The namedtuples are plain data that numba passes into compiled
code by value; all fields are converted to one type (float, int or bool) so
the cached compiled signatures stay the same.
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from pdsim.engines.native import mesh as cavity_mesh
from pdsim.engines.native.kernels import OneKind
from pdsim.engines.native.mesh import Mesh
from pdsim.model.contact import PairCoefficients
from pdsim.model.build import INERTIA_FACTOR, Setup

Spheres = namedtuple("Spheres", "radius mass inertia gravity strict_1d")
"""Identical spheres; ``strict_1d``: no rotation and no lateral force (section 3)."""

Kinds = namedtuple("Kinds", "radius mass inertia kind kick spin k_n gamma_n gamma_s friction "
                   "wall_k_n wall_gamma_n wall_gamma_s wall_friction")
"""Each sphere's radius, mass, moment of inertia and class ``kind`` (N); workspaces for its half-kick
factors (``kick``, ``spin``, N); and per pair of classes (K x K) and per class on a wall (K) the
coefficients of :data:`Contact`. The paper's grains are one class, the values of ``Spheres`` and
``Contact``, so that they compute what they did before there were classes."""

Contact = namedtuple("Contact", "k_n gamma_n gamma_s friction limit_force")
"""Eq. (6)-(7) coefficients of one kind of pair: F_n = k_n a^3/2 - gamma_n sqrt(a) v_n,
F_t = -min(gamma_s sqrt(a) |v_t|, mu |F_n|) along v_t; ``limit_force`` clips F_n at zero."""

Walls = namedtuple("Walls", "width_x width_y height lateral lid lid_gap cylinder axis")
"""Inner size of the box; ``lateral`` False in strict 1D (no lateral walls); ``lid``: the lid's height
above the floor (0: none, the open box); ``lid_gap``: a lid to place this far above the settled bed's
highest sphere at the end of settling (0: none; the engine then sets ``lid``, :func:`with_placed_lid`);
``cylinder``: the radius of a vertical cylinder on the box's axis that replaces the four walls (0: the
box's walls); ``axis``: the drive axis (0, 1, 2: x, y, z) the box moves along and feels its force along."""

ADDED_LATER = {"Walls": {"lid": 0.0, "lid_gap": 0.0, "cylinder": 0.0, "axis": 2}, "Drive": {"force": 0.0}}
"""Fields added after runs were keyed, with their value before: :func:`digest` hashes one only when it
differs from that, so every run made before it existed keeps its key."""

Domain = namedtuple("Domain", "xlo xhi ylo yhi zlo zhi")
"""Fixed lab-frame region; a sphere that leaves it is lost, as in LIGGGHTS."""

Drive = namedtuple(
    "Drive",
    "coupled dt settle_steps steps_per_period steps_per_sample mass stiffness damping gravity "
    "amplitude omega z0 v0 skin settle_drag force modes mode_start",
)
"""The primary system of Eqs. (1)-(4) (M, K, C, g along the drive axis, U, w) or the kinematic drive
(amplitude A), the time grid, the state (z0, v0) at the start of the drive, the neighbour-list skin and the
settling drag coefficient c of -c v (N s/m, settling phase only); the amplitude F of a force on the primary
(N, 0 for base excitation); a structure's modes in place of the primary (rows of w^2, 2 zeta w, phi, Gamma
or psi, the weight's load: :data:`pdsim.engines.native.kernels.MODE_W2` ...; none: the primary) and their
state (q, q') at the start of the drive."""


def contact_of(pair: PairCoefficients, limit_force: bool) -> Contact:
    return Contact(float(pair.k_n_N_m32), float(pair.gamma_n), float(pair.gamma_s), float(pair.friction),
                   bool(limit_force))


@dataclass(frozen=True)
class Problem:
    """Everything the kernels need for one run."""

    spheres: Spheres
    kinds: "Kinds | OneKind"
    pair: Contact
    wall: Contact
    walls: Walls
    domain: Domain
    drive: Drive
    positions: np.ndarray
    """Initial sphere centres (N, 3), lab frame."""
    mesh: Mesh = dataclasses.field(default_factory=cavity_mesh.empty)
    """A mesh cavity's triangles, which replace the box's walls (:mod:`pdsim.engines.native.mesh`); none
    for the box and the cylinder."""

    @property
    def arguments(self) -> tuple:
        """The trailing parameter arguments of :func:`pdsim.engines.native.kernels.advance`."""
        return self.spheres, self.kinds, self.pair, self.wall, self.walls, self.mesh, self.domain, self.drive


def build(setup: Setup) -> Problem:
    spheres, box, drive, time, p = setup.spheres, setup.box, setup.drive, setup.time, setup.primary
    d = setup.domain
    return Problem(
        spheres=Spheres(float(spheres.radius_m), float(spheres.mass_kg), float(spheres.inertia_kg_m2),
                        float(p.gravity_m_s2), bool(spheres.strict_1d)),
        kinds=kinds_of(setup),
        pair=contact_of(setup.pair, setup.limit_force),
        wall=contact_of(setup.wall, setup.limit_force),
        walls=Walls(float(box.width_x_m), float(box.width_y_m), float(box.height_m), not spheres.strict_1d,
                    float(box.lid_height_m or 0.0), float(box.lid_gap_m or 0.0),
                    float(box.cylinder_radius_m or 0.0), int(drive.axis)),
        domain=Domain(float(d.xlo), float(d.xhi), float(d.ylo), float(d.yhi), float(d.zlo), float(d.zhi)),
        drive=Drive(
            coupled=drive.coupled,
            dt=float(time.dt_s),
            settle_steps=int(time.settle_steps),
            steps_per_period=int(time.steps_per_period),
            steps_per_sample=int(time.steps_per_sample),
            mass=float(p.mass_kg),
            stiffness=float(p.stiffness_N_m),
            damping=float(p.damping_N_s_m),
            gravity=float(drive.gravity_m_s2),
            amplitude=float(drive.amplitude_m),
            omega=float(drive.omega_rad_s),
            z0=float(drive.z0_m),
            v0=float(drive.v0_m_s),
            skin=float(setup.skin_m),
            settle_drag=float(setup.settle_drag_N_s_m) if spheres.count else 0.0,
            force=float(drive.force_N),
            modes=_modes(drive.modes),
            mode_start=np.array([[m.q0, m.v0] for m in drive.modes], dtype=float).reshape(-1, 2),
        ),
        positions=np.ascontiguousarray(setup.positions_m, dtype=float).reshape(-1, 3),
        mesh=_mesh(setup),
    )


def _modes(dofs) -> np.ndarray:
    """The rows of ``Drive.modes`` (:data:`pdsim.engines.native.kernels.MODE_W2` ...) of the setup's modes."""
    rows = [[m.omega_rad_s**2, 2.0 * m.damping_ratio * m.omega_rad_s, m.shape, m.excitation, m.gravity_load]
            for m in dofs]
    return np.array(rows, dtype=float).reshape(-1, 5)


def kinds_of(setup: Setup) -> "Kinds | OneKind":
    """The kernels' view of ``setup``'s spheres: :class:`~pdsim.engines.native.kernels.OneKind` for one
    class (the paper's: the values of ``Spheres``), else :data:`Kinds`, its classes' arrays and tables."""
    spheres, n = setup.spheres, setup.spheres.count
    if spheres.single:
        return OneKind(float(spheres.radius_m), float(spheres.mass_kg), float(spheres.inertia_kg_m2), np.zeros(n),
                       np.zeros(n))
    radius = np.ascontiguousarray(spheres.radii_m, dtype=float)
    mass = np.ascontiguousarray(spheres.masses_kg, dtype=float)
    inertia = INERTIA_FACTOR * mass * radius**2
    kind = np.ascontiguousarray(spheres.kinds, dtype=np.int64)
    pairs, walls = setup.pair_table, setup.wall_table
    table = lambda name: np.array([[float(getattr(p, name)) for p in row] for row in pairs])  # noqa: E731
    column = lambda name: np.array([float(getattr(p, name)) for p in walls])  # noqa: E731
    return Kinds(radius, mass, inertia, kind, np.zeros(n), np.zeros(n), table("k_n_N_m32"), table("gamma_n"),
                 table("gamma_s"), table("friction"), column("k_n_N_m32"), column("gamma_n"), column("gamma_s"),
                 column("friction"))


def _mesh(setup: Setup) -> Mesh:
    """The triangles the kernels meet: a mesh cavity's, or the box's meshes as LIGGGHTS meets them
    (``native_mesh_walls``: all in one mesh, the floor's first), or none (the analytic walls)."""
    box = setup.box
    if box.cavity is not None:
        triangles = box.cavity.triangles
    elif box.native_mesh_walls:
        from pdsim.model import geometry

        facets = [corners for part in geometry.meshes(box, setup.spheres.strict_1d).values()
                  for _, corners in part]
        triangles = np.array(facets, dtype=float)
    else:
        return cavity_mesh.empty()
    return cavity_mesh.build(triangles, float(setup.spheres.radius_m), len(np.reshape(setup.positions_m, (-1, 3))))


def with_placed_lid(problem: Problem, top_m: float) -> Problem:
    """``problem`` with its lid at ``lid_gap`` above ``top_m``, the settled bed's highest point above
    the floor (what the LIGGGHTS deck does in the last step of settling)."""
    walls = problem.walls
    return dataclasses.replace(problem, walls=walls._replace(lid=float(top_m + walls.lid_gap)))


def digest(problem: Problem, total_steps: int) -> str:
    """Hash of every value the kernels receive: the parameter tuples (exact reprs) and the initial lattice."""
    h = hashlib.sha256()
    for part in problem.arguments:
        name = type(part).__name__
        if name == "OneKind":
            continue  # one class: what Spheres holds already
        if name == "Kinds":
            # classes: their arrays and tables (even one class of another radius than the material's)
            h.update(b"Kinds")
            for field in ("radius", "mass", "kind", "k_n", "gamma_n", "gamma_s", "friction", "wall_k_n",
                          "wall_gamma_n", "wall_gamma_s", "wall_friction"):
                h.update(np.ascontiguousarray(getattr(part, field), dtype="<f8").tobytes())
            continue
        if name == "Mesh":
            # the triangles and which edges and corners take contacts decide the numbers (the grid only
            # finds them); no mesh, as before it existed, adds nothing
            if len(part.triangles):
                h.update(b"Mesh")
                h.update(np.ascontiguousarray(part.triangles, dtype="<f8").tobytes())
                h.update(np.ascontiguousarray(part.active, dtype=np.uint8).tobytes())
            continue
        before = ADDED_LATER.get(name, {})
        if name == "Drive":
            # a structure's modes: their rows and start; none, as before they existed, adds nothing
            if len(part.modes):
                h.update(b"Modes")
                h.update(np.ascontiguousarray(part.modes, dtype="<f8").tobytes())
                h.update(np.ascontiguousarray(part.mode_start, dtype="<f8").tobytes())
            part = part._replace(modes=None, mode_start=None)
            before = {**before, "modes": None, "mode_start": None}
        values = tuple(value for field, value in zip(part._fields, part)
                       if not (field in before and value == before[field]))
        h.update(f"{name}{values!r}".encode())
    h.update(repr(int(total_steps)).encode())
    h.update(np.ascontiguousarray(problem.positions, dtype="<f8").tobytes())
    return h.hexdigest()[:16]
