"""The native engine behind the same contract as :func:`pdsim.liggghts.run_engine`.

``run_engine(config, run_dir, progress) -> (TimeSeries, wall_s)`` writes the
same run-directory files as a LIGGGHTS run (:mod:`pdsim.rundir`): the raw
``samples.txt`` in the deck's ``fix print`` layout (readable by
:func:`pdsim.liggghts.read_samples`), and a ``stdout.txt`` with the
``PDSIM_DRIVE_START`` line, thermo-style progress lines, one ``Loop time`` line
per phase as LIGGGHTS prints them, and the completion sentinel. Compilation
is timed apart (:func:`compile_seconds`) and is not part of ``wall_s``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numba
import numpy as np

from .. import __version__, deck
from ..config import RunConfig
from ..errors import RunFailed
from ..rundir import RunDir, atomic_write_text
from ..timeseries import SAMPLE_FIELDS, TimeSeries, from_samples
from . import kernels, params

PROGRESS_LINES = deck.PROGRESS_LINES
MIN_CHUNK_STEPS = 20_000
"""Fewest steps per call into the kernel: each call unpacks its arguments (tens of microseconds),
which would be a tenth of the cost of a short run of a 15-sphere column in 200 chunks."""

_compile_s: float | None = None


@dataclass
class State:
    """Arrays the kernels update in place (sphere i is row i), and the neighbour-list workspaces."""

    x: np.ndarray
    v: np.ndarray
    w: np.ndarray
    f: np.ndarray
    tq: np.ndarray
    active: np.ndarray
    x_ref: np.ndarray
    pairs: np.ndarray
    head: np.ndarray
    after: np.ndarray
    cell_of: np.ndarray
    box: np.ndarray

    @classmethod
    def at_rest(cls, problem: params.Problem) -> "State":
        """Spheres at rest on their lattice, the box static at z0, pair list and initial forces computed."""
        x = np.ascontiguousarray(problem.positions, dtype=float)
        n = len(x)
        zeros = lambda: np.zeros((n, 3))  # noqa: E731
        drive = problem.drive
        state = cls(
            x=x.copy(), v=zeros(), w=zeros(), f=zeros(), tq=zeros(), active=np.ones(n, dtype=np.bool_),
            x_ref=x.copy(), pairs=np.zeros((kernels.pair_capacity(n), 2), dtype=np.int64),
            head=np.zeros(kernels.CELL_SLOTS, dtype=np.int64), after=np.zeros(n, dtype=np.int64),
            cell_of=np.zeros(n, dtype=np.int64), box=np.zeros(kernels.BOX_STATE_SIZE),
        )
        count = kernels.build_pairs(state.x, state.active, 2 * problem.spheres.radius + drive.skin, state.pairs,
                                    state.head, state.after, state.cell_of)
        if count < 0:
            raise RunFailed(f"the initial lattice of {n} spheres overflows the pair list")
        state.box[kernels.N_PAIRS] = count
        state.box[kernels.Z_BOX] = drive.z0
        state.box[kernels.Z_MASS] = drive.z0
        kernels.compute_forces(state.x, state.v, state.w, state.f, state.tq, state.active, state.pairs, count,
                               drive.z0, 0.0, 0.0, problem.spheres, problem.pair, problem.wall, problem.walls)
        return state

    def advance(self, problem, first_step, n_steps, driving, samples, row) -> int:
        """Run the kernel; returns the next sample row (-1: the pair list overflowed)."""
        return kernels.advance(
            first_step, n_steps, driving, self.x, self.v, self.w, self.f, self.tq, self.active, self.x_ref,
            self.pairs, self.head, self.after, self.cell_of, self.box, samples, row, *problem.arguments,
        )

    def start_drive(self, problem) -> None:
        kernels.start_drive(self.x, self.v, self.w, self.f, self.tq, self.active, self.pairs, self.box,
                            *problem.arguments[:4], problem.drive)

    def kinetic_energy_J(self, mass_kg: float) -> float:
        """Translational kinetic energy of the spheres (what LIGGGHTS's ``compute ke`` reports)."""
        v = self.v[self.active]
        return float(0.5 * mass_kg * (v * v).sum())

    def finite(self) -> bool:
        return bool(np.isfinite(self.x[self.active]).all() and np.isfinite(self.box).all())


def compile_seconds() -> float:
    """Time to compile the kernels (or load them from numba's on-disk cache), once per process."""
    global _compile_s
    if _compile_s is None:
        start = time.monotonic()
        tiny = RunConfig("q1d", 160.0, accel_g=2.0, particles=2, periods=1, blocks=1, samples_per_period=8,
                         settle_s=0.0)
        problem = params.build(tiny)
        state = State.at_rest(problem)
        samples = np.zeros((2, len(SAMPLE_FIELDS)))
        state.advance(problem, 0, 2, False, samples, 0)
        state.start_drive(problem)
        state.advance(problem, 2, 2, True, samples, 0)
        _compile_s = time.monotonic() - start
    return _compile_s


def _thermo(step: int, seconds: float) -> str:
    """A line in LIGGGHTS's ``thermo_style custom step cpu`` layout (pdsim.liggghts parses it for progress)."""
    return f"{step:8d} {seconds:14.8g} \n"


def _loop_line(seconds: float, steps: int, atoms: int) -> str:
    return f"Loop time of {seconds:.6g} on 1 procs for {steps} steps with {atoms} atoms\n"


def samples_text(samples: np.ndarray) -> str:
    """``fix print`` layout: a '#' title naming the fields, one whitespace-separated row per sample.

    Values are written with ``repr`` (shortest exact text), so the file holds
    the very doubles the time series is built from. (Formatting is most of the
    cost of writing; Python floats from ``tolist`` format twice as fast as
    numpy scalars.)
    """
    lines = ["# " + " ".join(SAMPLE_FIELDS)]
    step, count = SAMPLE_FIELDS.index("step"), SAMPLE_FIELDS.index("n_grains")
    for row in samples.tolist():
        row[step] = int(row[step])
        row[count] = int(row[count])
        lines.append(" ".join(map(repr, row)))
    return "\n".join(lines) + "\n"


def _phase(state, problem, screen, first_step, n_steps, driving, samples, progress, total, clock, chunk, run_dir):
    """Run one phase in chunks, with progress lines.

    Returns the next sample row, the phase's wall seconds and the CPU seconds
    of this thread in the kernel (what other load on the machine does not inflate).
    """
    start = time.monotonic()
    cpu = 0.0
    screen.write("    Step            CPU \n")
    screen.write(_thermo(first_step, 0.0))
    row, done = 0, 0
    while done < n_steps:
        n = min(chunk, n_steps - done)
        tick = time.thread_time()
        row = state.advance(problem, first_step + done, n, driving, samples, row)
        cpu += time.thread_time() - tick
        done += n
        step = first_step + done
        if row < 0:
            screen.flush()
            raise RunFailed(
                f"more neighbour pairs than the list holds ({len(state.pairs)}) by step {step}: "
                "spheres must be interpenetrating", run_dir.path, run_dir.tail(),
            )
        if not state.finite():
            screen.flush()
            raise RunFailed(
                f"the native integration became unstable (non-finite state) by step {step}; "
                "the time step is too large for these contact parameters",
                run_dir.path, run_dir.tail(),
            )
        screen.write(_thermo(step, time.monotonic() - start))
        screen.flush()
        if progress is not None:
            progress(step, total, time.monotonic() - clock)
    seconds = time.monotonic() - start
    screen.write(_loop_line(seconds, n_steps, int(state.active.sum())))
    return row, seconds, cpu


def run_engine(config: RunConfig, run_dir: RunDir, progress=None) -> tuple[TimeSeries, float]:
    """The engine contract: settle, drive, write samples.txt and stdout.txt, build the series."""
    run_dir.prepare({})
    compile_s = compile_seconds()
    problem = params.build(config)
    drive = problem.drive
    n_samples = config.drive_steps // config.steps_per_sample
    samples = np.full((n_samples, len(SAMPLE_FIELDS)), np.nan)
    total = config.total_steps
    chunk = max(config.steps_per_sample, total // PROGRESS_LINES, MIN_CHUNK_STEPS)
    clock = time.monotonic()
    with open(run_dir.stdout, "w") as screen:
        screen.write(
            f"pdsim {__version__} native engine (numba {numba.__version__}): confinement {config.confinement}, "
            f"drive {config.drive}, {config.n_particles} spheres, dt {config.dt_s!r} s\n"
        )
        screen.write(f"PDSIM_NATIVE_COMPILE_S {compile_s:.6g}\n")
        state = State.at_rest(problem)
        _, settle_s, _ = _phase(state, problem, screen, 0, config.settle_steps, False, samples, progress, total,
                                clock, chunk, run_dir)
        settle_ke = state.kinetic_energy_J(problem.spheres.mass)
        screen.write(f"PDSIM_SETTLED {settle_ke!r}\n")
        state.start_drive(problem)
        screen.write(f"PDSIM_DRIVE_START {config.settle_steps} {drive.z0!r} {drive.v0!r}\n")
        rows, drive_s, drive_cpu_s = _phase(state, problem, screen, config.settle_steps, config.drive_steps, True,
                                            samples, progress, total, clock, chunk, run_dir)
        if rows != n_samples:
            raise RunFailed(f"the native kernel wrote {rows} samples, expected {n_samples}", run_dir.path)
        atomic_write_text(run_dir.samples, samples_text(samples))
        screen.write(f"Neighbor list builds = {int(state.box[kernels.REBUILDS])}\n")
        screen.write(f"PDSIM_NATIVE_TIMING compile_s {compile_s:.6g} settle_s {settle_s:.6g} drive_s {drive_s:.6g} "
                     f"drive_cpu_s {drive_cpu_s:.6g}\n")
        screen.write(deck.SENTINEL + "\n")
    wall = time.monotonic() - clock
    columns = dict(zip(SAMPLE_FIELDS, samples.T.copy()))
    meta = {"settle_ke_J": settle_ke, "compile_s": compile_s, "loop_s": [settle_s, drive_s],
            "drive_cpu_s": drive_cpu_s}
    return from_samples(config, columns, z0=drive.z0, zdot0=drive.v0, engine="native", extra_meta=meta), wall
