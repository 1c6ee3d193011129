"""Where the native engine's 3d step goes: each part of the step timed alone on a driven bed.

The bed is settled and driven for a while (coupled drive, 160 Hz, the given A_gamma/g), then each
part of the step is repeated on that state in compiled loops: the pair forces, the wall and gravity
loop, the neighbour-list build, the two half kicks, and the whole step. It also counts the listed
pairs, the pairs actually in contact and the neighbour-list builds per 1000 steps.

    .venv/bin/python benchmarks/profile_native.py [--confinement 3d] [--accel 3.4] [--repeats 5]

writes benchmarks/results/profile_native_<confinement>.json and prints the breakdown.
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time
from pathlib import Path

import numpy as np
from numba import njit

from pdsim import model
from pdsim.model.config import RunConfig
from pdsim.engines.native import kernels, params
from pdsim.engines.native.engine import State
from pdsim.rundir.layout import write_json
from pdsim.rundir.timeseries import SAMPLE_FIELDS

RESULTS = Path(__file__).parent / "results"


@njit(cache=False)
def _loop_forces(n, x, v, w, f, tq, active, pairs, n_pairs, z_box, spheres, kinds, pp, pw, walls, mesh):
    s = 0.0
    for _ in range(n):
        a, b = kernels.compute_forces(x, v, w, f, tq, active, pairs, n_pairs, z_box, 0.0, 0.0, spheres, kinds, pp,
                                      pw, walls, mesh)
        s += a + b
    return s


@njit(cache=False)
def _loop_pairs(n, x, v, w, f, tq, active, pairs, n_pairs, kinds, pp):
    for _ in range(n):
        kernels._pair_forces(x, v, w, f, tq, active, pairs, n_pairs, kinds, pp)


@njit(cache=False)
def _loop_build(n, x, active, cutoff, pairs, head, after, cell_of):
    c = 0
    for _ in range(n):
        c = kernels.build_pairs(x, active, cutoff, pairs, head, after, cell_of)
    return c


@njit(cache=False)
def _loop_kicks(n, x, v, w, f, tq, active, x_ref, kick, spin, dt, half_skin2, domain):
    r = False
    for _ in range(n):
        r |= kernels._kick_drift(x, v, w, f, tq, active, x_ref, kick, spin, True, 0.0, half_skin2, False, domain)
        kernels._kick(v, w, f, tq, active, kick, spin, True, False)
    return r


def _contacts(state, radius):
    n = int(state.box[kernels.N_PAIRS])
    p = state.pairs[:n]
    d = np.linalg.norm(state.x[p[:, 0]] - state.x[p[:, 1]], axis=1)
    return int((d < 2 * radius).sum())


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
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--drive-periods", type=int, default=5, help="periods driven before profiling")
    args = ap.parse_args(argv)
    config = RunConfig(confinement=args.confinement, frequency_hz=160.0, accel_g=args.accel, periods=10)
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
    for label, s in states.items():
        n_pairs = int(s.box[kernels.N_PAIRS])
        counts[label] = {"listed_pairs": n_pairs, "pairs_in_contact": _contacts(s, sp.radius)}
        n = 2000
        parts[f"{label}: compute_forces"] = _median_us(
            lambda k: _loop_forces(k, s.x, s.v, s.w, s.f, s.tq, s.active, s.pairs, n_pairs, s.box[kernels.Z_BOX],
                                   sp, kinds, pp, pw, walls, mesh), n, args.repeats)
        parts[f"{label}: pair forces alone"] = _median_us(
            lambda k: _loop_pairs(k, s.x, s.v, s.w, s.f, s.tq, s.active, s.pairs, n_pairs, kinds, pp),
            n, args.repeats)
    s = state
    parts["neighbour-list build"] = _median_us(
        lambda k: _loop_build(k, s.x.copy(), s.active, 2 * sp.radius + drive.skin, s.pairs.copy(),
                              s.head, s.after, s.cell_of), 200, args.repeats)
    parts["two half kicks + drift check"] = _median_us(
        lambda k: _loop_kicks(k, s.x, s.v.copy(), s.w.copy(), s.f, s.tq, s.active, s.x_ref, np.zeros(len(s.x)),
                              np.zeros(len(s.x)), 0.0,
                              (0.5 * drive.skin) ** 2, domain), n, args.repeats)
    out = {
        "date_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
        "confinement": args.confinement, "accel_g": args.accel, "spheres": len(s.x),
        "pairs": counts, "skin_m": drive.skin, "rebuilds_per_1000_steps": rebuilds_per_1000,
        "us_per_step": parts,
    }
    build_us = parts["neighbour-list build"]
    out["build_us_per_step_amortised"] = build_us * rebuilds_per_1000 / 1000
    RESULTS.mkdir(exist_ok=True)
    write_json(RESULTS / f"profile_native_{args.confinement}.json", out)
    print(f"{args.confinement}, {args.accel} g: {len(s.x)} spheres, {rebuilds_per_1000:.2f} builds per 1000 steps")
    for label, c in counts.items():
        print(f"  {label}: {c['listed_pairs']} listed pairs, {c['pairs_in_contact']} in contact")
    for name, us in parts.items():
        print(f"  {name:<45} {us:8.3f} µs")
    print(f"  {'build, amortised per step':<45} {out['build_us_per_step_amortised']:8.3f} µs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
