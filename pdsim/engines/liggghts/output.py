"""What a LIGGGHTS run leaves behind, read: the deck's sample table, its marker lines, its loop times
and its particle dump. The only module that reads LIGGGHTS's output formats."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from pdsim.errors import ReadError
from pdsim.model.build import Setup, bed_weight_N, floor_z_m
from pdsim.model import settling
from pdsim.rundir.layout import RunDir
from pdsim.rundir.timeseries import SAMPLE_FIELDS, TimeSeries, from_samples

ENGINE_NAME = "liggghts"
"""The engine a series read here is recorded as coming from."""


def _markers(run_dir: RunDir, names: tuple[str, ...]) -> dict[str, list[str]]:
    """Fields after the first line of each of ``names`` the deck printed, from one read of stdout."""
    found: dict[str, list[str]] = {}
    for line in run_dir.stdout.read_text(errors="replace").splitlines():
        name, _, rest = line.partition(" ")
        if name in names and name not in found:
            found[name] = rest.split()
    for name in names:
        if name not in found:
            raise ReadError(run_dir.stdout, f"no {name} line: the run never got there")
    return found


_LOOP = re.compile(r"^Loop time of ([-+0-9.eE]+) on \d+ procs for (\d+) steps")


def loop_times(run_dir: RunDir) -> list[tuple[float, int]]:
    """(seconds, steps) of each ``run`` the engine timed, in order: settling, then the drive.

    The engine's own loop timer excludes start-up and set-up, so seconds/steps is the cost
    of a time step itself.
    """
    found = []
    for line in run_dir.stdout.read_text(errors="replace").splitlines():
        match = _LOOP.match(line)
        if match:
            found.append((float(match.group(1)), int(match.group(2))))
    return found


def _drive_start(fields: list[str], run_dir: RunDir) -> tuple[int, float, float]:
    try:
        return int(fields[0]), float(fields[1]), float(fields[2])
    except (IndexError, ValueError) as err:
        raise ReadError(run_dir.stdout, f"malformed drive-start line {fields!r}") from err


def read_samples(path: Path, expected_rows: int) -> np.ndarray:
    """The raw sample table (rows x fields); any malformed or missing row is an error."""
    path = Path(path)
    if not path.exists():
        raise ReadError(path, "file does not exist")
    rows = []
    with open(path) as handle:
        for number, line in enumerate(handle, start=1):
            if line.startswith("#") or not line.strip():
                continue
            fields = line.split()
            if len(fields) != len(SAMPLE_FIELDS) or not line.endswith("\n"):
                raise ReadError(
                    path, f"line {number} has {len(fields)} fields, expected {len(SAMPLE_FIELDS)} (truncated?)"
                )
            try:
                rows.append([float(f) for f in fields])
            except ValueError as err:
                raise ReadError(path, f"line {number} is not numeric: {line.strip()!r}") from err
    if len(rows) != expected_rows:
        raise ReadError(path, f"{len(rows)} samples, expected {expected_rows} (the run stopped early?)")
    return np.array(rows, dtype=float)


def read_series(run_dir: RunDir, setup: Setup, samples: int | None = None) -> TimeSeries:
    """Parse the samples of a finished run into the common time series; ``samples``: the drive's first
    so many (an adaptive run's so far, or where it stopped), else all the time grid plans."""
    k = setup.time.steps_per_sample
    n = setup.time.drive_samples if samples is None else samples
    raw = read_samples(run_dir.samples, n)
    markers = _markers(run_dir, ("PDSIM_DRIVE_START", "PDSIM_SETTLED"))
    step0, z0, zdot0 = _drive_start(markers["PDSIM_DRIVE_START"], run_dir)
    # the deck starts the drive at the model's state; a deck that did not is not this run's
    drive = setup.drive
    if step0 != setup.time.settle_steps or not (math.isclose(z0, drive.z0_m, rel_tol=1e-9, abs_tol=1e-12)
                                                and math.isclose(zdot0, drive.v0_m_s, rel_tol=1e-9, abs_tol=1e-12)):
        raise ReadError(run_dir.stdout, f"the drive started at step {step0}, z {z0!r}, z' {zdot0!r}; the model "
                        f"says step {setup.time.settle_steps}, z {drive.z0_m!r}, z' {drive.v0_m_s!r}")
    steps = raw[:, 0].astype(np.int64)
    expected = step0 + k * np.arange(1, n + 1)
    if not np.array_equal(steps, expected):
        bad = int(np.flatnonzero(steps != expected)[0])
        raise ReadError(run_dir.samples, f"sample {bad + 1} is at step {steps[bad]}, expected {expected[bad]}")
    settle_ke = float(markers["PDSIM_SETTLED"][0])
    bed = settle_measure(settle_lines(run_dir), setup)
    return from_samples(setup, dict(zip(SAMPLE_FIELDS, raw.T)), engine=ENGINE_NAME,
                        extra_meta={"settle_ke_J": settle_ke, **settling.meta(bed, setup.time),
                                    **audit_meta(run_dir, setup, int(expected[-1]) if n else step0)})


def audit_meta(run_dir: RunDir, setup: Setup, last_step: int) -> dict:
    """The energy audit's ``audit_start`` and ``audit_end`` (kinetic, potential, dissipated, work; J) from the
    deck's prints at the end of the discarded periods and at ``last_step``, where the samples read end; the
    dissipation is nan (LIGGGHTS reports none). Empty where the deck printed no audit."""
    from pdsim.engines.liggghts.deck import AUDIT_MARKER

    at = {}
    g = setup.primary.gravity_m_s2
    for line in run_dir.stdout.read_text(errors="replace").splitlines():
        name, _, rest = line.partition(" ")
        if name != AUDIT_MARKER:
            continue
        try:
            step, ke, rot, mz, work = (float(f) for f in rest.split())
        except ValueError as err:
            raise ReadError(run_dir.stdout, f"malformed energy audit line {line!r}") from err
        at[int(step)] = [ke + rot, g * mz, math.nan, work]
    start = setup.time.settle_steps + setup.transient_periods * setup.time.steps_per_period
    if start not in at or last_step not in at or last_step <= start:
        return {}
    return {"audit_start": at[start], "audit_end": at[last_step]}


def settle_lines(run_dir: RunDir) -> list[tuple[str, list[str]]]:
    """The deck's prints of the bed's state while it settled (:func:`pdsim.engines.liggghts.deck.settle_line`),
    in order: (marker, fields)."""
    from pdsim.engines.liggghts.deck import SETTLE_BEFORE, SETTLE_MARKER

    out = []
    for line in run_dir.stdout.read_text(errors="replace").splitlines():
        name, _, rest = line.partition(" ")
        if name in (SETTLE_MARKER, SETTLE_BEFORE):
            out.append((name, rest.split()))
    return out


def settle_sums(fields: list[str], dt_s: float, where) -> "settling.Sums":
    """One print of the bed's state as :class:`pdsim.model.settling.Sums`."""
    try:
        step, ke, rot, p, z, mz = (float(f) for f in fields)
    except ValueError as err:
        raise ReadError(where, f"malformed settling line {fields!r}") from err
    return settling.Sums(step * dt_s, ke + rot, p, z, mz)


def initial_sums(setup: Setup) -> "settling.Sums":
    """The bed at rest on its lattice, before the first step of settling."""
    z = setup.positions_m[:, 2]
    mass = setup.spheres.masses_kg
    return settling.Sums(0.0, 0.0, 0.0, float(z.sum()), float((mass * z).sum()))


def settle_measure(lines: list, setup: Setup, where="stdout") -> "settling.Measure | None":
    """The bed's measure over the last window of settling the deck printed (None: it printed none, a deck
    without measures or a box without spheres)."""
    if not lines:
        return None
    dt = setup.time.dt_s
    now = settle_sums(lines[-1][1], dt, where)
    before = settle_sums(lines[-2][1], dt, where) if len(lines) > 1 else initial_sums(setup)
    return settling.measure(before, now, bed_weight_N(setup), setup.primary.gravity_m_s2,
                            setup.settle_drag_N_s_m, floor_z_m(setup))


def read_frames(run_dir: RunDir, recorder, last_step: int | None = None) -> None:
    """Hand the frames LIGGGHTS dumped to ``recorder``, and remove the raw dump (pdsim rewrites it).
    ``last_step``: where an adaptive run's drive stopped (the frames the schedule has after it were never
    reached); None: the schedule's end."""
    from pdsim.rundir import dump

    raw = run_dir.raw_dump
    shots = dump.frames_from_text(raw, recorder.dt_s, recorder.schedule.first_step, ReadError, dump.RAW_LIMIT)
    expected = recorder.schedule.steps
    if last_step is not None:
        expected = expected[expected <= last_step]
    got = np.array([f.step for f in shots], dtype=np.int64)
    if not np.array_equal(got, expected):
        raise ReadError(raw, f"frames at steps {got[:3].tolist()}..., expected {expected[:3].tolist()}... "
                        f"({len(got)} of {len(expected)})")
    recorder.frames.extend(shots)  # read with the recorder's step and time origin: nothing to convert
    raw.unlink()
