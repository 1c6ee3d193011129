"""The compiled kernels of the native engine: contact forces, neighbour list, time stepping.

Every model parameter arrives as an argument (the namedtuples of
:mod:`pdsim.native.params`), never as a module global: numba freezes globals
into the compiled code, and with ``cache=True`` a cached function would keep
the old values silently. The only module-level names used inside the kernels
are the indices of the ``box`` state array below, which are layout, not physics.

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
3. forces: Eqs. (6)-(7) between spheres and with the five walls, gravity;
4. the force on the mass, Eqs. (1)-(2): K(u - z) + C(u' - z'_{n+1/2}) + F_p - M g,
   with F_p the force of the spheres on the box of the *previous* step (what
   ``f_floor[3]`` holds while a step is being assembled);
5. second half kicks; sampling at the end of the step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# indices into the ``box`` state array (layout only)
Z_BOX, V_BOX, Z_MASS, V_MASS, F_MASS, FP_PREV, WIN_FLOOR, WIN_WALL, REBUILDS = range(9)
BOX_STATE_SIZE = 9

MAX_CELLS_PER_AXIS = 64
"""Caps the cell grid when a sphere flies far from the others; cells only grow, so no pair is missed."""


# -- Eqs. (6)-(7) ---------------------------------------------------------------
#
# The per-contact helpers take and return scalars only: passing an array into a
# non-inlined numba function costs an atomic reference-count increment and
# decrement per array and call, which for 250 spheres and five walls made the
# force loop ten times slower than the arithmetic in it.


@njit(cache=True, _nrt=False)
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
    root = math.sqrt(overlap)
    fn = contact.k_n * overlap * root - contact.gamma_n * root * vn
    if contact.limit_force and fn < 0.0:
        fn = 0.0  # limitForce on: no attraction at the end of a contact
    gammat = contact.gamma_s * root
    vrel = math.sqrt(tx * tx + ty * ty + tz * tz)
    friction = contact.friction * abs(fn)
    gamma = friction / vrel if friction < gammat * vrel else gammat
    ftx, fty, ftz = -gamma * tx, -gamma * ty, -gamma * tz
    # the contact point is at -arm e: torque -arm (e x F_t); arm is folded into s, so use it here
    return (fn * ex + ftx, fn * ey + fty, fn * ez + ftz, ey * ftz - ez * fty, ez * ftx - ex * ftz, ex * fty - ey * ftx)


@njit(cache=True, _nrt=False)
def _pair_forces(x, v, w, f, tq, active, pairs, radius, contact, rotate):
    """Eqs. (6)-(7) for every listed pair in contact; normal from j to i, torque at the contact point."""
    radsum = 2.0 * radius
    for p in range(pairs.shape[0]):
        i = pairs[p, 0]
        j = pairs[p, 1]
        if not (active[i] and active[j]):
            continue
        dx = x[i, 0] - x[j, 0]
        dy = x[i, 1] - x[j, 1]
        dz = x[i, 2] - x[j, 2]
        rsq = dx * dx + dy * dy + dz * dz
        if rsq >= radsum * radsum:
            continue
        r = math.sqrt(rsq)
        overlap = radsum - r
        arm = radius - 0.5 * overlap
        fx, fy, fz, cx, cy, cz = _contact(
            dx / r, dy / r, dz / r, overlap,
            v[i, 0] - v[j, 0], v[i, 1] - v[j, 1], v[i, 2] - v[j, 2],
            arm * (w[i, 0] + w[j, 0]), arm * (w[i, 1] + w[j, 1]), arm * (w[i, 2] + w[j, 2]),
            contact,
        )
        f[i, 0] += fx
        f[i, 1] += fy
        f[i, 2] += fz
        f[j, 0] -= fx
        f[j, 1] -= fy
        f[j, 2] -= fz
        if rotate:
            # i's contact point is at -arm e with F_t, j's at +arm e with -F_t: the same torque
            tq[i, 0] -= arm * cx
            tq[i, 1] -= arm * cy
            tq[i, 2] -= arm * cz
            tq[j, 0] -= arm * cx
            tq[j, 1] -= arm * cy
            tq[j, 2] -= arm * cz


@njit(cache=True, _nrt=False)
def _wall(axis, distance, radius, vx, vy, vz, wx, wy, wz, contact):
    """Eqs. (6)-(7) between a sphere and a planar wall normal to ``axis`` at signed ``distance``.

    ``distance`` is the centre minus the wall along the axis, so the normal
    points from the wall to the sphere; ``v`` is the sphere's velocity relative
    to the wall. Returns (force, torque) on the sphere, zero without overlap.
    """
    overlap = radius - abs(distance)
    if overlap <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    sign = 1.0 if distance >= 0.0 else -1.0
    ex = sign if axis == 0 else 0.0
    ey = sign if axis == 1 else 0.0
    ez = sign if axis == 2 else 0.0
    arm = radius - 0.5 * overlap  # LIGGGHTS's lever arm for a wall contact is also R - a/2
    fx, fy, fz, cx, cy, cz = _contact(ex, ey, ez, overlap, vx, vy, vz, arm * wx, arm * wy, arm * wz, contact)
    return fx, fy, fz, -arm * cx, -arm * cy, -arm * cz


@njit(cache=True, _nrt=False)
def compute_forces(x, v, w, f, tq, active, pairs, z_box, v_box, drag, spheres, pp, pw, walls):
    """All forces and torques on the spheres; returns (F_p floor, F_p walls), the vertical
    forces *on the box by the spheres* (negative when the spheres push down).

    Walls are the faces of the open box (floor at z_box, lateral walls at
    x = 0, W_x and y = 0, W_y up to the wall height), two-sided like LIGGGHTS
    mesh faces; a sphere acts on a face only while its centre projects inside
    it. Edge and corner contacts of LIGGGHTS's meshes arise only for a sphere
    above the walls, a run the analysis rejects anyway. ``drag`` is the
    settling drag -c v (``fix viscous``, N s/m; zero during the drive).
    """
    n = x.shape[0]
    r = spheres.radius
    rotate = not spheres.strict_1d
    for i in range(n):
        for k in range(3):
            f[i, k] = 0.0
            tq[i, k] = 0.0
    _pair_forces(x, v, w, f, tq, active, pairs, r, pp, rotate)
    fp_floor = 0.0
    fp_wall = 0.0
    width_x, width_y, height = walls.width_x, walls.width_y, walls.height
    weight = spheres.mass * spheres.gravity
    for i in range(n):
        if not active[i]:
            continue
        px, py, pz = x[i, 0], x[i, 1], x[i, 2] - z_box
        vx, vy, vz = v[i, 0], v[i, 1], v[i, 2] - v_box
        wx, wy, wz = w[i, 0], w[i, 1], w[i, 2]
        inside_x = 0.0 <= px <= width_x
        inside_y = 0.0 <= py <= width_y
        # sums in LIGGGHTS's order: pair forces, then floor and walls (fix wall/gran), then gravity
        fx, fy, fz, cx, cy, cz = f[i, 0], f[i, 1], f[i, 2], tq[i, 0], tq[i, 1], tq[i, 2]
        lateral = walls.lateral and 0.0 <= pz <= height
        # face 0 the floor, then the four lateral walls (LIGGGHTS's mesh order), each only
        # when the sphere reaches it: the cheap tests come first
        for face in range(5):
            if face == 0:
                axis, dist, reach = 2, pz, inside_x and inside_y
            elif face < 3:
                axis, dist, reach = 0, (px if face == 1 else px - width_x), lateral and inside_y
            else:
                axis, dist, reach = 1, (py if face == 3 else py - width_y), lateral and inside_x
            if not (reach and abs(dist) < r):
                continue
            ax, ay, az, bx, by, bz = _wall(axis, dist, r, vx, vy, vz, wx, wy, wz, pw)
            fx += ax
            fy += ay
            fz += az
            cx += bx
            cy += by
            cz += bz
            if face == 0:
                fp_floor -= az
            else:
                fp_wall -= az
        fz -= weight
        if spheres.strict_1d:
            # strict 1D (``setforce 0 0 NULL``): motion along z only
            fx = 0.0
            fy = 0.0
        if drag != 0.0:
            # the settling drag comes after setforce in the deck, on the lab velocity
            fx -= drag * v[i, 0]
            fy -= drag * v[i, 1]
            fz -= drag * v[i, 2]
        f[i, 0] = fx
        f[i, 1] = fy
        f[i, 2] = fz
        if rotate:
            tq[i, 0] = cx
            tq[i, 1] = cy
            tq[i, 2] = cz
    return fp_floor, fp_wall


# -- neighbour list ---------------------------------------------------------------


@njit(cache=True)
def build_pairs(x, active, cutoff):
    """Verlet list: every pair (i < j) of active spheres closer than ``cutoff``, found with a cell list.

    Cells are at least ``cutoff`` wide, so the partners of a sphere lie in its
    own and the 26 adjacent cells.
    """
    n = x.shape[0]
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for i in range(n):
        if active[i]:
            for k in range(3):
                lo[k] = min(lo[k], x[i, k])
                hi[k] = max(hi[k], x[i, k])
    if not lo[0] <= hi[0]:
        return np.empty((0, 2), dtype=np.int64)
    cells = np.empty(3, dtype=np.int64)
    size = np.empty(3)
    for k in range(3):
        span = hi[k] - lo[k]
        cells[k] = max(1, min(MAX_CELLS_PER_AXIS, int(span / cutoff)))
        size[k] = max(span / cells[k], cutoff)
    head = np.full(cells[0] * cells[1] * cells[2], -1, dtype=np.int64)
    after = np.full(n, -1, dtype=np.int64)
    where = np.zeros((n, 3), dtype=np.int64)
    for i in range(n):
        if not active[i]:
            continue
        for k in range(3):
            where[i, k] = min(cells[k] - 1, int((x[i, k] - lo[k]) / size[k]))
        c = (where[i, 0] * cells[1] + where[i, 1]) * cells[2] + where[i, 2]
        after[i] = head[c]
        head[c] = i
    pairs = np.empty((8 * n + 16, 2), dtype=np.int64)
    count = 0
    cut2 = cutoff * cutoff
    for i in range(n):
        if not active[i]:
            continue
        for a in range(max(0, where[i, 0] - 1), min(cells[0], where[i, 0] + 2)):
            for b in range(max(0, where[i, 1] - 1), min(cells[1], where[i, 1] + 2)):
                for c in range(max(0, where[i, 2] - 1), min(cells[2], where[i, 2] + 2)):
                    j = head[(a * cells[1] + b) * cells[2] + c]
                    while j >= 0:
                        if j > i:
                            d0 = x[i, 0] - x[j, 0]
                            d1 = x[i, 1] - x[j, 1]
                            d2 = x[i, 2] - x[j, 2]
                            if d0 * d0 + d1 * d1 + d2 * d2 < cut2:
                                if count == pairs.shape[0]:
                                    bigger = np.empty((2 * count, 2), dtype=np.int64)
                                    bigger[:count] = pairs
                                    pairs = bigger
                                pairs[count, 0] = i
                                pairs[count, 1] = j
                                count += 1
                        j = after[j]
    return pairs[:count].copy()


# -- time stepping ----------------------------------------------------------------


@njit(cache=True, _nrt=False)
def _drive_phase(step, drive):
    """w t for t = (step - settle_steps) dt, reduced to one period before the trigonometry."""
    k = (step - drive.settle_steps) % drive.steps_per_period
    return 2.0 * math.pi * k / drive.steps_per_period


@njit(cache=True, _nrt=False)
def spring_force(phase, z, zdot, drive):
    """Eq. (2): F = K (u - z) + C (u' - z'), u = U cos(w t)."""
    u = drive.amplitude * math.cos(phase)
    udot = -drive.amplitude * drive.omega * math.sin(phase)
    return drive.stiffness * (u - z) + drive.damping * (udot - zdot)


@njit(cache=True)
def start_drive(x, v, w, f, tq, active, pairs, box, spheres, pp, pw, walls, drive):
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
            v[i, 2] = drive.v0
    box[Z_BOX] = drive.z0
    box[V_BOX] = drive.v0
    box[Z_MASS] = drive.z0
    box[V_MASS] = drive.v0
    fp_floor, fp_wall = compute_forces(x, v, w, f, tq, active, pairs, drive.z0, 0.0, 0.0, spheres, pp, pw, walls)
    box[FP_PREV] = fp_floor + fp_wall
    box[F_MASS] = spring_force(0.0, drive.z0, drive.v0, drive) + box[FP_PREV] - drive.mass * drive.gravity
    box[WIN_FLOOR] = 0.0
    box[WIN_WALL] = 0.0


@njit(cache=True, _nrt=False)
def _record(row, step, x, active, box, drive, samples):
    """One row of :data:`pdsim.timeseries.SAMPLE_FIELDS` at the end of ``step``."""
    k = drive.steps_per_sample
    low, high, count = np.inf, -np.inf, 0
    for i in range(x.shape[0]):
        if active[i]:
            low = min(low, x[i, 2])
            high = max(high, x[i, 2])
            count += 1
    phase = _drive_phase(step, drive)
    if drive.coupled:
        zdot = box[V_MASS]
        force = spring_force(phase, box[Z_MASS], zdot, drive)
    else:
        zdot = drive.amplitude * drive.omega * math.cos(phase)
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


@njit(cache=True, _nrt=False)
def _kick_drift(x, v, w, f, tq, active, x_ref, kick, spin, dt, half_skin2, rotate, domain):
    """First half of a velocity-Verlet step of the spheres (``fix nve/sphere``'s initial_integrate).

    Returns whether the neighbour list must be rebuilt: a sphere moved more
    than half the skin since the last build (LIGGGHTS's ``check yes``), or
    left the domain (it is then deleted, as LIGGGHTS deletes atoms outside a
    fixed boundary).
    """
    rebuild = False
    for i in range(x.shape[0]):
        if not active[i]:
            continue
        for k in range(3):
            v[i, k] += kick * f[i, k]
            x[i, k] += dt * v[i, k]
        if rotate:
            for k in range(3):
                w[i, k] += spin * tq[i, k]
        if not (domain.xlo <= x[i, 0] <= domain.xhi and domain.ylo <= x[i, 1] <= domain.yhi
                and domain.zlo <= x[i, 2] <= domain.zhi):
            active[i] = False
            rebuild = True
            continue
        d0 = x[i, 0] - x_ref[i, 0]
        d1 = x[i, 1] - x_ref[i, 1]
        d2 = x[i, 2] - x_ref[i, 2]
        if d0 * d0 + d1 * d1 + d2 * d2 > half_skin2:
            rebuild = True
    return rebuild


@njit(cache=True, _nrt=False)
def _kick(v, w, f, tq, active, kick, spin, rotate):
    """Second half kick of the spheres (``fix nve/sphere``'s final_integrate)."""
    for i in range(v.shape[0]):
        if not active[i]:
            continue
        for k in range(3):
            v[i, k] += kick * f[i, k]
        if rotate:
            for k in range(3):
                w[i, k] += spin * tq[i, k]


@njit(cache=True, nogil=True)
def advance(first_step, n_steps, driving, x, v, w, f, tq, active, x_ref, pairs, box, samples, row,
            spheres, pp, pw, walls, domain, drive):
    """Velocity-Verlet steps first_step+1 .. first_step+n_steps (see the module docstring).

    ``driving`` False: settling in the static box at z0 under the settling
    drag, the mass held. Samples of the drive go to ``samples[row:]``.
    Returns the (possibly rebuilt) pair list and the next free sample row.

    It releases the GIL, so a run can go on beside another in a thread. Only
    this function may allocate (the neighbour list); the per-step work
    is in helpers compiled without numba's reference counting (``_nrt=False``),
    whose atomic increments and decrements of every array argument otherwise
    cost more than the whole step of a 15-sphere column.
    """
    dt = drive.dt
    half = 0.5 * dt
    kick = half / spheres.mass
    spin = half / spheres.inertia
    kick_mass = half / drive.mass  # LIGGGHTS's fix nve: dtf / m, then times f
    rotate = not spheres.strict_1d
    half_skin2 = (0.5 * drive.skin) ** 2
    cutoff = 2.0 * spheres.radius + drive.skin
    coupled = driving and drive.coupled
    drag = 0.0 if driving else drive.settle_drag
    for step in range(first_step + 1, first_step + n_steps + 1):
        rebuild = _kick_drift(x, v, w, f, tq, active, x_ref, kick, spin, dt, half_skin2, rotate, domain)
        phase = _drive_phase(step, drive) if driving else 0.0
        if coupled:
            box[V_MASS] += kick_mass * box[F_MASS]
            box[Z_MASS] += dt * box[V_MASS]
            box[V_BOX] = box[V_MASS]
            box[Z_BOX] = box[Z_MASS]
        elif driving:
            box[V_BOX] = drive.amplitude * drive.omega * math.cos(phase)
            box[Z_BOX] += dt * box[V_BOX]
        if rebuild:
            pairs = build_pairs(x, active, cutoff)
            x_ref[:, :] = x
            box[REBUILDS] += 1.0
        fp_floor, fp_wall = compute_forces(x, v, w, f, tq, active, pairs, box[Z_BOX], box[V_BOX], drag,
                                           spheres, pp, pw, walls)
        if coupled:
            box[F_MASS] = (spring_force(phase, box[Z_MASS], box[V_MASS], drive) + box[FP_PREV]
                           - drive.mass * drive.gravity)
            box[FP_PREV] = fp_floor + fp_wall
        _kick(v, w, f, tq, active, kick, spin, rotate)
        if coupled:
            box[V_MASS] += kick_mass * box[F_MASS]
        if driving:
            box[WIN_FLOOR] += fp_floor
            box[WIN_WALL] += fp_wall
            if (step - drive.settle_steps) % drive.steps_per_sample == 0:
                _record(row, step, x, active, box, drive, samples)
                row += 1
    return pairs, row
