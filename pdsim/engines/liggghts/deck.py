"""Render a :class:`~pdsim.model.build.Setup` into the text of a LIGGGHTS input deck and its meshes.

``render(setup)`` returns ``{file name: text}`` and writes nothing; the run
directory code writes it. Jinja runs with ``StrictUndefined``, so a misspelt
name is an error here instead of a stray ``$name`` that LIGGGHTS would read as
one of its own variables. The templates ship inside the package
(``pdsim.templates``, kept at the top-level ``templates/`` of the source tree).
"""

from __future__ import annotations

import math
from functools import lru_cache

import jinja2
import numpy as np

from pdsim.version import __version__
from pdsim.rundir import layout
from pdsim.model import build, geometry, settling
from pdsim.model.build import PROXY_GAP_DIAMETERS, Setup, lid_placing_steps

DECK_NAME = "in.pdsim"
SENTINEL = "PDSIM_COMPLETE"
"""Printed by the deck's last line: a run is complete when LIGGGHTS exits 0 *and* printed this."""

PROGRESS_LINES = 200
"""Thermo lines per run, read back for the progress display."""


NEIGH_ONE = 100
"""Most neighbours of one sphere LIGGGHTS may list: spheres within d + skin and mesh triangles,
at most about 12 + 10 here; LIGGGHTS stops with an error, never silently, if it overflows."""
def neigh_one(setup: Setup, facets: list) -> int:
    """:data:`NEIGH_ONE`, or more where a sphere can have more mesh triangles within its reach: a
    cylinder's narrow strips (a 384-sided cylinder of 12 mm radius has strips 0.2 mm wide, so some 35 of
    them, cut into rows, lie within a diameter and a skin of a sphere). The neighbour page is ten times
    it, the least LIGGGHTS accepts (it adds pages as needed)."""
    box = setup.box
    reach = setup.spheres.diameter_m + 2.0 * setup.skin_m
    if box.cavity is not None:
        return max(NEIGH_ONE, 12 + _triangles_within(box.cavity.triangles, reach) + 20)
    if box.cylinder_radius_m is None or not facets:
        return NEIGH_ONE
    (_, (p0, p1, p2)) = facets[0]
    width = math.dist(p0[:2], p1[:2])
    row = abs(p2[2] - p1[2])
    rows = len(facets) // (2 * box.cylinder_facets)
    triangles = 2 * (math.ceil(reach / width) + 2) * min(rows, math.ceil(reach / row) + 1)
    return max(NEIGH_ONE, 12 + triangles + 20)


def _triangles_within(triangles: np.ndarray, reach_m: float) -> int:
    """An upper bound on the triangles of a mesh within ``reach_m`` of one point: those whose centroids lie
    within twice the reach and the largest triangle's size of a triangle's centroid."""
    from scipy.spatial import cKDTree

    centroids = triangles.mean(axis=1)
    size = float(np.linalg.norm(triangles - centroids[:, None, :], axis=2).max())
    near = cKDTree(centroids).query_ball_point(centroids, 2.0 * (reach_m + size), return_length=True)
    return int(np.max(near))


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


def _signed(text: str) -> str:
    """A number's text as a term of a sum: with its sign, + when positive."""
    return text if text.startswith("-") else "+" + text


@lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    from pdsim import templates

    env = templates.environment()
    env.filters["num"] = _num
    env.filters["fastnum"] = _fast_num
    env.filters["signed"] = _signed
    return env


def _matrix(pp: float, pw: float) -> str:
    """2x2 per-type-pair table: 1-1 particle pair, 1-2 particle-wall (2-2 is never used)."""
    m = np.full((2, 2), pp)
    m[0, 1] = m[1, 0] = pw
    return " ".join(_num(v) for v in m.ravel())


def _class_matrix(pairs: list[list[float]], walls: list[float]) -> str:
    """(K+1)x(K+1) per-type-pair table of K classes of spheres: class pairs, then each class on the walls
    (type K+1; wall-wall is never used, and holds the first class's wall value)."""
    k = len(walls)
    m = np.empty((k + 1, k + 1))
    m[:k, :k] = pairs
    m[:k, k] = m[k, :k] = walls
    m[k, k] = walls[0]
    return " ".join(_num(v) for v in m.ravel())


CONTACT_MODEL = "hertz/stiffness tangential no_history"
"""The pair and wall model of Eqs. (6)-(7) (``pair_style gran model ...``, ``fix wall/gran model ...``), one
text for every deck pdsim renders."""


def contact_tables(pair, wall) -> dict[str, str]:
    """The ``fix property/global`` tables of one class of spheres (type 1) and the walls (type 2), from the
    :class:`~pdsim.model.contact.PairCoefficients` of a sphere pair and of a sphere on a wall."""
    pp, pw = pair.liggghts_table(), wall.liggghts_table()
    return {name: _matrix(pp[name], pw[name]) for name in pp}


def _tables(setup: Setup) -> dict[str, str]:
    """The ``fix property/global`` tables: of one class of spheres (:func:`contact_tables`), or of several."""
    if setup.spheres.single:
        return contact_tables(setup.pair, setup.wall)
    pairs = [[p.liggghts_table() for p in row] for row in setup.pair_table]
    walls = [w.liggghts_table() for w in setup.wall_table]
    return {name: _class_matrix([[p[name] for p in row] for row in pairs], [w[name] for w in walls])
            for name in walls[0]}


SLIVER_DEG = 0.27
"""A wall triangle with a smaller angle gets :data:`MESH_CURVATURE_DEG`: LIGGGHTS stops on an angle below its
default curvature, 0.256235 degrees (and warns below 0.5); a deck it accepts stays as it was."""
MESH_CURVATURE_DEG = 1e-5
"""``curvature`` of the walls' mesh for such slivers, as LIGGGHTS suggests: faces meeting at less than this
angle are one surface (no edge contact). The walls' faces meet at 0 (a quad's diagonal) or 90 degrees,
so this is the same surface test as the default; decks that do not need it leave it out."""


def _types(setup: Setup) -> list[int]:
    """Each sphere's atom type: its class's, counted from 1."""
    if setup.spheres.single:
        return [1] * setup.spheres.count
    return [int(k) + 1 for k in setup.spheres.kinds]


def _curvature(facets: list | None) -> float | None:
    """A mesh's ``curvature`` (:data:`MESH_CURVATURE_DEG`) if it has slivers, else None (the default)."""
    if not facets or geometry.smallest_facet_angle_deg(facets) >= SLIVER_DEG:
        return None
    return MESH_CURVATURE_DEG


AXIS_NAMES = "xyz"

MODE_TRAVEL_AMPLITUDES = 3.0
"""A mode's atom must have room in the domain for this many times its rigidly loaded amplitude about its centre
(the domain leaves the box three times its excursion, :func:`pdsim.model.build.setup`)."""


def along(axis: int, value: str, other: str = "0") -> str:
    """Three LIGGGHTS vector fields: ``value`` on ``axis`` (0, 1, 2), ``other`` on the two others."""
    fields = [other] * 3
    fields[axis] = value
    return " ".join(fields)


def _proxy_position(setup: Setup) -> tuple[float, float, float]:
    """Where the primary's atom starts: its coordinate along the drive axis is the primary's position z0, the
    others keep it clear of the box (beyond its x wall; driven along x, beyond its y wall) inside the domain."""
    box, d, z0 = setup.box, setup.spheres.diameter_m, setup.drive.z0_m
    axis = setup.drive.axis
    if axis == 2:
        return (box.width_x_m + PROXY_GAP_DIAMETERS * d, box.width_y_m / 2.0, z0)
    p = [box.width_x_m + PROXY_GAP_DIAMETERS * d, box.width_y_m / 2.0, box.height_m / 2.0]
    if axis == 0:
        p[1] = box.width_y_m + d  # the domain reaches 2 d beyond the y wall
    p[axis] = z0
    return tuple(p)


def modal_atoms(setup: Setup) -> list[dict]:
    """The structure's modes as LIGGGHTS atoms, one each (ids after the spheres'), and their fixes' numbers.

    The engines integrate each mode in the coordinate of the absolute motion p (:class:`pdsim.model.build.ModalDof`),
    p'' = w^2 (Gamma u_b - p) + 2 zeta w (Gamma u_b' - p') + psi F cos(w t) + G + phi F_p, whose driving part is one
    cosine, B cos(w t + beta): B = Gamma U |w_i^2 + 2 i zeta w_i w| (base) or psi F (a force, beta = 0). Mode i is
    an atom of mass 1/lambda^2 whose z is ``ref + lambda p``: ``fix spring tether`` of stiffness w_i^2/lambda^2 at
    ``ref + lambda G/w_i^2``, ``fix viscous`` 2 zeta w_i/lambda^2 and ``fix addforce`` (B cos(w t + beta) +
    phi F_p)/lambda give exactly that equation (each acts on the atom's force, and nve divides by its mass), and
    the box moves with (phi/lambda) z'. lambda is 1 (the mode's own mass-normalised atom of 1 kg) unless its
    travel, :data:`MODE_TRAVEL_AMPLITUDES` times its rigidly loaded amplitude, would leave the domain's height:
    then the power of 2 that fits, so that every scaling is exact in floating point. ``ref`` puts the centre of
    the atom's motion (its static deflection under the structure's and the spheres' weight) at the domain's
    mid-height.
    """
    drive, dom = setup.drive, setup.domain
    d = setup.spheres.diameter_m
    omega = drive.omega_rad_s
    load = float(setup.spheres.masses_kg.sum())
    middle = 0.5 * (dom.zlo + dom.zhi)
    room = 0.5 * (dom.zhi - dom.zlo) - d
    x = setup.box.width_x_m + PROXY_GAP_DIAMETERS * d
    phase0 = math.fmod(2.0 * math.pi / setup.time.steps_per_period * setup.time.settle_steps, 2.0 * math.pi)
    atoms = []
    for k, m in enumerate(drive.modes):
        w2 = m.omega_rad_s**2
        damp = 2.0 * m.damping_ratio * m.omega_rad_s
        static = (m.gravity_load - load * m.shape * drive.gravity_m_s2) / w2
        travel = MODE_TRAVEL_AMPLITUDES * math.hypot(m.q0 - static, m.v0 / omega)
        scale = 1.0
        while travel * scale > room:
            scale *= 0.5
        ref = middle - scale * static
        if drive.force_N:
            amplitude, beta = m.excitation * drive.force_N, 0.0
        else:
            amplitude = m.excitation * drive.amplitude_m * math.hypot(w2, damp * omega)
            beta = math.atan2(damp * omega, w2)
        atoms.append({
            "id": setup.spheres.count + 1 + k,
            "x": x, "y": setup.box.width_y_m / 2.0, "z": ref + scale * m.q0, "v0": scale * m.v0,
            "scale": scale, "ref": ref, "mass": 1.0 / scale**2,
            "frequency_hz": m.omega_rad_s / (2.0 * math.pi), "zeta": m.damping_ratio, "phi": m.shape,
            "stiffness": w2 / scale**2, "tether": ref + scale * m.gravity_load / w2, "viscous": damp / scale**2,
            "drive_N": amplitude / scale, "beta": beta, "phase0": (phase0 - beta) % (2.0 * math.pi),
            "share": m.shape / scale,
        })
    return atoms


def context(setup: Setup) -> dict:
    """Every value the templates use, computed from the model."""
    spheres, drive, time, primary = setup.spheres, setup.drive, setup.time, setup.primary
    box = setup.box
    d = spheres.diameter_m
    z0, v0 = drive.z0_m, drive.v0_m_s
    steps_per_period = time.steps_per_period
    phase_per_step = 2.0 * math.pi / steps_per_period
    omega = drive.omega_rad_s
    phase0 = math.fmod(phase_per_step * time.settle_steps, 2.0 * math.pi)
    K, C = primary.stiffness_N_m, primary.damping_N_s_m
    meshes = geometry.meshes(box, spheres.strict_1d)
    neighbours = neigh_one(setup, meshes.get("walls", []))
    U = drive.amplitude_m
    force = drive.force_N != 0.0
    # base: K U cos(theta) - C U w sin(theta) = B cos(theta + psi); a force: F cos(theta)
    psi = 0.0 if force else math.atan2(C * omega, K)
    axis = drive.axis
    component = axis + 1
    fp_terms = [f"f_{name}[{component}]" for name in meshes]
    proxy = _proxy_position(setup)
    modes = modal_atoms(setup) if drive.modal else []
    share = drive.base_share if drive.modal else 0.0
    return {
        "axis": axis,
        "axis_name": AXIS_NAMES[axis],
        "along": lambda value, other="0": along(axis, value, other),
        "fc": component,
        "fp_sum": "+".join(fp_terms),
        "fp_list": " ".join(fp_terms),
        "force_driven": force,
        "force_N": drive.force_N,
        "modes": modes,
        "mode_ids": " ".join(str(m["id"]) for m in modes),
        # the base's share of the box's velocity over a step: its displacement over the step / dt,
        # U (cos(w t) - cos(w t - w dt)) / dt = -(2 U sin(w dt / 2) / dt) sin(w t - w dt / 2)
        "base_share": share,
        "base_step_m_s": share * 2.0 * U * math.sin(0.5 * phase_per_step) / time.dt_s,
        "base_speed_m_s": share * U * omega,
        "phase0_mid": phase0 + 0.5 * phase_per_step,
        "floor_lab_z_m": build.floor_z_m(setup),
        "version": __version__,
        "confinement": setup.confinement,
        "drive": drive.kind,
        "coupled": drive.coupled,
        "strict_1d": spheres.strict_1d,
        "limit_force": setup.limit_force,
        "contact_model": CONTACT_MODEL,
        "n_particles": spheres.count,
        "atoms": list(zip(setup.positions_m.tolist(), _types(setup))),
        "n_types": 1 if spheres.single else len(spheres.classes),
        "wall_type": (1 if spheres.single else len(spheres.classes)) + 1,
        "kinds": [] if spheres.single else [
            {"type": k + 1, "diameter_m": 2.0 * c.radius_m, "density_kg_m3": c.material.density_kg_m3}
            for k, c in enumerate(spheres.classes)],
        "diameter_m": d,
        "density_kg_m3": spheres.density_kg_m3,
        "tables": _tables(setup),
        "domain": vars(setup.domain),
        "skin_m": setup.skin_m,
        "neigh_one": neighbours,
        "neigh_page": 10 * neighbours,
        "floor_z0_m": z0,
        "v0_m_s": v0,
        "proxy": {
            "id": spheres.count + 1,
            "x": proxy[0],
            "y": proxy[1],
            "z": proxy[2],
            "density": primary.mass_kg / (math.pi / 6.0 * d**3),
        },
        "K": K,
        "C": C,
        "U": U,
        "U_dot": U * omega,
        "A": U,
        "omega": omega,
        "g": primary.gravity_m_s2,
        "weight_N": primary.mass_kg * primary.gravity_m_s2,
        "phase_per_step": phase_per_step,
        "phase0": phase0,
        # K U cos(theta) - C U w sin(theta) = B cos(theta + psi): one cosine in the per-step expression (a force:
        # F cos(theta), psi = 0)
        "base_force_N": drive.force_N if force else U * math.hypot(K, C * omega),
        "base_phase_rad": psi,
        "base_phase0": (phase0 - psi) % (2.0 * math.pi),
        # the spring's rest less the weight's deflection along the axis (none sideways)
        "tether_z_m": -primary.mass_kg * drive.gravity_m_s2 / K if drive.gravity_m_s2 else 0.0,
        "period_s": drive.period_s,
        "dt_s": time.dt_s,
        "settle_steps": time.settle_steps,
        "settle_drag_N_s_m": setup.settle_drag_N_s_m,
        "drive_steps": time.drive_steps,
        "drive_periods": time.drive_periods,
        "steps_per_period": steps_per_period,
        "steps_per_sample": time.steps_per_sample,
        "thermo_every": max(time.steps_per_sample, time.total_steps // PROGRESS_LINES),
        "sentinel": SENTINEL,
        "meshes": meshes,
        "has_walls": "walls" in meshes,
        "lid": ({"gap_m": box.lid_gap_m, "start_m": geometry.lid_start_m(box)} if box.closed else None),
        "walls_curvature": _curvature(meshes.get("walls")),
        "base": "cavity" if "cavity" in meshes else "floor",
        "base_curvature": _curvature(meshes.get("cavity")),
    }


CHUNK_MARKER = "PDSIM_CHUNK_DONE"
"""Printed with the step after each chunk of an adaptive run's drive: pdsim's cue to read and decide."""


SETTLE_MARKER = "PDSIM_SETTLE"
"""Printed with the bed's sums (:func:`settle_line`) at the end of a window of settling."""
SETTLE_BEFORE = "PDSIM_SETTLE_BEFORE"
"""The same at the start of a fixed settling's last window."""


def settle_line(marker: str = SETTLE_MARKER) -> str:
    """The deck's print of the bed's state: step, translational and rotational energy, sum m v_z, sum z, sum m z
    (:class:`pdsim.model.settling.Sums`)."""
    return (f'print           "{marker} ${{settle_step}} ${{settle_ke}} ${{settle_rot}} ${{settle_p}} ${{settle_z}} '
            '${settle_mzsum}"')


AUDIT_MARKER = "PDSIM_AUDIT"
"""Printed with the spheres' energies and the box's work so far (:func:`audit_line`) for the energy audit."""


def audit_line() -> str:
    """The deck's print for the energy audit: step, translational and rotational energy, sum m z, the box's
    work on the spheres since the drive started."""
    return (f'print           "{AUDIT_MARKER} ${{stepnow}} ${{settle_ke}} ${{settle_rot}} ${{settle_mzsum}} '
            '${audit_work}"')


def next_settle_chunk(steps: int) -> str:
    """What pdsim sends an automatic settling for its next window of ``steps``."""
    return f"run {steps} pre no post no\n{settle_line()}\n"


def next_chunk(steps: int, audit: bool = False) -> str:
    """What pdsim sends an adaptive deck for its next chunk of ``steps`` (whole periods); ``audit``: with the
    energy audit's print at its end."""
    return f'run {steps} pre no post no\n' + (audit_line() + "\n" if audit else "") + \
        f'print "{CHUNK_MARKER} ${{stepnow}}"\n'


def auditing(setup: Setup, measure: bool) -> dict | None:
    """The energy audit's part of a run deck: it reads the spheres at the end of the discarded periods, so
    a drive without any has none (a ``run 0`` there would set the run up anew)."""
    first = setup.transient_periods * setup.time.steps_per_period
    if not measure or first <= 0 or first >= setup.time.drive_steps:
        return None
    return {"first": first, "line": audit_line()}


def render(setup: Setup, dump=None, first_chunk_steps: int | None = None, *, measure: bool = False,
           part: str = "all") -> dict[str, str]:
    """The deck and its mesh files, as ``{file name: text}``.

    ``dump``: a :class:`~pdsim.rundir.frames.Schedule` of particle frames; output only, so
    the engine's inputs digest (what a run's key holds) is that of the deck without it.
    ``first_chunk_steps``: an adaptive run's deck, whose drive runs this many steps and then reads
    its next chunks (:func:`next_chunk`) from the standard input; it computes what the fixed deck
    computes, so the digest is that of the fixed deck too.
    ``measure``: print the bed's state over the last window of settling (:mod:`pdsim.model.settling`), which
    only splits the settling's run in two with no set-up between them: output only, so the digest is that of
    the deck without it. ``part``: ``all``; or of an automatic settling (``settle_s = "auto"``, which implies
    ``measure``) ``head``, the deck up to the first window of settling, which then reads the next windows
    from the standard input, and ``tail``, the rest sent there once the bed has settled (rendered from the
    setup with its measured settling, :func:`pdsim.model.build.settled`).
    """
    ctx = context(setup)
    every = settling.check_steps(setup.time.steps_per_sample, setup.time.dt_s)
    measure = (measure or part != "all") and setup.spheres.count > 0 and setup.time.settle_steps > 0
    ctx["measure"] = measure
    ctx["part"] = part
    ctx["settle"] = {"every": every, "line": settle_line(), "before_line": settle_line(SETTLE_BEFORE),
                     "split": setup.time.settle_steps - every if measure and setup.time.settle_steps > every else 0,
                     "extra": lid_placing_steps(setup)}
    ctx["audit"] = auditing(setup, measure)
    ctx["dump"] = None if dump is None else {"first_step": dump.first_step, "every_steps": dump.every_steps,
                                             "file": layout.RAW_DUMP}
    ctx["chunk"] = None if first_chunk_steps is None else {"first_steps": first_chunk_steps,
                                                           "marker": CHUNK_MARKER}
    env = environment()
    files = {DECK_NAME: env.get_template("damper.in.j2").render(ctx)}
    for name, facets in ctx["meshes"].items():
        files[f"{name}.stl"] = env.get_template("mesh.stl.j2").render(name=name, facets=facets)
    return files
