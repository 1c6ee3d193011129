"""The native engine behind the engine interface of :mod:`pdsim.engines.registry`.

:class:`NativeEngine` integrates a :class:`~pdsim.model.build.Setup` with the
compiled kernels and hands the samples over as arrays: the series goes
straight from the kernel's sample buffer into the common
:class:`~pdsim.rundir.timeseries.TimeSeries`. The only file it writes itself is
``native.log``, a few lines for people (phases, timings, neighbour-list
rebuilds). Compilation is timed apart (:func:`compile_seconds`) and is not
part of ``wall_s``.
"""

from __future__ import annotations

import logging
import os
import threading
import time
import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from pdsim.model import build, settling, timestep
from pdsim.version import __version__
from pdsim.model.config import RunConfig
from pdsim.engines.registry import EngineOutput, ProgressFn, code_digest
from pdsim.errors import ConfigError, RunFailed
from pdsim.rundir.layout import RunDir, atomic_write_text
from pdsim.rundir.timeseries import SAMPLE_FIELDS, from_samples
from pdsim.engines.native import identity, kernels, params

log = logging.getLogger(__name__)

PROGRESS_UPDATES = 200
"""Progress reports per run."""
MIN_CHUNK_STEPS = 20_000
"""Fewest steps per call into the kernel: each call unpacks its arguments (tens of microseconds),
which would be a tenth of the cost of a short run of a 15-sphere column in 200 chunks."""
BLOCKED_MIN_SPHERES = 20_000
"""From this many spheres (not in the strict 1D column) a run given more than one thread takes the
blocked path (:func:`pdsim.engines.native.kernels.advance_blocked`): the same numbers on several cores.
The smallest bed measured where two threads pay: 1.14x in flight and 1.23x at rest at 20,000 spheres,
1.3x at 100,000; at 2,000 and 5,000 spheres they cost 15-60 % more than one, the parallel loops'
starts and the cut's bookkeeping outweighing the split work (benchmarks/bench_size.py, 2026-12-17)."""
CODE = ("kernels.py", "engine.py", "params.py", "mesh.py")
"""The modules whose code decides what the native engine computes (their digest ignores comments)."""

_ready_s: dict[tuple[bool, bool], float] = {}
"""Seconds to ready the kernels, once per process for each (blocked path, several classes of spheres)."""


def _size_ratio(problem: params.Problem) -> float:
    """The largest sphere's radius over the smallest's (1 for the paper's grains)."""
    radius = np.atleast_1d(problem.kinds.radius)
    return float(radius.max() / radius.min()) if len(radius) else 1.0


@dataclass
class State:
    """Arrays the kernels update in place (sphere i is row i), and the neighbour-list workspaces."""

    x: np.ndarray
    v: np.ndarray
    w: np.ndarray
    f: np.ndarray
    tq: np.ndarray
    fd: np.ndarray
    """Each sphere's dissipative contact force (the energy audit)."""
    active: np.ndarray
    x_ref: np.ndarray
    pairs: np.ndarray
    head: np.ndarray
    after: np.ndarray
    cell_of: np.ndarray
    box: np.ndarray
    blocked: tuple = ()
    """The blocked path's workspaces (:func:`pdsim.engines.native.kernels.advance_blocked`'s parts, their
    pairs, the pairs across their cuts, their extents, the faces each sphere touches and their forces);
    empty for the serial path."""

    @classmethod
    def at_rest(cls, problem: params.Problem) -> "State":
        """Spheres at rest on their lattice, the box static at z0, pair list and initial forces computed."""
        x = np.ascontiguousarray(problem.positions, dtype=float)
        n = len(x)
        zeros = lambda: np.zeros((n, 3))  # noqa: E731
        drive = problem.drive
        state = cls(
            x=x.copy(), v=zeros(), w=zeros(), f=zeros(), tq=zeros(), fd=zeros(), active=np.ones(n, dtype=np.bool_),
            x_ref=x.copy(), pairs=np.zeros((kernels.pair_capacity(n, _size_ratio(problem)), 2), dtype=np.int64),
            head=np.zeros(kernels.CELL_SLOTS, dtype=np.int64), after=np.zeros(n, dtype=np.int64),
            cell_of=np.zeros(n, dtype=np.int64),
            box=np.zeros(kernels.MODES_AT + kernels.MODE_SLOTS * len(drive.modes)),
        )
        count = kernels.build_pairs(state.x, state.active, 2 * problem.spheres.radius + drive.skin, state.pairs,
                                    state.head, state.after, state.cell_of, problem.kinds, drive.skin)
        if count < 0:
            raise RunFailed(f"the initial lattice of {n} spheres overflows the pair list")
        state.box[kernels.N_PAIRS] = count
        state.box[kernels.Z_BOX] = drive.z0
        state.box[kernels.Z_MASS] = drive.z0
        kernels.compute_forces(state.x, state.v, state.w, state.f, state.tq, state.fd, state.active, state.pairs, count,
                               drive.z0, 0.0, 0.0, problem.spheres, problem.kinds, problem.pair, problem.wall,
                               problem.walls, problem.mesh)
        return state

    def block(self, parts: int) -> None:
        """Give the state the blocked path's workspaces, for ``parts`` parts (one per thread)."""
        n, capacity = len(self.x), len(self.pairs)
        index = lambda size: np.zeros(size, dtype=np.int64)  # noqa: E731
        self.blocked = (index(parts + 1), index(parts + 1), index(capacity), index(parts + 1), index(n),
                        np.zeros((parts, kernels.EXTENT_SIZE)), index(n), np.zeros((n, 6)),
                        np.zeros(parts, dtype=np.bool_))

    def advance(self, problem, first_step, n_steps, driving, samples, row) -> int:
        """Run the kernel; returns the next sample row (-1: the pair list overflowed)."""
        arrays = (self.x, self.v, self.w, self.f, self.tq, self.fd, self.active, self.x_ref, self.pairs, self.head,
                  self.after, self.cell_of, self.box, samples, row)
        if not self.blocked:
            return kernels.advance(first_step, n_steps, driving, *arrays, *problem.arguments)
        with _PARALLEL:
            return kernels.advance_blocked(first_step, n_steps, driving, *arrays, *self.blocked, *problem.arguments)

    def start_drive(self, problem) -> None:
        kernels.start_drive(self.x, self.v, self.w, self.f, self.tq, self.fd, self.active, self.pairs, self.box,
                            *problem.arguments[:6], problem.drive)

    def highest_m(self, axis: int = 2) -> float:
        """The highest sphere centre above the floor (box frame), m; driven sideways (``axis`` 0 or 1) the
        floor stays at z = 0."""
        on = self.x[self.active]
        if not len(on):
            return 0.0
        return float(on[:, 2].max() - self.box[kernels.Z_BOX]) if axis == 2 else float(on[:, 2].max())

    def kinetic_energy_J(self, mass_kg) -> float:
        """Translational kinetic energy of the spheres (what LIGGGHTS's ``compute ke`` reports); ``mass_kg``
        one mass for all, or each sphere's."""
        v = self.v[self.active]
        if np.ndim(mass_kg):
            return float(0.5 * (np.asarray(mass_kg)[self.active] * (v * v).sum(axis=1)).sum())
        return float(0.5 * mass_kg * (v * v).sum())

    def settle_sums(self, problem, time_s: float) -> settling.Sums:
        """The bed now, as :func:`pdsim.model.settling.measure` takes it."""
        on = self.active
        n = len(self.x)
        mass = np.broadcast_to(np.asarray(problem.kinds.mass, dtype=float), (n,))[on]
        inertia = np.broadcast_to(np.asarray(problem.kinds.inertia, dtype=float), (n,))[on]
        v, w, z = self.v[on], self.w[on], self.x[on, 2]
        kinetic = 0.5 * float((mass * (v * v).sum(axis=1)).sum() + (inertia * (w * w).sum(axis=1)).sum())
        return settling.Sums(time_s, kinetic, float((mass * v[:, 2]).sum()), float(z.sum()), float((mass * z).sum()))

    def audit(self, problem) -> tuple[float, float, float, float]:
        """The energy audit's state now: the spheres' kinetic energy (translation and rotation) and their
        potential energy sum m g z (lab frame), and the contacts' dissipation and the box's work since the
        drive started, J (:mod:`pdsim.analysis.energy`)."""
        sums = self.settle_sums(problem, 0.0)
        return (sums.kinetic_J, problem.spheres.gravity * sums.mass_heights, float(self.box[kernels.DISSIPATED]),
                float(self.box[kernels.WORK]))

    def finite(self) -> bool:
        return bool(np.isfinite(self.x[self.active]).all() and np.isfinite(self.box).all())


if not os.environ.get("NUMBA_THREADING_LAYER") and not os.environ.get("NUMBA_THREADING_LAYER_PRIORITY"):
    # before any parallel loop starts: a 20,000-element loop on 2 threads took ~9 us with GNU OpenMP
    # here, ~330 us with Debian's TBB 2021.8, numba's first choice (2026-12-17)
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]

_PARALLEL = threading.Lock()
"""One blocked run at a time in a process: numba's fallback threading layer (workqueue) cannot run two
parallel loops at once, and two runs sharing the cores gain nothing."""


def _thread_count(value) -> int:
    text = str(value).strip()
    if isinstance(value, bool) or not text.isdigit() or int(text) < 1:
        raise ConfigError("threads", f"must be a whole number of at least 1, not {value!r}")
    return int(text)


def takes_blocked_path(threads: int, strict_1d: bool, spheres: int) -> bool:
    """Whether a run on ``threads`` threads takes the blocked path (see :data:`BLOCKED_MIN_SPHERES`)."""
    return threads > 1 and not strict_1d and spheres >= BLOCKED_MIN_SPHERES


def use_threads(threads: int | None) -> int:
    """Sets numba's thread count for this thread's parallel loops; returns it. None: every core numba
    may use (``NUMBA_NUM_THREADS``, by default the machine's cores); more is capped there."""
    most = numba.config.NUMBA_NUM_THREADS
    count = most if threads is None else max(1, min(int(threads), most))
    numba.set_num_threads(count)
    return count


COMPILE_NOTE = "compiling the native kernels (first run only, about 30-40 s on 2 cores, 2026-12-24; later runs load them from numba's cache)"
SEVERAL_NOTE = ("compiling the native kernels for spheres of several sizes or materials (first such run only, "
                "about 35-50 s on 2 cores, 2026-12-24; later runs load them from numba's cache)")


SERIAL_KERNELS = ("advance", "build_pairs", "compute_forces", "start_drive")
BLOCKED_KERNELS = ("advance_blocked", "split_pairs", "_blocked_kick_drift", "_blocked_forces")
KIND_TYPES = {False: "OneKind(", True: "Kinds("}
"""How numba's index names the kernels' variant for one class of spheres (False) and for several (True):
the helpers are specialised on it, so each is a compilation of its own."""


def _load_without_refresh(names=SERIAL_KERNELS) -> None:
    """Let the serial kernels load from numba's cache without first loading numba's typing and lowering
    registries. numba refreshes its contexts before every cache load, which imports and registers all its
    implementations of Python and numpy (0.37 of the 0.41 s a run's kernels took to load, 2026-12-24); a
    cached kernel is finished machine code and needs none of them, and a kernel that must be compiled
    still gets them (numba's compiler refreshes the contexts itself). The same machine code, so the same
    numbers. The blocked path's parallel kernels keep numba's own load."""
    try:
        from numba.core.caching import FunctionCache

        class LoadOnly(FunctionCache):
            def load_overload(self, sig, target_context):
                try:
                    guard = self._guard_against_spurious_io_errors
                    load = self._load_overload
                except AttributeError:  # a numba whose cache is built otherwise: its own load
                    return super().load_overload(sig, target_context)
                with guard():
                    return load(sig, target_context)

        for name in names:
            cache = getattr(kernels, name)._cache
            if type(cache) is FunctionCache:
                cache.__class__ = LoadOnly
    except (ImportError, AttributeError):  # numba's internals moved: its own load, slower but the same
        pass


_load_without_refresh()


def kernels_cached(blocked: bool = False, several: bool = False) -> bool | None:
    """Whether numba's on-disk cache holds the kernels (``blocked``: the blocked path's too; ``several``: the
    variant for spheres of several classes) for this code and this numba (None: cannot tell).

    Reads numba's own index of each entry kernel, which it empties when the source file changed."""
    try:
        names = SERIAL_KERNELS + (BLOCKED_KERNELS if blocked else ())
        if not all(bool(getattr(kernels, name)._cache._cache_file._load_index()) for name in names):
            return False
        entry = ("advance_blocked",) if blocked else ("advance",)
        return all(any(KIND_TYPES[several] in str(key[0])
                       for key in getattr(kernels, name)._cache._cache_file._load_index()) for name in entry)
    except Exception:  # numba's internals moved: say nothing rather than something wrong
        return None


def warm_up(say=None, blocked: bool = False, several: bool = False) -> float:
    """Compile the kernels (or load them) now; ``say`` is told first when they must be compiled, with how
    long that takes. ``blocked``: the blocked path's kernels too (a big bed on several threads);
    ``several``: the variant for spheres of several classes (sizes or materials) too."""
    seconds = 0.0
    for b in (False, True)[:1 + blocked]:
        for k in (False, True)[:1 + several]:
            if (b, k) in _ready_s:
                continue
            if say is not None and kernels_cached(b, k) is False:
                say(SEVERAL_NOTE if k else COMPILE_NOTE)
            seconds += _ready(b, k)
    return seconds


def _tiny(confinement: str, several: bool = False) -> params.Problem:
    grains = {"law": "uniform", "min_radius_m": 0.0025, "max_radius_m": 0.003, "classes": 2} if several else {}
    config = RunConfig(confinement=confinement, frequency_hz=160.0, accel_g=2.0, particles=2, periods=1,
                       samples_per_period=8, settle_s=0.0, **({"grains": grains} if several else {}))
    return params.build(build.setup(config))


def compile_seconds(several: bool = False) -> float:
    """Time to compile the kernels (or load them from numba's on-disk cache), once per process; ``several``:
    those for spheres of several classes."""
    return _ready(False, several)


def blocked_compile_seconds(several: bool = False) -> float:
    """:func:`compile_seconds` for the blocked path's kernels."""
    return _ready(True, several)


def _ready(blocked: bool, several: bool = False) -> float:
    """Steps a two-sphere problem through the serial or the blocked kernels, of one class of spheres or of
    two, once per process; the seconds."""
    key = (blocked, several)
    if key not in _ready_s:
        start = time.monotonic()
        problem = _tiny("3d" if blocked or several else "q1d", several)
        state = State.at_rest(problem)
        if blocked:
            state.block(2)
        samples = np.zeros((2, len(SAMPLE_FIELDS)))
        state.advance(problem, 0, 2, False, samples, 0)
        state.start_drive(problem)
        state.advance(problem, 2, 2, True, samples, 0)
        _ready_s[key] = time.monotonic() - start
        log.info("native %skernels%s ready in %.2f s (compiled or loaded from numba's cache)",
                 "blocked " if blocked else "", " for several classes" if several else "", _ready_s[key])
    return _ready_s[key]


def _phase(state, problem, first_step, n_steps, driving, samples, progress, total, clock, chunk, run_dir, row=0,
           frames=None):
    """Run ``n_steps`` from ``first_step`` in chunks, reporting progress; samples go from ``row`` on.

    ``frames``: a :class:`~pdsim.rundir.frames.Recorder`; calls then also end on its steps, where it gets
    the spheres (frame steps are sample steps, so the trajectory is the same bit for bit).
    Returns the next sample row, the phase's wall seconds and the CPU seconds
    of this thread in the kernel (what other load on the machine does not inflate).
    """
    start = time.monotonic()
    cpu = 0.0
    done = 0
    while done < n_steps:
        n = min(chunk, n_steps - done)
        if frames is not None:
            n = min(n, frames.schedule.next_after(first_step + done) - first_step - done)
        tick = time.thread_time()
        row = state.advance(problem, first_step + done, n, driving, samples, row)
        cpu += time.thread_time() - tick
        done += n
        step = first_step + done
        if row < 0:
            raise RunFailed(
                f"more neighbour pairs than the list holds ({len(state.pairs)}) by step {step}: "
                "spheres must be interpenetrating", run_dir.path, run_dir.tail(),
            )
        if not state.finite():
            raise RunFailed(
                f"the native integration became unstable (non-finite state) by step {step}; "
                "the time step is too large for these contact parameters",
                run_dir.path, run_dir.tail(),
            )
        if frames is not None and frames.schedule.is_frame(step):
            on = state.active
            frames.add(step, np.flatnonzero(on) + 1, state.x[on], state.v[on])
        if progress is not None:
            progress(step, total, time.monotonic() - clock)
    return row, time.monotonic() - start, cpu


class NativeEngine:
    """The numba engine: the same discrete equations as the LIGGGHTS deck, integrated in-process."""

    name = "native"
    stops_early = True

    def __init__(self, threads: int | str | None = None):
        """``threads``: cores a big bed's run may use (see :func:`use_threads`; a campaign profile gives
        it as a string); the numbers do not depend on it."""
        self.threads = None if threads is None else _thread_count(threads)

    def stop_all(self) -> None:
        pass  # a native run in another thread stops at its next chunk, when its progress callback raises

    def warm_up(self, say=None, load: bool = True, configs=()) -> None:
        blocked = any(self.blocked_for(c) for c in configs)
        several = any(not c.grains.default for c in configs)
        if load or not kernels_cached(blocked) or (several and not kernels_cached(blocked, several)):
            warm_up(say, blocked, several)

    def blocked_for(self, config: RunConfig) -> bool:
        """Whether a run of ``config`` takes the blocked path here."""
        threads = numba.config.NUMBA_NUM_THREADS if self.threads is None else self.threads
        return takes_blocked_path(threads, config.strict_1d, config.n_particles)

    def check(self) -> None:
        pass  # numba is a dependency of pdsim: if pdsim imports, the engine runs

    def version(self) -> str:
        digest = identity.canonical(code_digest([Path(__file__).parent / n for n in CODE]))
        return f"pdsim-native {digest}; numba {numba.__version__}"

    def provenance(self) -> dict:
        return {"numba_version": numba.__version__}

    def inputs_digest(self, setup: build.Setup) -> str:
        return params.digest(params.build(setup), setup.time.total_steps)

    def run(self, setup: build.Setup, run_dir: RunDir, progress: ProgressFn | None = None,
            stop=None, frames=None) -> EngineOutput:
        return run(setup, run_dir, progress, stop, frames, self.threads)


def _settle(state, problem, grid, setup, samples, progress, total, clock, chunk, run_dir, note):
    """The settling phase: a fixed ``settle_s`` in one go, or ``auto`` in chunks of
    :data:`pdsim.model.settling.CHECK_S` until measured settled or at its cap (:mod:`pdsim.model.settling`).
    Returns the state, the problem and the time grid with the settling done, the bed's measure at its end
    and the wall seconds it took."""
    auto = setup.settle_auto and grid.settle_steps > 0
    every = settling.check_steps(grid.steps_per_sample, grid.dt_s)
    watch = settling.Watch(every * grid.dt_s)
    note(f"settling until measured settled, at most {grid.settle_steps} steps, measured every {every}" if auto
         else f"settling: {grid.settle_steps} steps")
    done, wall_s = 0, 0.0
    weight = build.bed_weight_N(setup)
    while done < grid.settle_steps:
        # a fixed settling in one piece but its last window, over which the bed's state is measured
        n = min(every, grid.settle_steps - done) if auto else \
            (grid.settle_steps - done - every if grid.settle_steps - done > every else grid.settle_steps - done)
        before = state.settle_sums(problem, done * grid.dt_s)
        _, seconds, _ = _phase(state, problem, done, n, False, samples, progress, total, clock, chunk, run_dir)
        done += n
        wall_s += seconds
        bed = settling.measure(before, state.settle_sums(problem, done * grid.dt_s), weight, problem.spheres.gravity,
                               problem.drive.settle_drag, build.floor_z_m(setup)) if weight > 0 else settling.EMPTY
        if watch.add(bed) and auto:
            break
    bed = watch.last  # None: no settling (settle_s = 0), nothing measured
    extra = build.lid_placing_steps(setup) if auto else 0
    if extra:
        # the lid comes down after the measured window, as the LIGGGHTS deck's tail places it
        _, seconds, _ = _phase(state, problem, done, extra, False, samples, progress, total, clock, chunk, run_dir)
        done += extra
        wall_s += seconds
    if auto:
        grid = timestep.settled_grid(grid, done)
        problem = dataclasses.replace(problem, drive=problem.drive._replace(settle_steps=int(done)))
    return state, problem, grid, bed, wall_s


def run(setup: build.Setup, run_dir: RunDir, progress: ProgressFn | None = None, stop=None,
        frames=None, threads: int | None = None) -> EngineOutput:
    """Settle, drive, and build the series from the kernel's samples; ``native.log`` says how it went.

    With a ``stop`` rule (:class:`pdsim.analysis.adaptive.StopRule`) the drive goes in pieces of whole
    periods, and ends where the rule says, at most at the time grid's last period. ``frames``
    (a :class:`~pdsim.rundir.frames.Recorder`) collects the spheres on its steps of the drive.
    ``threads``: see :func:`use_threads`; a big bed on several threads takes the blocked path.
    """
    run_dir.prepare({})
    setup = build.without_settling_if_empty(setup)
    compile_s = compile_seconds(not setup.spheres.single)
    problem = params.build(setup)
    grid = setup.time
    n_samples = grid.drive_samples
    samples = np.full((n_samples, len(SAMPLE_FIELDS)), np.nan)
    total = grid.total_steps
    # whole samples per call: the kernel recomputes cos and sin of w t exactly at every sample and at
    # the start of a call, so calls ending on samples give the trajectory of one call, bit for bit,
    # however a run is cut (an adaptive run is the fixed-length run it stopped at)
    k = grid.steps_per_sample
    chunk = k * max(1, -(-max(total // PROGRESS_UPDATES, MIN_CHUNK_STEPS) // k))
    lines = [f"pdsim {__version__} native engine (numba {numba.__version__}): confinement {setup.confinement}, "
             f"drive {setup.drive.kind}, {setup.spheres.count} spheres, dt {grid.dt_s!r} s",
             f"kernels ready in {compile_s:.3g} s"]

    def note(text: str) -> None:
        lines.append(text)
        atomic_write_text(run_dir.native_log, "\n".join(lines) + "\n")

    clock = time.monotonic()
    state = State.at_rest(problem)
    threads = use_threads(threads)
    if takes_blocked_path(threads, problem.spheres.strict_1d, len(problem.positions)):
        blocked_compile_seconds(not setup.spheres.single)
        state.block(threads)
        note(f"blocked path: the spheres' work in parallel loops on {threads} threads")
    state, problem, grid, bed, settle_s = _settle(state, problem, grid, setup, samples, progress, total, clock,
                                                  chunk, run_dir, note)
    setup = dataclasses.replace(setup, time=grid)
    total = grid.total_steps
    if frames is not None:
        frames.start_at(grid)
    settle_ke = state.kinetic_energy_J(problem.kinds.mass)  # translation only, as LIGGGHTS's compute ke
    if problem.walls.lid_gap > 0.0:
        top = state.highest_m(problem.walls.axis) + problem.spheres.radius
        problem = params.with_placed_lid(problem, top)
        note(f"lid placed {problem.walls.lid_gap!r} m above the settled bed, at {problem.walls.lid!r} m")
    state.start_drive(problem)
    note(f"settled in {settle_s:.3g} s ({grid.settle_steps} steps)" + (f", {bed.describe()}" if bed else "")
         + "; drive: "
         + (f"{grid.drive_steps} steps" if stop is None else f"up to {grid.drive_steps} steps, stopping at a target error"))
    steps_per_period = grid.steps_per_period
    goal = grid.drive_periods if stop is None else min(stop.first_periods, grid.drive_periods)
    rows, done, drive_s, drive_cpu_s = 0, 0, 0.0, 0.0
    # the energy audit's start: the end of the discarded periods (a call ends there: calls ending on samples
    # give the trajectory of one call, bit for bit)
    audit_step = setup.transient_periods * steps_per_period
    audit = {"audit_start": state.audit(problem)} if audit_step == 0 else {}
    while True:
        n = goal * steps_per_period - done
        if not audit and done < audit_step < done + n:
            n = audit_step - done
        rows, wall_s, cpu_s = _phase(state, problem, grid.settle_steps + done, n, True, samples, progress, total,
                                     clock, chunk, run_dir, rows, frames)
        done += n
        drive_s += wall_s
        drive_cpu_s += cpu_s
        if done == audit_step and not audit:
            audit["audit_start"] = state.audit(problem)
        if done < goal * steps_per_period:
            continue
        audit["audit_end"] = state.audit(problem)
        if stop is None or goal >= grid.drive_periods:
            break
        series = from_samples(setup, dict(zip(SAMPLE_FIELDS, samples[:rows].T)), engine=NativeEngine.name)
        asked = stop(series)
        note(f"{goal} drive periods: " + ("stop" if asked is None else f"on to {min(asked, grid.drive_periods)}"))
        if asked is None:
            break
        goal = min(max(asked, goal + 1), grid.drive_periods)
    expected = done // grid.steps_per_sample
    if rows != expected:
        raise RunFailed(f"the native kernel wrote {rows} samples, expected {expected}", run_dir.path)
    samples = samples[:rows]
    wall = time.monotonic() - clock
    note(f"drive done in {drive_s:.3g} s ({drive_cpu_s:.3g} s CPU in the kernel), "
         f"{int(state.box[kernels.REBUILDS])} neighbour-list builds"
         + (f"; numba's {numba.threading_layer()} threading layer" if state.blocked else ""))
    columns = dict(zip(SAMPLE_FIELDS, samples.T))  # views: the series' frame copies them once
    timings = {"compile_s": compile_s, "loop_s": [settle_s, drive_s], "drive_cpu_s": drive_cpu_s}
    meta = {"settle_ke_J": settle_ke, **settling.meta(bed, grid), **timings,
            **({k: list(v) for k, v in audit.items()} if len(audit) == 2 else {})}
    return EngineOutput(from_samples(setup, columns, engine=NativeEngine.name, extra_meta=meta), wall, timings)
