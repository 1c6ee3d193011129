"""Where the native engine's step goes: each part of the step timed alone on a driven bed.

The bed is settled and driven for a while (coupled drive; the paper's 3d box at 160 Hz and the given
A_gamma/g, or one of the named beds of benchmarks/_cases.py), then each part of the step is repeated
on that state in compiled loops: all the forces, the pair forces alone (the rest is walls, gravity and
the mesh), the neighbour-list build, the two half kicks, the energy audit's sum, and the whole step. It
also counts the listed pairs, the pairs in contact, the neighbour-list builds per 1000 steps and, in a
mesh, the triangles in the spheres' reaches.

    .venv/bin/python benchmarks/profile_native.py [--confinement 3d] [--accel 3.4] [--repeats 5]
    .venv/bin/python benchmarks/profile_native.py --case "cylinder mesh"

writes benchmarks/results/profile_native_<confinement or case>.json and prints the breakdown.
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _cases  # noqa: E402
from pdsim import model  # noqa: E402
from pdsim.model.config import RunConfig  # noqa: E402
from pdsim.engines.native import kernels, params  # noqa: E402
from pdsim.engines.native.engine import State  # noqa: E402
from pdsim.rundir.layout import write_json  # noqa: E402
from pdsim.rundir.timeseries import SAMPLE_FIELDS  # noqa: E402

RESULTS = Path(__file__).parent / "results"
COMPILED_AS_THE_KERNELS = dict(cache=False, error_model="numpy", _nrt=False)
"""The loops below inline the kernels' helpers: compiled otherwise (Python's error model, reference
counting) they time other code, up to 15 times slower."""


@njit(**COMPILED_AS_THE_KERNELS)
def _loop_forces(n, x, v, w, f, tq, fd, active, pairs, n_pairs, z_box, spheres, kinds, pp, pw, walls, mesh):
    s = 0.0
    for _ in range(n):
        a, b, c = kernels.compute_forces(x, v, w, f, tq, fd, active, pairs, n_pairs, z_box, 0.0, 0.0, spheres, kinds,
                                         pp, pw, walls, mesh)
        s += a + b + c
    return s


@njit(**COMPILED_AS_THE_KERNELS)
def _loop_pairs(n, x, v, w, f, tq, fd, active, pairs, n_pairs, kinds, pp):
    for _ in range(n):
        kernels._pair_forces(x, v, w, f, tq, fd, active, pairs, n_pairs, kinds, pp)


@njit(**COMPILED_AS_THE_KERNELS)
def _loop_build(n, x, active, cutoff, pairs, head, after, cell_of, kinds, skin):
    c = 0
    for _ in range(n):
        c = kernels.build_pairs(x, active, cutoff, pairs, head, after, cell_of, kinds, skin)
    return c


@njit(**COMPILED_AS_THE_KERNELS)
def _loop_kicks(n, x, v, w, f, tq, active, x_ref, kick, spin, uniform, half_skin2, domain):
    r = False
    for _ in range(n):
        r |= kernels._kick_drift(x, v, w, f, tq, active, x_ref, kick, spin, uniform, 0.0, half_skin2, False, domain)
        kernels._kick(v, w, f, tq, active, kick, spin, uniform, False)
    return r


@njit(**COMPILED_AS_THE_KERNELS)
def _loop_audit(n, v, w, f, tq, fd, active, kick, spin):
    s = 0.0
    for _ in range(n):
        s += kernels._dissipation(v, w, f, tq, fd, active, kick, spin, False, 0.0, 0.0)
    return s


def _contacts(state, radius):
    """Listed pairs in contact; ``radius`` one for all or each sphere's."""
    n = int(state.box[kernels.N_PAIRS])
    p = state.pairs[:n]
    d = np.linalg.norm(state.x[p[:, 0]] - state.x[p[:, 1]], axis=1)
    r = np.broadcast_to(np.asarray(radius, dtype=float), (len(state.x),))
    return int((d < r[p[:, 0]] + r[p[:, 1]]).sum())


def _reach(mesh) -> dict:
    """How many triangles the spheres' reaches of a mesh hold now."""
    if not len(mesh.triangles):
        return {}
    count = mesh.reach_count
    held = count[count > 0]
    return {"triangles": len(mesh.triangles), "spheres_with_triangles_in_reach": int(len(held)),
            "mean_triangles_in_a_nonempty_reach": float(held.mean()) if len(held) else 0.0,
            "spheres_scanning_their_cell": int((count < 0).sum()), "margin_m": mesh.margin}


def _median_us(fn, n, repeats):
    fn(10)
    times = []
    for _ in range(repeats):
        t = time.thread_time()
        fn(n)
        times.append((time.thread_time() - t) / n * 1e6)
    return statistics.median(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--confinement", default="3d")
    ap.add_argument("--accel", type=float, default=3.4)
    ap.add_argument("--case", choices=sorted(_cases.CASES), help="a named bed instead (its own drive)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--drive-periods", type=int, default=5, help="periods driven before profiling")
    args = ap.parse_args(argv)
    if args.case:
        config = RunConfig(**{**_cases.CASES[args.case], "periods": 10})
    else:
        config = RunConfig(confinement=args.confinement, frequency_hz=160.0, accel_g=args.accel, periods=10)
    load = os.getloadavg()[0]
    setup = model.setup(config)
    problem = params.build(setup)
    grid = setup.time
    state = State.at_rest(problem)
    samples = np.zeros((grid.drive_samples, len(SAMPLE_FIELDS)))
    state.advance(problem, 0, grid.settle_steps, False, samples, 0)
    settled = copy.deepcopy(state)
    state.start_drive(problem)
    steps = grid.steps_per_period * args.drive_periods
    before = state.box[kernels.REBUILDS]
    t = time.thread_time()
    state.advance(problem, grid.settle_steps, steps, True, samples, 0)
    whole_us = (time.thread_time() - t) / steps * 1e6
    rebuilds_per_1000 = (state.box[kernels.REBUILDS] - before) / steps * 1000
    sp, kinds, pp, pw, walls, mesh, domain, drive = problem.arguments
    states = {"in flight (after the drive)": state, "resting (settled, before the drive)": settled}
    parts = {"whole step (drive, in advance)": whole_us}
    counts = {}
    n = 2000
    for label, s in states.items():
        n_pairs = int(s.box[kernels.N_PAIRS])
        counts[label] = {"listed_pairs": n_pairs, "pairs_in_contact": _contacts(s, kinds.radius)}
        parts[f"{label}: compute_forces"] = _median_us(
            lambda k: _loop_forces(k, s.x, s.v, s.w, s.f, s.tq, s.fd, s.active, s.pairs, n_pairs,
                                   s.box[kernels.Z_BOX], sp, kinds, pp, pw, walls, mesh), n, args.repeats)
        counts[label]["reach"] = _reach(mesh)  # as the forces left it, at this state
        parts[f"{label}: pair forces alone"] = _median_us(
            lambda k: _loop_pairs(k, s.x, s.v, s.w, s.f, s.tq, s.fd, s.active, s.pairs, n_pairs, kinds, pp),
            n, args.repeats)
    s = state
    parts["neighbour-list build"] = _median_us(
        lambda k: _loop_build(k, s.x.copy(), s.active, 2 * sp.radius + drive.skin, s.pairs.copy(),
                              s.head, s.after, s.cell_of, kinds, drive.skin), 200, args.repeats)
    # zero kicks leave the state as it is; one class takes the vectorised loops, several the per-sphere ones
    parts["two half kicks + drift check"] = _median_us(
        lambda k: _loop_kicks(k, s.x, s.v.copy(), s.w.copy(), s.f, s.tq, s.active, s.x_ref, np.zeros(len(s.x)),
                              np.zeros(len(s.x)), isinstance(kinds, kernels.OneKind), (0.5 * drive.skin) ** 2, domain),
        n, args.repeats)
    parts["the contacts' dissipation (energy audit)"] = _median_us(
        lambda k: _loop_audit(k, s.v, s.w, s.f, s.tq, s.fd, s.active, kinds.kick, kinds.spin), n, args.repeats)
    name = args.case.replace(" ", "_") if args.case else args.confinement
    out = {
        "date_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()), "load_before": load,
        "confinement": config.confinement, "case": args.case, "accel_g": config.accel_g, "spheres": len(s.x),
        "pairs": counts, "skin_m": drive.skin, "rebuilds_per_1000_steps": rebuilds_per_1000,
        "us_per_step": parts,
    }
    build_us = parts["neighbour-list build"]
    out["build_us_per_step_amortised"] = build_us * rebuilds_per_1000 / 1000
    RESULTS.mkdir(exist_ok=True)
    write_json(RESULTS / f"profile_native_{name}.json", out)
    print(f"{name}, {config.accel_g} g: {len(s.x)} spheres, {rebuilds_per_1000:.2f} builds per 1000 steps")
    for label, c in counts.items():
        print(f"  {label}: {c['listed_pairs']} listed pairs, {c['pairs_in_contact']} in contact"
              + (f"; reach {c['reach']}" if c["reach"] else ""))
    for part, us in parts.items():
        print(f"  {part:<45} {us:8.3f} µs")
    print(f"  {'build, amortised per step':<45} {out['build_us_per_step_amortised']:8.3f} µs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
