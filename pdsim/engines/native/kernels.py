"""The compiled kernels of the native engine: contact forces, neighbour list, time stepping.

Every model parameter arrives as an argument (the namedtuples of
:mod:`pdsim.engines.native.params`), never as a module global: numba freezes globals
into the compiled code, and with ``cache=True`` a cached function would keep
the old values silently. The only module-level names used inside the kernels
are the indices of the ``box`` state array and the cap of the cell grid below,
which are layout, not physics.

All kernels live in this one module on purpose: numba's on-disk cache is
invalidated by the modification time of the file that defines a function, not
of the files defining the functions it calls (and inlines), so a kernel split
over several modules could keep running a stale copy of an edited helper.

The scheme follows the LIGGGHTS deck (templates/damper.in.j2) step by step,
so that the two engines integrate the same discrete equations:

1. half kick of the spheres with the previous forces, drift, half kick of the
   angular velocities (``fix nve/sphere``, I = 0.4 m R^2);
2. coupled drive: the same for the primary mass (``fix nve``); the box moves by
   the mass's half-step velocity times dt and has that velocity
   (``move/mesh linear/variable``). Kinematic drive: the box velocity is
   A w cos(w t_{n+1}) and the box moves by it times dt (``move/mesh wiggle``
   integrates the velocity, so the position is a Riemann sum of A sin(w t));
3. forces: Eqs. (6)-(7) between spheres and with the five walls (six with a lid), gravity, and
   while settling the drag of the deck's ``fix viscous``;
4. the force on the mass, Eqs. (1)-(2): K(u - z) + C(u' - z'_{n+1/2}) + F_p - M g,
   with F_p the force of the spheres on the box of the *previous* step (what
   ``f_floor[3]`` holds while a step is being assembled);
5. second half kicks; sampling at the end of the step.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit, prange
from numba.extending import overload

PairLaw = namedtuple("PairLaw", "k_n gamma_n gamma_s friction limit_force")
"""The coefficients of one pair of classes, taken from the tables of ``kinds`` as a contact needs them
(the fields of :class:`pdsim.engines.native.params.Contact`)."""

OneKind = namedtuple("OneKind", "radius mass inertia kick spin")
"""The paper's grains, one class: the radius, mass and moment of inertia of every sphere (scalars), and
the workspaces of the half-kick factors (N). Spheres of several classes come as
:class:`pdsim.engines.native.params.Kinds`, arrays and tables. The helpers below are specialised by
numba on which of the two ``kinds`` is, so the paper's grains compile to the arithmetic of one radius
and one pair law, as before there were classes (and as fast), and other beds to the lookups."""


def _one(kinds) -> bool:
    return getattr(kinds, "instance_class", None) is OneKind


def _radius_of(kinds, i):
    """Sphere i's radius (compiled code only, like the helpers below)."""


def _mass_of(kinds, i):
    """Sphere i's mass."""


def _inertia_of(kinds, i):
    """Sphere i's moment of inertia."""


def _pair_law(kinds, i, j, pp):
    """The pair law of spheres i and j: ``pp`` for one class, else their classes' (:func:`_law`)."""


def _wall_law(kinds, i, pw):
    """The law of sphere i on a wall: ``pw`` for one class, else its class's."""


def _same_size(kinds, ri, rj):
    """Whether two spheres' radii are equal (always, for one class)."""


@overload(_radius_of, inline="always")
def _radius_of_typed(kinds, i):
    return (lambda kinds, i: kinds.radius) if _one(kinds) else (lambda kinds, i: kinds.radius[i])


@overload(_mass_of, inline="always")
def _mass_of_typed(kinds, i):
    return (lambda kinds, i: kinds.mass) if _one(kinds) else (lambda kinds, i: kinds.mass[i])


@overload(_inertia_of, inline="always")
def _inertia_of_typed(kinds, i):
    return (lambda kinds, i: kinds.inertia) if _one(kinds) else (lambda kinds, i: kinds.inertia[i])


@overload(_pair_law, inline="always")
def _pair_law_typed(kinds, i, j, pp):
    if _one(kinds):
        return lambda kinds, i, j, pp: pp
    return lambda kinds, i, j, pp: _law(kinds, kinds.kind[i], kinds.kind[j], pp.limit_force)


@overload(_wall_law, inline="always")
def _wall_law_typed(kinds, i, pw):
    if _one(kinds):
        return lambda kinds, i, pw: pw
    return lambda kinds, i, pw: _law(kinds, kinds.kind[i], -1, pw.limit_force)


@overload(_same_size, inline="always")
def _same_size_typed(kinds, ri, rj):
    return (lambda kinds, ri, rj: True) if _one(kinds) else (lambda kinds, ri, rj: ri == rj)


def _listed_within2(kinds, i, j, cut2, skin):
    """The squared distance within which spheres i and j are listed as a pair: ``cut2`` (two radii and the
    skin) for one class, their own two radii and the skin for several."""


@overload(_listed_within2, inline="always")
def _listed_within2_typed(kinds, i, j, cut2, skin):
    if _one(kinds):
        return lambda kinds, i, j, cut2, skin: cut2
    # a pair of small spheres is listed nearer than the largest's cut-off: fewer pairs to test every step
    return lambda kinds, i, j, cut2, skin: (kinds.radius[i] + kinds.radius[j] + skin) ** 2

# indices into the ``box`` state array (layout only)
Z_BOX, V_BOX, Z_MASS, V_MASS, F_MASS, FP_PREV, WIN_FLOOR, WIN_WALL, REBUILDS, N_PAIRS, DISSIPATED, WORK = range(12)
BOX_STATE_SIZE = 12
"""``DISSIPATED``: the energy the contacts' damping and friction took since the drive started, J;
``WORK``: the work the box did on the spheres since then, J (the energy audit, :mod:`pdsim.analysis.energy`).
A structure of several modes keeps the base's displacement u_b at the last step at ``U_NOW`` and mode i's p,
p' and p'' at ``MODES_AT + MODE_SLOTS i + (0, 1, 2)``."""
U_NOW = BOX_STATE_SIZE
MODES_AT = BOX_STATE_SIZE + 1
MODE_SLOTS = 3
MODE_W2, MODE_DAMP, MODE_SHAPE, MODE_DRIVE, MODE_LOAD = range(5)
"""Columns of ``drive.modes`` (one row per mode): w^2, 2 zeta w, phi, the excitation's factor (Gamma or psi)
and the constant load of the structure's weight."""

MAX_CELLS_PER_AXIS = 64
"""Caps the cell grid when a sphere flies far from the others; cells only grow, so no pair is missed."""
CELL_SLOTS = MAX_CELLS_PER_AXIS**3
"""Size of the cell-list workspace (the grid's head array)."""


def pair_capacity(n: int, size_ratio: float = 1.0) -> int:
    """Room in the pair list: all pairs for a few spheres, else 8 per sphere.

    Equal spheres that do not interpenetrate have at most 12-13 neighbours
    within 1.1 d, so about 6.5 pairs per sphere; the kernel reports an
    overflow rather than drop a pair. A big sphere among small ones (radii ``size_ratio`` apart) has
    about (1 + ratio)^2 times as many, so the room grows with the ratio squared.
    """
    per = 8 if size_ratio <= 1.0 else 8 + math.ceil(4.0 * (size_ratio**2 - 1.0))
    return max(1, min(n * (n - 1) // 2, per * n + 16))


# -- Eqs. (6)-(7) ---------------------------------------------------------------
#
# The per-contact helpers take and return scalars only: passing an array into a
# non-inlined numba function costs an atomic reference-count increment and
# decrement per array and call, which for 250 spheres and five walls made the
# force loop ten times slower than the arithmetic in it.


@njit(cache=True, error_model="numpy", _nrt=False)
def _normal_force(contact, overlap, vn):
    """Eq. (6) as LIGGGHTS's hertz/stiffness computes it: F_n = k_n a^3/2 - gamma_n sqrt(a) v_n.

    ``vn`` is the relative normal velocity (negative while approaching).
    Optionally clipped at zero (``limitForce on``: no attraction at the end of
    a contact). Returns F_n and sqrt(a).
    """
    root = math.sqrt(overlap)
    fn = contact.k_n * overlap * root - contact.gamma_n * root * vn
    if contact.limit_force and fn < 0.0:
        fn = 0.0
    return fn, root


@njit(cache=True, error_model="numpy", _nrt=False)
def _contact(ex, ey, ez, overlap, vrx, vry, vrz, sx, sy, sz, contact):
    """Eqs. (6)-(7) for one contact, as LIGGGHTS's hertz/stiffness + tangential no_history compute it.

    ``e`` is the unit normal pointing at the body the force acts on, ``vr``
    that body's velocity relative to the other, ``s`` the sum of lever arm
    times angular velocity of the bodies (R - a/2 each, as LIGGGHTS's default
    surface model). Returns the force (fx, fy, fz) and the torque (cx, cy, cz)
    on that body; for two equal spheres the other sphere's torque is the same.

    F_n = k_n a^3/2 - gamma_n sqrt(a) v_n (v_n < 0 approaching), optionally
    clipped at zero; F_t = -gamma v_t with gamma = gamma_s sqrt(a), or
    mu |F_n| / |v_t| when that is strictly smaller (LIGGGHTS's branch, which
    never divides by |v_t| = 0).
    """
    vn = vrx * ex + vry * ey + vrz * ez
    # relative velocity of the contact points: v_t + e x s
    tx = vrx - vn * ex + (ey * sz - ez * sy)
    ty = vry - vn * ey + (ez * sx - ex * sz)
    tz = vrz - vn * ez + (ex * sy - ey * sx)
    fn, root = _normal_force(contact, overlap, vn)
    gammat = contact.gamma_s * root
    vrel2 = tx * tx + ty * ty + tz * tz
    friction = contact.friction * abs(fn)
    # friction < gammat |v_t|, compared squared (both sides >= 0): the root only when friction applies
    gamma = gammat
    if friction * friction < gammat * gammat * vrel2:
        vrel = math.sqrt(vrel2)
        if friction < gammat * vrel:
            gamma = friction / vrel
    ftx, fty, ftz = -gamma * tx, -gamma * ty, -gamma * tz
    # the force's dissipative part (the energy audit): all but the elastic k_n a^3/2, that is the damping of
    # Eq. (6) (or, clipped, the elastic force the clipping removed) and the friction of Eq. (7)
    dn = fn - contact.k_n * overlap * root
    # the contact point is at -arm e: torque -arm (e x F_t); arm is folded into s, so use it here
    return (fn * ex + ftx, fn * ey + fty, fn * ez + ftz, ey * ftz - ez * fty, ez * ftx - ex * ftz, ex * fty - ey * ftx,
            dn * ex + ftx, dn * ey + fty, dn * ez + ftz)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _law(kinds, a, b, limit_force):
    """The pair law of classes a and b (b < 0: a sphere of class a on a wall)."""
    if b < 0:
        return PairLaw(kinds.wall_k_n[a], kinds.wall_gamma_n[a], kinds.wall_gamma_s[a], kinds.wall_friction[a],
                       limit_force)
    return PairLaw(kinds.k_n[a, b], kinds.gamma_n[a, b], kinds.gamma_s[a, b], kinds.friction[a, b], limit_force)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _pair(i, j, x, v, w, kinds, pp):
    """Eqs. (6)-(7) between spheres i and j: whether they touch, the force on i (on j the opposite) and
    the torque each takes from it (the same for two equal spheres), and the force's dissipative part on i;
    normal from j to i."""
    ri = _radius_of(kinds, i)
    rj = _radius_of(kinds, j)
    radsum = ri + rj
    dx = x[i, 0] - x[j, 0]
    dy = x[i, 1] - x[j, 1]
    dz = x[i, 2] - x[j, 2]
    rsq = dx * dx + dy * dy + dz * dz
    if rsq >= radsum * radsum:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    r = math.sqrt(rsq)
    rinv = 1.0 / r  # as LIGGGHTS: the normal is delta * (1/r)
    overlap = radsum - r
    arm = ri - 0.5 * overlap
    contact = _pair_law(kinds, i, j, pp)
    if _same_size(kinds, ri, rj):
        sx, sy, sz = arm * (w[i, 0] + w[j, 0]), arm * (w[i, 1] + w[j, 1]), arm * (w[i, 2] + w[j, 2])
        other = arm
    else:
        other = rj - 0.5 * overlap
        sx = arm * w[i, 0] + other * w[j, 0]
        sy = arm * w[i, 1] + other * w[j, 1]
        sz = arm * w[i, 2] + other * w[j, 2]
    fx, fy, fz, cx, cy, cz, dx_, dy_, dz_ = _contact(
        dx * rinv, dy * rinv, dz * rinv, overlap,
        v[i, 0] - v[j, 0], v[i, 1] - v[j, 1], v[i, 2] - v[j, 2], sx, sy, sz, contact,
    )
    # i's contact point is at -arm_i e with F_t, j's at +arm_j e with -F_t: the same torque for equal arms
    return True, fx, fy, fz, -arm * cx, -arm * cy, -arm * cz, -other * cx, -other * cy, -other * cz, dx_, dy_, dz_


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _onto_first(f, tq, i, fx, fy, fz, tx, ty, tz):
    """A pair's force and torque (:func:`_pair`) added onto its first sphere."""
    f[i, 0] += fx
    f[i, 1] += fy
    f[i, 2] += fz
    tq[i, 0] += tx
    tq[i, 1] += ty
    tq[i, 2] += tz


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _onto_second(f, tq, j, fx, fy, fz, tx, ty, tz):
    """The same pair onto its second sphere: the opposite force, its torque (the same for equal spheres)."""
    f[j, 0] -= fx
    f[j, 1] -= fy
    f[j, 2] -= fz
    tq[j, 0] += tx
    tq[j, 1] += ty
    tq[j, 2] += tz


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _dissipative(fd, i, j, gx, gy, gz):
    """A pair's dissipative force onto both spheres (``j`` < 0: a wall's, onto i only)."""
    fd[i, 0] += gx
    fd[i, 1] += gy
    fd[i, 2] += gz
    if j >= 0:
        fd[j, 0] -= gx
        fd[j, 1] -= gy
        fd[j, 2] -= gz


@njit(cache=True, error_model="numpy", _nrt=False)
def _pair_forces(x, v, w, f, tq, fd, active, pairs, n_pairs, kinds, pp):
    """Eqs. (6)-(7) for every listed pair in contact, summed onto both spheres in list order.

    The list holds active spheres only: it is rebuilt in the step a sphere is deleted, before the forces.
    Their forces' dissipative parts go into ``fd`` (the energy audit).
    """
    for p in range(n_pairs):
        i = pairs[p, 0]
        j = pairs[p, 1]
        touch, fx, fy, fz, tx, ty, tz, ux, uy, uz, gx, gy, gz = _pair(i, j, x, v, w, kinds, pp)
        if not touch:
            continue
        _onto_first(f, tq, i, fx, fy, fz, tx, ty, tz)
        _onto_second(f, tq, j, fx, fy, fz, ux, uy, uz)
        _dissipative(fd, i, j, gx, gy, gz)


@njit(cache=True, error_model="numpy", _nrt=False)
def _wall(axis, distance, radius, vx, vy, vz, wx, wy, wz, contact):
    """Eqs. (6)-(7) between a sphere and a planar wall normal to ``axis`` at signed ``distance``.

    ``distance`` is the centre minus the wall along the axis, so the normal
    points from the wall to the sphere; ``v`` is the sphere's velocity relative
    to the wall. Returns (force, torque, dissipative force) on the sphere, zero without overlap.
    """
    overlap = radius - abs(distance)
    if overlap <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    sign = 1.0 if distance >= 0.0 else -1.0
    ex = sign if axis == 0 else 0.0
    ey = sign if axis == 1 else 0.0
    ez = sign if axis == 2 else 0.0
    return _surface(ex, ey, ez, overlap, radius, vx, vy, vz, wx, wy, wz, contact)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _surface(ex, ey, ez, overlap, radius, vx, vy, vz, wx, wy, wz, contact):
    """Eqs. (6)-(7) between a sphere and a wall it overlaps by ``overlap`` along the unit normal ``e``
    (from the wall to the sphere): (force, torque) on the sphere, and the force's dissipative part."""
    arm = radius - 0.5 * overlap  # LIGGGHTS's lever arm for a wall contact is also R - a/2
    fx, fy, fz, cx, cy, cz, gx, gy, gz = _contact(ex, ey, ez, overlap, vx, vy, vz, arm * wx, arm * wy, arm * wz,
                                                  contact)
    return fx, fy, fz, -arm * cx, -arm * cy, -arm * cz, gx, gy, gz


@njit(cache=True, error_model="numpy", _nrt=False)
def _ring(ox, oy, rho2, radius_wall, radius, vx, vy, vz, wx, wy, wz, contact):
    """Eqs. (6)-(7) between a sphere whose centre is (ox, oy) from the axis of a vertical cylinder of
    inner radius ``radius_wall`` and its wall (the normal points from the wall to the axis); ``v`` is the
    sphere's velocity relative to the wall. Returns (force, torque) on the sphere, zero without overlap."""
    rho = math.sqrt(rho2)
    overlap = radius - (radius_wall - rho)
    if overlap <= 0.0 or rho == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    return _surface(-ox / rho, -oy / rho, 0.0, overlap, radius, vx, vy, vz, wx, wy, wz, contact)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _closest_on_triangle(px, py, pz, t, k):
    """The point of triangle k (corners ``t[k]``: A, B, C) closest to p, and where it lies: 0-2 on edge
    AB, BC or CA, 3-5 at corner A, B or C, 6 inside the face. Voronoi regions of the corners, then the
    edges, as in Ericson, Real-Time Collision Detection (2005), section 5.1.5."""
    ax, ay, az = t[k, 0, 0], t[k, 0, 1], t[k, 0, 2]
    bx, by, bz = t[k, 1, 0], t[k, 1, 1], t[k, 1, 2]
    cx, cy, cz = t[k, 2, 0], t[k, 2, 1], t[k, 2, 2]
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    d1 = abx * (px - ax) + aby * (py - ay) + abz * (pz - az)
    d2 = acx * (px - ax) + acy * (py - ay) + acz * (pz - az)
    if d1 <= 0.0 and d2 <= 0.0:
        return ax, ay, az, 3
    d3 = abx * (px - bx) + aby * (py - by) + abz * (pz - bz)
    d4 = acx * (px - bx) + acy * (py - by) + acz * (pz - bz)
    if d3 >= 0.0 and d4 <= d3:
        return bx, by, bz, 4
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        s = d1 / (d1 - d3)
        return ax + s * abx, ay + s * aby, az + s * abz, 0
    d5 = abx * (px - cx) + aby * (py - cy) + abz * (pz - cz)
    d6 = acx * (px - cx) + acy * (py - cy) + acz * (pz - cz)
    if d6 >= 0.0 and d5 <= d6:
        return cx, cy, cz, 5
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        s = d2 / (d2 - d6)
        return ax + s * acx, ay + s * acy, az + s * acz, 2
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and d4 - d3 >= 0.0 and d5 - d6 >= 0.0:
        s = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return bx + s * (cx - bx), by + s * (cy - by), bz + s * (cz - bz), 1
    scale = 1.0 / (va + vb + vc)
    s, u = vb * scale, vc * scale
    return ax + abx * s + acx * u, ay + aby * s + acy * u, az + abz * s + acz * u, 6


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _cell_of(px, py, pz, mesh):
    """The mesh grid's cell holding p (box frame), or -1 outside the grid (no triangle within reach)."""
    ix = int(math.floor((px - mesh.origin[0]) / mesh.cell[0]))
    iy = int(math.floor((py - mesh.origin[1]) / mesh.cell[1]))
    iz = int(math.floor((pz - mesh.origin[2]) / mesh.cell[2]))
    if not (0 <= ix < mesh.dims[0] and 0 <= iy < mesh.dims[1] and 0 <= iz < mesh.dims[2]):
        return -1
    return (ix * mesh.dims[1] + iy) * mesh.dims[2] + iz


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _triangle(k, px, py, pz, radius, vx, vy, vz, wx, wy, wz, contact, mesh):
    """Eqs. (6)-(7) between a sphere at p (box frame) and triangle k, if its closest point is within
    ``radius`` at the face or at an edge or corner that takes contacts (:mod:`pdsim.engines.native.mesh`):
    whether it touches, and (force, torque, dissipative force) on the sphere, the normal from that point
    to the centre."""
    qx, qy, qz, where = _closest_on_triangle(px, py, pz, mesh.triangles, k)
    dx, dy, dz = px - qx, py - qy, pz - qz
    d2 = dx * dx + dy * dy + dz * dz
    if d2 >= radius * radius or d2 == 0.0 or (where < 6 and not mesh.active[k, where]):
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    dist = math.sqrt(d2)
    inv = 1.0 / dist
    ax, ay, az, bx, by, bz, gx, gy, gz = _surface(dx * inv, dy * inv, dz * inv, radius - dist, radius, vx, vy, vz,
                                                  wx, wy, wz, contact)
    return True, ax, ay, az, bx, by, bz, gx, gy, gz


REACH_SLACK = 1e-9
"""Relative room in the tests that skip a triangle by distance (a sphere's reach, and a triangle of it
too far to touch): rounding moves a computed distance by some 1e-16 of the coordinates, so a triangle a
contact's arithmetic would count is never skipped; its own test then decides, as without the reach."""


@njit(cache=True, error_model="numpy", _nrt=False)
def _reach(i, px, py, pz, radius, mesh):
    """Builds sphere i's reach at p (box frame; see :mod:`pdsim.engines.native.mesh`): the triangles of p's
    cell within ``radius`` and the margin of p, in the cell's order (the mesh's), with their distances;
    -1 triangles if more than the reach holds."""
    mesh.reach_at[i, 0] = px
    mesh.reach_at[i, 1] = py
    mesh.reach_at[i, 2] = pz
    count = 0
    c = _cell_of(px, py, pz, mesh)
    if c >= 0:
        limit = (radius + mesh.margin) * (1.0 + REACH_SLACK)
        for slot in range(mesh.start[c], mesh.start[c + 1]):
            k = mesh.items[slot]
            qx, qy, qz, _ = _closest_on_triangle(px, py, pz, mesh.triangles, k)
            dist = math.sqrt((px - qx) ** 2 + (py - qy) ** 2 + (pz - qz) ** 2)
            if dist >= limit:
                continue
            if count == mesh.reach.shape[1]:
                count = -1
                break
            mesh.reach[i, count] = k
            mesh.reach_distance[i, count] = dist
            count += 1
    mesh.reach_count[i] = count


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _cavity(i, px, py, pz, radius, vx, vy, vz, wx, wy, wz, contact, mesh):
    """Eqs. (6)-(7) between sphere i at p (box frame) and the triangles of a mesh cavity it overlaps: one
    contact per triangle (:func:`_triangle`), summed in the mesh's order, from the sphere's reach (built
    again here once p is more than the margin from where it was built). Returns whether it touches and
    the summed (force, torque, dissipative force) on the sphere."""
    fx = fy = fz = tx = ty = tz = gx = gy = gz = 0.0
    touches = False
    ox, oy, oz = px - mesh.reach_at[i, 0], py - mesh.reach_at[i, 1], pz - mesh.reach_at[i, 2]
    moved2 = ox * ox + oy * oy + oz * oz
    if not moved2 <= mesh.margin * mesh.margin:  # also when never built (NaN)
        _reach(i, px, py, pz, radius, mesh)
        moved2 = 0.0
    count = mesh.reach_count[i]
    if count == 0:
        return touches, fx, fy, fz, tx, ty, tz, gx, gy, gz
    if count > 0:
        first, last = 0, count
        # a triangle this far when the reach was built is still a radius away (the centre moved less)
        far = radius * (1.0 + REACH_SLACK) + math.sqrt(moved2)
    else:
        c = _cell_of(px, py, pz, mesh)
        if c < 0:
            return touches, fx, fy, fz, tx, ty, tz, gx, gy, gz
        first, last = mesh.start[c], mesh.start[c + 1]
        far = np.inf
    for slot in range(first, last):
        if count > 0:
            if mesh.reach_distance[i, slot] >= far:
                continue
            k = mesh.reach[i, slot]
        else:
            k = mesh.items[slot]
        touch, ax, ay, az, bx, by, bz, qx, qy, qz = _triangle(k, px, py, pz, radius, vx, vy, vz, wx, wy, wz,
                                                              contact, mesh)
        if not touch:
            continue
        gx += qx
        gy += qy
        gz += qz
        fx += ax
        fy += ay
        fz += az
        tx += bx
        ty += by
        tz += bz
        touches = True
    return touches, fx, fy, fz, tx, ty, tz, gx, gy, gz


@njit(cache=True, error_model="numpy", _nrt=False)
def _forces_1d(x, v, f, fd, active, pairs, n_pairs, z_box, v_box, drag, spheres, pp, pw, walls):
    """:func:`compute_forces` for the strict 1D column: the same numbers, fewer operations.

    The spheres share one vertical line and move only along it, so every
    normal is +-z, no tangential force or torque arises, and only the floor
    and the lid can be touched (in the general code the tangential velocity
    and the x, y components are exactly zero).
    """
    n = x.shape[0]
    r = spheres.radius
    radsum = 2.0 * r
    walls_z = 0.0
    for i in range(n):
        for k in range(3):
            f[i, k] = 0.0
            fd[i, k] = 0.0
    for p in range(n_pairs):
        i = pairs[p, 0]
        j = pairs[p, 1]
        dz = x[i, 2] - x[j, 2]
        rsq = dz * dz
        if rsq >= radsum * radsum:
            continue
        dist = math.sqrt(rsq)
        ez = dz * (1.0 / dist)
        overlap = radsum - dist
        fn, root = _normal_force(pp, overlap, (v[i, 2] - v[j, 2]) * ez)
        f[i, 2] += fn * ez
        f[j, 2] -= fn * ez
        g = (fn - pp.k_n * overlap * root) * ez
        fd[i, 2] += g
        fd[j, 2] -= g
    fp_floor = 0.0
    fp_lid = 0.0
    weight = spheres.mass * spheres.gravity
    for i in range(n):
        if not active[i]:
            continue
        pz = x[i, 2] - z_box
        fz = f[i, 2]
        if abs(pz) < r:
            ez = 1.0 if pz >= 0.0 else -1.0
            overlap = r - abs(pz)
            fn, root = _normal_force(pw, overlap, (v[i, 2] - v_box) * ez)
            fz += fn * ez
            fp_floor -= fn * ez
            g = (fn - pw.k_n * overlap * root) * ez
            fd[i, 2] += g
            walls_z += g
        if walls.lid > 0.0 and abs(pz - walls.lid) < r:
            ez = 1.0 if pz - walls.lid >= 0.0 else -1.0
            overlap = r - abs(pz - walls.lid)
            fn, root = _normal_force(pw, overlap, (v[i, 2] - v_box) * ez)
            fz += fn * ez
            fp_lid -= fn * ez
            g = (fn - pw.k_n * overlap * root) * ez
            fd[i, 2] += g
            walls_z += g
        fz -= weight
        if drag != 0.0:
            fz -= drag * v[i, 2]
        f[i, 2] = fz
    return fp_floor, fp_lid, walls_z


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _along(axis, ax, ay, az):
    """The component along the drive axis (0, 1, 2) of (ax, ay, az)."""
    if axis == 2:
        return az
    return ax if axis == 0 else ay


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _relative(v, i, v_box, axis):
    """Sphere i's velocity relative to the box, which moves at ``v_box`` along ``axis``."""
    if axis == 2:
        return v[i, 0], v[i, 1], v[i, 2] - v_box
    if axis == 0:
        return v[i, 0] - v_box, v[i, 1], v[i, 2]
    return v[i, 0], v[i, 1] - v_box, v[i, 2]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _sphere_walls(i, x, v, w, f, tq, fd, z_box, v_box, drag, spheres, kinds, pw, walls, mesh):
    """Adds the walls, gravity and the settling drag to sphere i's pair forces in f[i], tq[i].

    The box is displaced by ``z_box`` and moves at ``v_box`` along the drive axis ``walls.axis``.
    Returns which faces it touches (bit k: face k; 0 the floor, 1-4 the lateral walls in LIGGGHTS's
    mesh order, or 1 a cylinder's wall; 5 the lid; 0 a mesh cavity, which replaces them all) and each
    face's force on the sphere along the drive axis, which the box feels with the other sign, and the part
    along it of the walls' dissipative forces on it (their dissipative forces go into ``fd``).
    """
    r = _radius_of(kinds, i)
    pw = _wall_law(kinds, i, pw)
    mask = 0
    a0 = a1 = a2 = a3 = a4 = a5 = walls_z = 0.0
    axis = walls.axis
    px, py, pz = x[i, 0], x[i, 1], x[i, 2]
    if axis == 2:
        pz -= z_box
    elif axis == 0:
        px -= z_box
    else:
        py -= z_box
    if mesh.triangles.shape[0] > 0:
        vx, vy, vz = _relative(v, i, v_box, axis)
        touches, fx, fy, fz, cx, cy, cz, gx, gy, gz = _cavity(i, px, py, pz, r, vx, vy, vz,
                                                              w[i, 0], w[i, 1], w[i, 2], pw, mesh)
        if touches:
            f[i, 0] += fx
            f[i, 1] += fy
            f[i, 2] += fz
            tq[i, 0] += cx
            tq[i, 1] += cy
            tq[i, 2] += cz
            mask = 1
            a0 = _along(axis, fx, fy, fz)
            _dissipative(fd, i, -1, gx, gy, gz)
            walls_z = _along(axis, gx, gy, gz)
    else:
        mask, a0, a1, a2, a3, a4, a5, walls_z = _box_walls(i, x, v, w, f, tq, fd, px, py, pz, v_box, r, pw, walls)
    f[i, 2] -= _mass_of(kinds, i) * spheres.gravity
    if drag != 0.0:
        # the settling drag comes last in the deck, on the lab velocity
        f[i, 0] -= drag * v[i, 0]
        f[i, 1] -= drag * v[i, 1]
        f[i, 2] -= drag * v[i, 2]
    return mask, a0, a1, a2, a3, a4, a5, walls_z


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _box_walls(i, x, v, w, f, tq, fd, px, py, pz, v_box, r, pw, walls):
    """:func:`_sphere_walls`'s analytic faces: the box's floor and walls or the cylinder, and the lid,
    for sphere i at (px, py, pz) in the box frame; adds their forces to f[i], tq[i] and returns which
    faces it touches and each one's force on the sphere along the drive axis."""
    width_x, width_y, height = walls.width_x, walls.width_y, walls.height
    mask = 0
    a0 = a1 = a2 = a3 = a4 = a5 = walls_z = 0.0
    ring = False
    ox = oy = rho2 = 0.0
    if walls.cylinder > 0.0:
        # a cylinder on the box's axis instead of the four walls (face 1)
        lateral = False
        ox, oy = px - 0.5 * width_x, py - 0.5 * width_y
        rho2 = ox * ox + oy * oy
        inner = walls.cylinder - r
        ring = walls.lateral and 0.0 <= pz <= height and rho2 > inner * inner
    else:
        # a sphere reaches a lateral wall only within r of it: one test skips all four for most
        lateral = (walls.lateral and 0.0 <= pz <= height
                   and min(px, width_x - px, py, width_y - py) < r)
    top = walls.lid > 0.0 and abs(pz - walls.lid) < r
    if lateral or ring or top or abs(pz) < r:
        moving = walls.axis  # the drive's axis (``axis`` below is each face's normal)
        # read only for a sphere at a face: most of a bed touches none
        vx, vy, vz = _relative(v, i, v_box, moving)
        wx, wy, wz = w[i, 0], w[i, 1], w[i, 2]
        inside_x = 0.0 <= px <= width_x
        inside_y = 0.0 <= py <= width_y
        # sums in LIGGGHTS's order: pair forces, then floor and walls (fix wall/gran), then gravity
        fx, fy, fz, cx, cy, cz = f[i, 0], f[i, 1], f[i, 2], tq[i, 0], tq[i, 1], tq[i, 2]
        for face in range(6 if top else (5 if lateral or ring else 1)):
            if face == 1 and ring:
                ax, ay, az, bx, by, bz, gx, gy, gz = _ring(ox, oy, rho2, walls.cylinder, r, vx, vy, vz, wx, wy, wz,
                                                           pw)
            else:
                if face == 0:
                    axis, dist, reach = 2, pz, inside_x and inside_y
                elif face < 3:
                    axis, dist, reach = 0, (px if face == 1 else px - width_x), lateral and inside_y
                elif face < 5:
                    axis, dist, reach = 1, (py if face == 3 else py - width_y), lateral and inside_x
                else:
                    axis, dist, reach = 2, pz - walls.lid, inside_x and inside_y
                if not (reach and abs(dist) < r):
                    continue
                ax, ay, az, bx, by, bz, gx, gy, gz = _wall(axis, dist, r, vx, vy, vz, wx, wy, wz, pw)
            _dissipative(fd, i, -1, gx, gy, gz)
            walls_z += _along(moving, gx, gy, gz)
            fx += ax
            fy += ay
            fz += az
            cx += bx
            cy += by
            cz += bz
            mask |= 1 << face
            along = _along(moving, ax, ay, az)
            if face == 0:
                a0 = along
            elif face == 1:
                a1 = along
            elif face == 2:
                a2 = along
            elif face == 3:
                a3 = along
            elif face == 4:
                a4 = along
            else:
                a5 = along
        f[i, 0] = fx
        f[i, 1] = fy
        f[i, 2] = fz
        tq[i, 0] = cx
        tq[i, 1] = cy
        tq[i, 2] = cz
    return mask, a0, a1, a2, a3, a4, a5, walls_z


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _box_share(fp_floor, fp_wall, mask, a0, a1, a2, a3, a4, a5):
    """Adds one sphere's face forces (see :func:`_sphere_walls`) to the box's: face by face, so that
    both paths sum them in the same order (sphere by sphere, floor apart from the walls and lid)."""
    if mask & 1:
        fp_floor -= a0
    if mask & 2:
        fp_wall -= a1
    if mask & 4:
        fp_wall -= a2
    if mask & 8:
        fp_wall -= a3
    if mask & 16:
        fp_wall -= a4
    if mask & 32:
        fp_wall -= a5
    return fp_floor, fp_wall


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def compute_forces(x, v, w, f, tq, fd, active, pairs, n_pairs, z_box, v_box, drag, spheres, kinds, pp, pw, walls,
                   mesh):
    """All forces and torques on the spheres; returns (F_p floor, F_p walls), the vertical
    forces *on the box by the spheres* (negative when the spheres push down), and the vertical sum of the
    walls' dissipative forces on the spheres; each sphere's dissipative force goes into ``fd`` (the energy
    audit, :func:`_dissipation`).

    Walls are the faces of the box (floor at z_box, lateral walls at
    x = 0, W_x and y = 0, W_y up to the wall height, the lid of a closed box
    at its height), two-sided like LIGGGHTS
    mesh faces; a sphere acts on a face only while its centre projects inside
    it. Edge and corner contacts of LIGGGHTS's meshes arise only for a sphere
    above the walls, a run the analysis rejects anyway. ``drag`` is the
    settling drag -c v (``fix viscous``, N s/m; zero during the drive).
    """
    if spheres.strict_1d:
        return _forces_1d(x, v, f, fd, active, pairs, n_pairs, z_box, v_box, drag, spheres, pp, pw, walls)
    n = x.shape[0]
    for i in range(n):
        for k in range(3):
            f[i, k] = 0.0
            tq[i, k] = 0.0
            fd[i, k] = 0.0
    _pair_forces(x, v, w, f, tq, fd, active, pairs, n_pairs, kinds, pp)
    fp_floor = 0.0
    fp_wall = 0.0
    walls_z = 0.0
    for i in range(n):
        if not active[i]:
            continue
        mask, a0, a1, a2, a3, a4, a5, q = _sphere_walls(i, x, v, w, f, tq, fd, z_box, v_box, drag, spheres, kinds,
                                                        pw, walls, mesh)
        fp_floor, fp_wall = _box_share(fp_floor, fp_wall, mask, a0, a1, a2, a3, a4, a5)
        walls_z += q
    return fp_floor, fp_wall, walls_z


# -- neighbour list ---------------------------------------------------------------


@njit(cache=True, error_model="numpy", _nrt=False)
def build_pairs(x, active, cutoff, pairs, head, after, cell_of, kinds, skin):
    """Verlet list: every pair (i < j) of active spheres closer than ``cutoff`` (two of the largest radii
    and the ``skin``; spheres of several sizes: their own two radii and the skin), found with a cell list.

    Cells are at least ``cutoff`` wide, so the partners of a sphere lie in its
    own and the 26 adjacent cells. Fills ``pairs`` (the workspaces ``head``,
    ``after``, ``cell_of`` are overwritten) and returns the number of pairs,
    or -1 if ``pairs`` is too small. Allocates nothing, so the time stepping
    can run without numba's reference counting.
    """
    n = x.shape[0]
    lo0 = lo1 = lo2 = np.inf
    hi0 = hi1 = hi2 = -np.inf
    for i in range(n):
        if active[i]:
            lo0 = min(lo0, x[i, 0])
            lo1 = min(lo1, x[i, 1])
            lo2 = min(lo2, x[i, 2])
            hi0 = max(hi0, x[i, 0])
            hi1 = max(hi1, x[i, 1])
            hi2 = max(hi2, x[i, 2])
    if not lo0 <= hi0:
        return 0
    c0 = max(1, min(MAX_CELLS_PER_AXIS, int((hi0 - lo0) / cutoff)))
    c1 = max(1, min(MAX_CELLS_PER_AXIS, int((hi1 - lo1) / cutoff)))
    c2 = max(1, min(MAX_CELLS_PER_AXIS, int((hi2 - lo2) / cutoff)))
    s0 = max((hi0 - lo0) / c0, cutoff)
    s1 = max((hi1 - lo1) / c1, cutoff)
    s2 = max((hi2 - lo2) / c2, cutoff)
    for c in range(c0 * c1 * c2):
        head[c] = -1
    for i in range(n):
        after[i] = -1
        if not active[i]:
            continue
        a = min(c0 - 1, int((x[i, 0] - lo0) / s0))
        b = min(c1 - 1, int((x[i, 1] - lo1) / s1))
        c = min(c2 - 1, int((x[i, 2] - lo2) / s2))
        cell = (a * c1 + b) * c2 + c
        cell_of[i] = cell
        after[i] = head[cell]
        head[cell] = i
    count = 0
    cut2 = cutoff * cutoff
    for i in range(n):
        if not active[i]:
            continue
        cell = cell_of[i]
        a0, rest = divmod(cell, c1 * c2)
        b0, c_0 = divmod(rest, c2)
        for a in range(max(0, a0 - 1), min(c0, a0 + 2)):
            for b in range(max(0, b0 - 1), min(c1, b0 + 2)):
                for c in range(max(0, c_0 - 1), min(c2, c_0 + 2)):
                    j = head[(a * c1 + b) * c2 + c]
                    while j >= 0:
                        if j > i:
                            d0 = x[i, 0] - x[j, 0]
                            d1 = x[i, 1] - x[j, 1]
                            d2 = x[i, 2] - x[j, 2]
                            if d0 * d0 + d1 * d1 + d2 * d2 < _listed_within2(kinds, i, j, cut2, skin):
                                if count == pairs.shape[0]:
                                    return -1
                                pairs[count, 0] = i
                                pairs[count, 1] = j
                                count += 1
                        j = after[j]
    return count


# -- time stepping ----------------------------------------------------------------


@njit(cache=True, error_model="numpy", _nrt=False)
def _drive_phase(k, drive):
    """w t at the k-th step of a period: t is reduced to one period before the trigonometry."""
    return 2.0 * math.pi * k / drive.steps_per_period


@njit(cache=True, error_model="numpy", _nrt=False)
def spring_force(cos_wt, sin_wt, z, zdot, drive):
    """Eq. (2): F = K (u - z) + C (u' - z'), u = U cos(w t), given cos(w t) and sin(w t); a force-driven
    primary adds F cos(w t) (its base rests, U = 0; for the base-driven primary ``force`` is 0, and the
    sum is Eq. 2's to the bit)."""
    u = drive.amplitude * cos_wt
    udot = -drive.amplitude * drive.omega * sin_wt
    return drive.stiffness * (u - z) + drive.damping * (udot - zdot) + drive.force * cos_wt


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _modal_push(box, cos_wt, sin_wt, drive):
    """Each mode's p'' with the previous step's F_p. The engines integrate p_i = q_i + Gamma_i u_b, the modal
    coordinate of the absolute motion (:class:`pdsim.model.build.ModalDof`), whose equation has the primary's
    form of Eq. (2): p'' = w^2 (Gamma u - p) + 2 zeta w (Gamma u' - p') + psi F cos(w t) + G + phi F_p (U = 0 for
    a force, F = 0 for the base); one mode of phi = 1/sqrt(M), Gamma = sqrt(M) is Eqs. (1)-(2) times sqrt(M)."""
    u = drive.amplitude * cos_wt
    udot = -drive.amplitude * drive.omega * sin_wt
    force = drive.force * cos_wt
    modes = drive.modes
    for k in range(modes.shape[0]):
        at = MODES_AT + MODE_SLOTS * k
        share = modes[k, MODE_DRIVE]
        box[at + 2] = (modes[k, MODE_W2] * (share * u - box[at]) + modes[k, MODE_DAMP] * (share * udot - box[at + 1])
                       + share * force + modes[k, MODE_LOAD] + modes[k, MODE_SHAPE] * box[FP_PREV])


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _modal_kick(box, half_dt, drive):
    """Every mode's half kick p' += dt/2 p''."""
    for k in range(drive.modes.shape[0]):
        at = MODES_AT + MODE_SLOTS * k
        box[at + 1] += half_dt * box[at + 2]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _modal_point(box, drive):
    """(sum phi p', 1 - sum phi Gamma): the damper's point moves with sum phi p + (1 - sum phi Gamma) u_b, the
    second term the base's share the given modes do not carry (0 for a complete set of modes, 1 - 1 for
    the primary; for a force u_b = 0)."""
    speed, carried = 0.0, 0.0
    modes = drive.modes
    for k in range(modes.shape[0]):
        speed += modes[k, MODE_SHAPE] * box[MODES_AT + MODE_SLOTS * k + 1]
        carried += modes[k, MODE_SHAPE] * modes[k, MODE_DRIVE]
    return speed, 1.0 - carried


@njit(cache=True, error_model="numpy", _nrt=False)
def start_drive(x, v, w, f, tq, fd, active, pairs, box, spheres, kinds, pp, pw, walls, mesh, drive):
    """t = 0: every sphere and the box take v0, the mass is released at (z0, v0).

    The forces are recomputed for the new velocities, as LIGGGHTS does when the
    drive's ``run`` starts: without the settling drag, and with the walls at
    rest (the mesh velocity is only set from the first step on). The first
    force on the mass uses their F_p. (LIGGGHTS's mesh force total also adds
    the last settling step's F_p into that first value, once; a few 1e-12 m/s
    on the mass, not reproduced.)
    """
    for i in range(x.shape[0]):
        if active[i]:
            v[i, walls.axis] = drive.v0
    box[Z_BOX] = drive.z0
    box[V_BOX] = drive.v0
    box[Z_MASS] = drive.z0
    box[V_MASS] = drive.v0
    fp_floor, fp_wall, _ = compute_forces(x, v, w, f, tq, fd, active, pairs, int(box[N_PAIRS]), drive.z0, 0.0, 0.0,
                                          spheres, kinds, pp, pw, walls, mesh)
    box[FP_PREV] = fp_floor + fp_wall
    box[F_MASS] = spring_force(1.0, 0.0, drive.z0, drive.v0, drive) + box[FP_PREV] - drive.mass * drive.gravity
    box[U_NOW] = drive.amplitude
    for k in range(drive.modes.shape[0]):
        at = MODES_AT + MODE_SLOTS * k
        box[at] = drive.mode_start[k, 0]
        box[at + 1] = drive.mode_start[k, 1]
    _modal_push(box, 1.0, 0.0, drive)
    box[WIN_FLOOR] = 0.0
    box[WIN_WALL] = 0.0
    box[DISSIPATED] = 0.0
    box[WORK] = 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _record(row, step, cos_wt, sin_wt, x, active, box, drive, samples):
    """One row of :data:`pdsim.rundir.timeseries.SAMPLE_FIELDS` at the end of ``step`` (drive phase w t)."""
    k = drive.steps_per_sample
    low, high, count = np.inf, -np.inf, 0
    for i in range(x.shape[0]):
        if active[i]:
            low = min(low, x[i, 2])
            high = max(high, x[i, 2])
            count += 1
    if drive.modes.shape[0]:
        # the analysis takes F = M gamma - F_p (the reference mass M) from the windows, as for the kinematic drive
        speed, rest = _modal_point(box, drive)
        zdot = speed - rest * drive.amplitude * drive.omega * sin_wt
        force = 0.0
    elif drive.coupled:
        zdot = box[V_MASS]
        force = spring_force(cos_wt, sin_wt, box[Z_MASS], zdot, drive)
    else:
        zdot = drive.amplitude * drive.omega * cos_wt
        force = 0.0
    samples[row, 0] = step
    samples[row, 1] = box[Z_BOX]
    samples[row, 2] = zdot
    samples[row, 3] = force
    samples[row, 4] = box[WIN_FLOOR] / k
    samples[row, 5] = box[WIN_WALL] / k
    samples[row, 6] = low if count else np.nan
    samples[row, 7] = high if count else np.nan
    samples[row, 8] = count
    samples[row, 9] = box[Z_BOX] - drive.z0
    box[WIN_FLOOR] = 0.0
    box[WIN_WALL] = 0.0


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _leave_domain(x, v, w, active, x_ref, lo0, lo1, lo2, hi0, hi1, hi2, domain):
    """Deletes the spheres outside the domain, as LIGGGHTS deletes atoms outside a fixed boundary,
    parked at rest where the last build saw them; the bed's extent ``lo``, ``hi`` spares the per-sphere
    test while it is inside. Returns whether one was deleted (the neighbour list is then rebuilt)."""
    if (domain.xlo <= lo0 and hi0 <= domain.xhi and domain.ylo <= lo1 and hi1 <= domain.yhi
            and domain.zlo <= lo2 and hi2 <= domain.zhi):
        return False
    deleted = False
    for i in range(x.shape[0]):
        if active[i] and not (domain.xlo <= x[i, 0] <= domain.xhi and domain.ylo <= x[i, 1] <= domain.yhi
                              and domain.zlo <= x[i, 2] <= domain.zhi):
            active[i] = False
            deleted = True
            for k in range(3):
                x[i, k] = x_ref[i, k]
                v[i, k] = 0.0
                w[i, k] = 0.0
    return deleted


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _extent(x, x_ref, lo, hi):
    """Spheres lo..hi-1 in one pass: the largest squared displacement since the last build, and the
    lowest and highest centre along each axis."""
    moved2 = 0.0
    lo0 = lo1 = lo2 = np.inf
    hi0 = hi1 = hi2 = -np.inf
    for i in range(lo, hi):
        a, b, c = x[i, 0], x[i, 1], x[i, 2]
        d0 = a - x_ref[i, 0]
        d1 = b - x_ref[i, 1]
        d2 = c - x_ref[i, 2]
        moved2 = max(moved2, d0 * d0 + d1 * d1 + d2 * d2)
        lo0, hi0 = min(lo0, a), max(hi0, a)
        lo1, hi1 = min(lo1, b), max(hi1, b)
        lo2, hi2 = min(lo2, c), max(hi2, c)
    return moved2, lo0, lo1, lo2, hi0, hi1, hi2


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _kick_drift(x, v, w, f, tq, active, x_ref, kick, spin, uniform, dt, half_skin2, vertical, domain):
    """First half of a velocity-Verlet step of the spheres (``fix nve/sphere``'s initial_integrate).

    Returns whether the neighbour list must be rebuilt: a sphere moved more
    than half the skin since the last build (LIGGGHTS's ``check yes``), or
    left the domain (:func:`_leave_domain`).
    """
    # a deleted sphere feels no force (compute_forces leaves its f and tq at zero) and is parked at
    # rest inside the domain: the updates need no test, and over the flat arrays they vectorise
    n = x.shape[0]
    if vertical:
        # strict 1D: x, y, v_x, v_y stay as they are, no rotation
        for i in range(n):
            v[i, 2] += kick[i] * f[i, 2]
            x[i, 2] += dt * v[i, 2]
    elif uniform:
        # one class: the flat loops vectorise
        a, b = kick[0], spin[0]
        xs, vs, ws, fs, ts = x.reshape(-1), v.reshape(-1), w.reshape(-1), f.reshape(-1), tq.reshape(-1)
        for k in range(xs.size):
            vs[k] += a * fs[k]
            xs[k] += dt * vs[k]
            ws[k] += b * ts[k]
    else:
        for i in range(n):
            a, b = kick[i], spin[i]
            for k in range(3):
                v[i, k] += a * f[i, k]
                x[i, k] += dt * v[i, k]
                w[i, k] += b * tq[i, k]
    moved2, lo0, lo1, lo2, hi0, hi1, hi2 = _extent(x, x_ref, 0, n)
    deleted = _leave_domain(x, v, w, active, x_ref, lo0, lo1, lo2, hi0, hi1, hi2, domain)
    return moved2 > half_skin2 or deleted


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _kick(v, w, f, tq, active, kick, spin, uniform, vertical):
    """Second half kick of the spheres (``fix nve/sphere``'s final_integrate); see :func:`_kick_drift`."""
    if vertical:
        for i in range(v.shape[0]):
            v[i, 2] += kick[i] * f[i, 2]
        return
    if uniform:
        a, b = kick[0], spin[0]
        vs, ws, fs, ts = v.reshape(-1), w.reshape(-1), f.reshape(-1), tq.reshape(-1)
        for k in range(vs.size):
            vs[k] += a * fs[k]
            ws[k] += b * ts[k]
        return
    for i in range(v.shape[0]):
        a, b = kick[i], spin[i]
        for k in range(3):
            v[i, k] += a * f[i, k]
            w[i, k] += b * tq[i, k]


# The step's bookkeeping outside the spheres, shared by the serial and the blocked path so that both
# integrate the primary and sample the same way.


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _clock_at(step, drive):
    """The clock of :func:`_clock` after ``step``: the step counters within the period and the sample
    interval (kept as counters: no integer division per step), a step's rotation, cos and sin of w t."""
    in_period = (step - drive.settle_steps) % drive.steps_per_period
    in_sample = (step - drive.settle_steps) % drive.steps_per_sample
    rot_cos = math.cos(2.0 * math.pi / drive.steps_per_period)
    rot_sin = math.sin(2.0 * math.pi / drive.steps_per_period)
    phase = _drive_phase(in_period, drive)
    return in_period, in_sample, rot_cos, rot_sin, math.cos(phase), math.sin(phase)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _clock(in_period, in_sample, cos_wt, sin_wt, rot_cos, rot_sin, driving, drive):
    """Advances the step counters of the period and the sample interval and cos, sin of w t by a step.

    cos and sin advance by a rotation each step and are recomputed exactly at every sample: the drift
    in between (~1e-16 per step) is below the rounding of LIGGGHTS's own cos(w dt step - phase0) at
    large step numbers.
    """
    in_period += 1
    if in_period == drive.steps_per_period:
        in_period = 0
    in_sample += 1
    if in_sample == drive.steps_per_sample:
        in_sample = 0
    if driving:
        if in_sample == 0:
            phase = _drive_phase(in_period, drive)
            cos_wt, sin_wt = math.cos(phase), math.sin(phase)
        else:
            cos_wt, sin_wt = cos_wt * rot_cos - sin_wt * rot_sin, sin_wt * rot_cos + cos_wt * rot_sin
    return in_period, in_sample, cos_wt, sin_wt


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _move_box(box, coupled, modal, driving, cos_wt, sin_wt, dt, kick_mass, drive):
    """The box's step: the primary's half kick and drift (coupled), the modes' half kicks and drifts and the
    box moved by its point's velocity (``modal``: coupled to modes), or the kinematic drive's."""
    if modal:
        _modal_kick(box, 0.5 * dt, drive)
        for k in range(drive.modes.shape[0]):
            at = MODES_AT + MODE_SLOTS * k
            box[at] += dt * box[at + 1]
        # the box moves by its point's displacement this step: the modes' half-step velocities, as the
        # primary's, and the base's share by its own displacement (u_b^{n+1} - u_b^n) / dt
        speed, rest = _modal_point(box, drive)
        u = drive.amplitude * cos_wt
        box[V_BOX] = speed + rest * (u - box[U_NOW]) / dt
        box[U_NOW] = u
        box[Z_BOX] += dt * box[V_BOX]
    elif coupled:
        box[V_MASS] += kick_mass * box[F_MASS]
        box[Z_MASS] += dt * box[V_MASS]
        box[V_BOX] = box[V_MASS]
        box[Z_BOX] = box[Z_MASS]
    elif driving:
        box[V_BOX] = drive.amplitude * drive.omega * cos_wt
        box[Z_BOX] += dt * box[V_BOX]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _push_box(box, fp_floor, fp_wall, coupled, modal, cos_wt, sin_wt, kick_mass, drive):
    """Eq. (1)'s force on the primary with the previous step's F_p, then its second half kick."""
    if modal:
        _modal_push(box, cos_wt, sin_wt, drive)
        box[FP_PREV] = fp_floor + fp_wall
    elif coupled:
        box[F_MASS] = (spring_force(cos_wt, sin_wt, box[Z_MASS], box[V_MASS], drive) + box[FP_PREV]
                       - drive.mass * drive.gravity)
        box[FP_PREV] = fp_floor + fp_wall


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _end_step(box, fp_floor, fp_wall, coupled, modal, driving, in_sample, row, step, cos_wt, sin_wt, kick_mass, x,
              active, drive, samples):
    """The primary's (or the modes') second half kick, the window sums of F_p and the sample at its steps;
    returns the row."""
    if modal:
        _modal_kick(box, 0.5 * drive.dt, drive)
    elif coupled:
        box[V_MASS] += kick_mass * box[F_MASS]
    if driving:
        box[WIN_FLOOR] += fp_floor
        box[WIN_WALL] += fp_wall
        if in_sample == 0:
            _record(row, step, cos_wt, sin_wt, x, active, box, drive, samples)
            row += 1
    return row


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _audit(box, fp, taken, dt):
    """The energy audit's sums over the drive: the contacts' dissipation, and the box's work on the spheres,
    -F_p v_box dt (the walls push the spheres with -F_p while moving at the box's velocity)."""
    box[DISSIPATED] += taken * dt
    box[WORK] -= fp * box[V_BOX] * dt


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _dissipation(v, w, f, tq, fd, active, kick, spin, vertical, walls_z, v_box):
    """The power the contacts' damping and friction take in this step: -sum_i (fd_i . v_i + tq_i . w_i) +
    (the walls' dissipative forces, vertical) . v_box, with the step's full velocities v + kick f: in velocity
    Verlet a force's work over its two half kicks is exactly F . v_{n+1} dt, so the spheres' kinetic energy
    sees this, not F . v_{n+1/2} dt (which counts a well damped contact's loss high by c dt / 2m). Every
    torque is friction's (Eq. 7 has no spring)."""
    total = 0.0
    for i in range(v.shape[0]):
        if not active[i]:
            continue
        a = kick[i]
        if vertical:
            total += fd[i, 2] * (v[i, 2] + a * f[i, 2])
            continue
        b = spin[i]
        for k in range(3):
            total += fd[i, k] * (v[i, k] + a * f[i, k]) + tq[i, k] * (w[i, k] + b * tq[i, k])
    return walls_z * v_box - total


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _rebuild(x, active, x_ref, cutoff, pairs, head, after, cell_of, box, kinds, skin):
    """A new neighbour list from the current positions; returns the pair count (-1: the list overflowed)."""
    n_pairs = build_pairs(x, active, cutoff, pairs, head, after, cell_of, kinds, skin)
    if n_pairs < 0:
        return -1
    box[N_PAIRS] = n_pairs
    for i in range(x.shape[0]):
        for k in range(3):
            x_ref[i, k] = x[i, k]
    box[REBUILDS] += 1.0
    return n_pairs


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _kicks(kinds, dt):
    """Each sphere's half-kick factors dt/2m and dt/2I, into the workspaces of ``kinds``, and whether
    they are all the same (one class: the kicks then take the vectorised loops over the flat arrays)."""
    kick, spin = kinds.kick, kinds.spin
    uniform = True
    for i in range(kick.shape[0]):
        kick[i] = 0.5 * dt / _mass_of(kinds, i)
        spin[i] = 0.5 * dt / _inertia_of(kinds, i)
        uniform = uniform and kick[i] == kick[0] and spin[i] == spin[0]
    return kick, spin, uniform and kick.shape[0] > 0


@njit(cache=True, error_model="numpy", nogil=True, _nrt=False)
def advance(first_step, n_steps, driving, x, v, w, f, tq, fd, active, x_ref, pairs, head, after, cell_of, box,
            samples, row, spheres, kinds, pp, pw, walls, mesh, domain, drive):
    """Velocity-Verlet steps first_step+1 .. first_step+n_steps (see the module docstring).

    ``driving`` False: settling in the static box at z0 under the settling
    drag, the mass held. Samples of the drive go to ``samples[row:]``.
    Returns the next free sample row, or -1 if the pair list overflowed (the
    state is then mid-step and the run cannot go on).

    Compiled without numba's reference counting (``_nrt=False``; nothing here
    allocates): its atomic increments and decrements of every array passed to
    a helper otherwise cost more than the whole step of a 15-sphere column. It
    releases the GIL, so a run can go on beside another in a thread.
    """
    dt = drive.dt
    kick, spin, uniform = _kicks(kinds, dt)
    kick_mass = 0.5 * dt / drive.mass  # LIGGGHTS's fix nve: dtf / m, then times f
    vertical = spheres.strict_1d
    half_skin2 = (0.5 * drive.skin) ** 2
    cutoff = 2.0 * spheres.radius + drive.skin
    coupled = driving and drive.coupled
    # decided once: a test of the modes' array in every step's bookkeeping cost 0.75 us a step (12 %)
    modal = coupled and drive.modes.shape[0] > 0
    drag = 0.0 if driving else drive.settle_drag
    n_pairs = int(box[N_PAIRS])
    in_period, in_sample, rot_cos, rot_sin, cos_wt, sin_wt = _clock_at(first_step, drive)
    for step in range(first_step + 1, first_step + n_steps + 1):
        rebuild = _kick_drift(x, v, w, f, tq, active, x_ref, kick, spin, uniform, dt, half_skin2, vertical, domain)
        in_period, in_sample, cos_wt, sin_wt = _clock(in_period, in_sample, cos_wt, sin_wt, rot_cos, rot_sin,
                                                      driving, drive)
        _move_box(box, coupled, modal, driving, cos_wt, sin_wt, dt, kick_mass, drive)
        if rebuild:
            n_pairs = _rebuild(x, active, x_ref, cutoff, pairs, head, after, cell_of, box, kinds, drive.skin)
            if n_pairs < 0:
                return -1
        fp_floor, fp_wall, walls_z = compute_forces(x, v, w, f, tq, fd, active, pairs, n_pairs, box[Z_BOX],
                                                    box[V_BOX], drag, spheres, kinds, pp, pw, walls, mesh)
        if driving:
            _audit(box, fp_floor + fp_wall,
                   _dissipation(v, w, f, tq, fd, active, kick, spin, vertical, walls_z, box[V_BOX]), dt)
        _push_box(box, fp_floor, fp_wall, coupled, modal, cos_wt, sin_wt, kick_mass, drive)
        _kick(v, w, f, tq, active, kick, spin, uniform, vertical)
        row = _end_step(box, fp_floor, fp_wall, coupled, modal, driving, in_sample, row, step, cos_wt, sin_wt,
                        kick_mass, x, active, drive, samples)
    return row


# -- the blocked path: the same step on several cores, for big beds ---------------------------------------
#
# The spheres are cut into as many parts of consecutive indices as there are threads, each part owning
# its spheres' forces: its thread computes the pairs whose first sphere is its own, and again those whose
# second sphere only is its own (pairs across a cut, computed by both parts). A sphere's forces are then
# summed in list order, as the serial loop sums them: its pairs as the second sphere whose first sphere
# lies in an earlier part come first in the list, then the pairs of its own part in list order. The
# box's share is summed serially sphere by sphere. So the blocked path computes the serial path's
# numbers bit for bit, whatever the number of threads, and a run keeps its key whichever path ran it.

EXTENT_SIZE = 8
"""Per part: the largest squared displacement since the last build and the bed's extent (lo, hi); and the
power its spheres' contacts take (pairs it owns, its spheres' walls)."""


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _cut(weight, total, edges, part_of):
    """Consecutive spheres into parts of about equal summed ``weight`` (``total`` in all)."""
    n = part_of.shape[0]
    parts = edges.shape[0] - 1
    edges[0] = 0
    b = 1
    running = 0
    for i in range(n):
        while b < parts and running >= total * b // parts:
            edges[b] = i
            b += 1
        running += weight[i]
    while b <= parts:
        edges[b] = n
        b += 1
    for b in range(parts):
        for i in range(edges[b], edges[b + 1]):
            part_of[i] = b


@njit(cache=True, error_model="numpy", _nrt=False)
def split_pairs(pairs, n_pairs, n, edges, own, cross, cross_start, part_of):
    """Cuts the spheres into ``len(edges) - 1`` parts of consecutive indices and about equal work: part
    b owns spheres ``edges[b]:edges[b+1]`` and the listed pairs ``own[b]:own[b+1]`` (those whose first
    sphere it owns: the list is ordered by first sphere, :func:`build_pairs`), and computes again the
    pairs ``cross[cross_start[b]:cross_start[b+1]]`` whose second sphere only is its own, in list order.

    The work of a sphere is its pairs as first sphere, and the pairs across a cut it is the second
    sphere of: cut once by the first, then again with the pairs that cut puts across it.
    """
    parts = edges.shape[0] - 1
    weight = cross  # room for a weight per sphere until the cross pairs are listed (capacity >= n)
    for i in range(n):
        weight[i] = 0
    for p in range(n_pairs):
        weight[pairs[p, 0]] += 1
    _cut(weight, n_pairs, edges, part_of)
    across = 0
    for p in range(n_pairs):
        j = pairs[p, 1]
        if part_of[j] != part_of[pairs[p, 0]]:
            weight[j] += 1
            across += 1
    _cut(weight, n_pairs + across, edges, part_of)
    b = 0
    for p in range(n_pairs):
        while b < parts and pairs[p, 0] >= edges[b]:
            own[b] = p
            b += 1
    while b <= parts:
        own[b] = n_pairs
        b += 1
    # a counting sort by the second sphere's part, in list order: count, start, fill (each part's start
    # is its cursor, which then ends at the next part's start), shift the starts back
    for b in range(parts + 1):
        cross_start[b] = 0
    for p in range(n_pairs):
        b = part_of[pairs[p, 1]]
        if b != part_of[pairs[p, 0]]:
            cross_start[b + 1] += 1
    for b in range(parts):
        cross_start[b + 1] += cross_start[b]
    for p in range(n_pairs):
        b = part_of[pairs[p, 1]]
        if b != part_of[pairs[p, 0]]:
            cross[cross_start[b]] = p
            cross_start[b] += 1
    for b in range(parts, 0, -1):
        cross_start[b] = cross_start[b - 1]
    cross_start[0] = 0


@njit(cache=True, error_model="numpy", parallel=True, _nrt=False)
def _blocked_kick_drift(x, v, w, f, tq, x_ref, kick, spin, dt, edges, extent, pending, drift):
    """With ``pending`` the last step's second half kick (:func:`_kick`), then with ``drift`` this step's
    first and the drift (:func:`_kick_drift`), part by part; each part's displacement and extent in ``extent``.

    A step's second half kick waits for this loop because another part may still read a sphere's
    velocity for a pair across the cut while the forces are computed.
    """
    for b in prange(edges.shape[0] - 1):
        for i in range(edges[b], edges[b + 1]):
            for k in range(3):
                if pending:
                    v[i, k] += kick[i] * f[i, k]
                    w[i, k] += spin[i] * tq[i, k]
                if drift:
                    v[i, k] += kick[i] * f[i, k]
                    x[i, k] += dt * v[i, k]
                    w[i, k] += spin[i] * tq[i, k]
        moved2, lo0, lo1, lo2, hi0, hi1, hi2 = _extent(x, x_ref, edges[b], edges[b + 1])
        extent[b, 0] = moved2
        extent[b, 1] = lo0
        extent[b, 2] = lo1
        extent[b, 3] = lo2
        extent[b, 4] = hi0
        extent[b, 5] = hi1
        extent[b, 6] = hi2


@njit(cache=True, error_model="numpy", _nrt=False)
def _part_forces(b, x, v, w, f, tq, fd, active, pairs, edges, own, cross, cross_start, z_box, v_box, drag, spheres,
                 kinds, pp, pw, walls, mesh, faces, share, part_touches):
    """Part b's spheres: their pair forces (see the section's comment), walls (:func:`_sphere_walls`, the
    faces each touches in ``faces``, their forces in ``share``)."""
    lo, hi = edges[b], edges[b + 1]
    for i in range(lo, hi):
        for k in range(3):
            f[i, k] = 0.0
            tq[i, k] = 0.0
            fd[i, k] = 0.0
    for c in range(cross_start[b], cross_start[b + 1]):
        p = cross[c]
        j = pairs[p, 1]
        touch, fx, fy, fz, tx, ty, tz, ux, uy, uz, gx, gy, gz = _pair(pairs[p, 0], j, x, v, w, kinds, pp)
        if touch:
            _onto_second(f, tq, j, fx, fy, fz, ux, uy, uz)
            _dissipative(fd, j, -1, -gx, -gy, -gz)
    walls_z = 0.0
    for p in range(own[b], own[b + 1]):
        i = pairs[p, 0]
        j = pairs[p, 1]
        touch, fx, fy, fz, tx, ty, tz, ux, uy, uz, gx, gy, gz = _pair(i, j, x, v, w, kinds, pp)
        if touch:
            _onto_first(f, tq, i, fx, fy, fz, tx, ty, tz)
            _dissipative(fd, i, j if j < hi else -1, gx, gy, gz)
            if j < hi:
                _onto_second(f, tq, j, fx, fy, fz, ux, uy, uz)
    touches = False
    for i in range(lo, hi):
        mask = 0
        if active[i]:
            mask, a0, a1, a2, a3, a4, a5, q = _sphere_walls(i, x, v, w, f, tq, fd, z_box, v_box, drag, spheres,
                                                            kinds, pw, walls, mesh)
            walls_z += q
            share[i, 0] = a0
            share[i, 1] = a1
            share[i, 2] = a2
            share[i, 3] = a3
            share[i, 4] = a4
            share[i, 5] = a5
        faces[i] = mask
        touches = touches or mask != 0
    part_touches[b] = touches
    return walls_z


@njit(cache=True, error_model="numpy", parallel=True, _nrt=False)
def _blocked_forces(x, v, w, f, tq, fd, active, pairs, edges, own, cross, cross_start, z_box, v_box, drag, spheres,
                    kinds, pp, pw, walls, mesh, faces, share, part_touches, extent):
    """:func:`_part_forces` of every part, in parallel."""
    for b in prange(edges.shape[0] - 1):
        extent[b, 7] = _part_forces(b, x, v, w, f, tq, fd, active, pairs, edges, own, cross, cross_start, z_box,
                                    v_box, drag, spheres, kinds, pp, pw, walls, mesh, faces, share, part_touches)


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def _blocked_share(edges, faces, share, part_touches):
    """The box's share of the walls' forces, summed sphere by sphere as the serial path sums it."""
    fp_floor = 0.0
    fp_wall = 0.0
    for b in range(edges.shape[0] - 1):
        if part_touches[b]:
            for i in range(edges[b], edges[b + 1]):
                if faces[i]:
                    fp_floor, fp_wall = _box_share(fp_floor, fp_wall, faces[i], share[i, 0], share[i, 1],
                                                   share[i, 2], share[i, 3], share[i, 4], share[i, 5])
    return fp_floor, fp_wall


@njit(cache=True, error_model="numpy", nogil=True, _nrt=False)
def advance_blocked(first_step, n_steps, driving, x, v, w, f, tq, fd, active, x_ref, pairs, head, after, cell_of, box,
                    samples, row, edges, own, cross, cross_start, part_of, extent, faces, share, part_touches,
                    spheres, kinds, pp, pw, walls, mesh, domain, drive):
    """:func:`advance` with the spheres' work in ``len(edges) - 1`` parts, on as many threads as numba
    is given (see the section's comment): the same numbers. Not for the strict 1D column."""
    n = x.shape[0]
    parts = edges.shape[0] - 1
    dt = drive.dt
    kick, spin, _ = _kicks(kinds, dt)
    kick_mass = 0.5 * dt / drive.mass
    half_skin2 = (0.5 * drive.skin) ** 2
    cutoff = 2.0 * spheres.radius + drive.skin
    coupled = driving and drive.coupled
    # decided once: a test of the modes' array in every step's bookkeeping cost 0.75 us a step (12 %)
    modal = coupled and drive.modes.shape[0] > 0
    drag = 0.0 if driving else drive.settle_drag
    n_pairs = int(box[N_PAIRS])
    split_pairs(pairs, n_pairs, n, edges, own, cross, cross_start, part_of)
    in_period, in_sample, rot_cos, rot_sin, cos_wt, sin_wt = _clock_at(first_step, drive)
    for step in range(first_step + 1, first_step + n_steps + 1):
        # the last step's second kick (the last call ended with its own) with this step's first and drift
        _blocked_kick_drift(x, v, w, f, tq, x_ref, kick, spin, dt, edges, extent, step > first_step + 1, True)
        moved2 = 0.0
        lo0 = lo1 = lo2 = np.inf
        hi0 = hi1 = hi2 = -np.inf
        for b in range(parts):
            moved2 = max(moved2, extent[b, 0])
            lo0, lo1, lo2 = min(lo0, extent[b, 1]), min(lo1, extent[b, 2]), min(lo2, extent[b, 3])
            hi0, hi1, hi2 = max(hi0, extent[b, 4]), max(hi1, extent[b, 5]), max(hi2, extent[b, 6])
        deleted = _leave_domain(x, v, w, active, x_ref, lo0, lo1, lo2, hi0, hi1, hi2, domain)
        in_period, in_sample, cos_wt, sin_wt = _clock(in_period, in_sample, cos_wt, sin_wt, rot_cos, rot_sin,
                                                      driving, drive)
        _move_box(box, coupled, modal, driving, cos_wt, sin_wt, dt, kick_mass, drive)
        if moved2 > half_skin2 or deleted:
            n_pairs = _rebuild(x, active, x_ref, cutoff, pairs, head, after, cell_of, box, kinds, drive.skin)
            if n_pairs < 0:
                return -1
            split_pairs(pairs, n_pairs, n, edges, own, cross, cross_start, part_of)
        _blocked_forces(x, v, w, f, tq, fd, active, pairs, edges, own, cross, cross_start, box[Z_BOX], box[V_BOX],
                        drag, spheres, kinds, pp, pw, walls, mesh, faces, share, part_touches, extent)
        fp_floor, fp_wall = _blocked_share(edges, faces, share, part_touches)
        if driving:
            walls_z = 0.0
            for b in range(parts):
                walls_z += extent[b, 7]
            _audit(box, fp_floor + fp_wall,
                   _dissipation(v, w, f, tq, fd, active, kick, spin, False, walls_z, box[V_BOX]), dt)
        _push_box(box, fp_floor, fp_wall, coupled, modal, cos_wt, sin_wt, kick_mass, drive)
        row = _end_step(box, fp_floor, fp_wall, coupled, modal, driving, in_sample, row, step, cos_wt, sin_wt,
                        kick_mass, x, active, drive, samples)
    if n_steps > 0:
        _blocked_kick_drift(x, v, w, f, tq, x_ref, kick, spin, dt, edges, extent, True, False)
    return row
