"""Snapshots of the bed during the drive: what both engines record for the particle output.

A run with ``--dump-every N`` keeps a :class:`Frame` every N samples of the
drive (N * steps_per_sample steps; the first at N samples after the drive
starts). The frames fall on sample steps, so a frame's positions are those
the run's samples were taken from (``z_low_m`` is the lowest centre of the
frame at that step), and the box's position in a frame is the sample's
``z_m``. Both engines fill a :class:`Recorder`; :mod:`pdsim.rundir.dump` writes the
files from it, the same way for both.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pdsim.errors import ConfigError
from pdsim.model.timegrid import TimeGrid


@dataclass(frozen=True)
class Schedule:
    """Which steps get a frame: ``first_step + every_steps * j`` for j = 1, 2, ... up to ``last_step``."""

    first_step: int
    """The step the drive starts at (the settling phase's length)."""
    every_steps: int
    last_step: int

    @property
    def steps(self) -> np.ndarray:
        return np.arange(self.first_step + self.every_steps, self.last_step + 1, self.every_steps, dtype=np.int64)

    def is_frame(self, step: int) -> bool:
        return step > self.first_step and (step - self.first_step) % self.every_steps == 0

    def next_after(self, step: int) -> int:
        """The first frame step after ``step`` (the chunked engines cut their calls there)."""
        if step < self.first_step:
            return self.first_step + self.every_steps
        return self.first_step + ((step - self.first_step) // self.every_steps + 1) * self.every_steps


MAX_FRAMES = 20_000
"""Most frames particle output writes unless forced: each is three files (VTU, the text dump, the box)."""
MAX_BYTES = 2 * 10**9
"""Most bytes of particle output unless forced."""
BYTES_PER_SPHERE_FRAME = 200
"""What a sphere costs in one frame, all three files together (docs/particles.md: 0.05 MB for 250)."""


def check_volume(plan: Schedule, spheres: int, force: bool = False) -> None:
    """Refuse particle output beyond :data:`MAX_FRAMES` frames or :data:`MAX_BYTES` bytes (estimated)
    before anything is launched, unless ``force``: a typo in ``--dump-every`` must not fill a disk."""
    frames = len(plan.steps)
    size = frames * spheres * BYTES_PER_SPHERE_FRAME
    if force or (frames <= MAX_FRAMES and size <= MAX_BYTES):
        return
    raise ConfigError("dump_every", f"would write {frames:,} frames of {spheres} spheres, about "
                      f"{size / 1e9:.1f} GB in {3 * frames:,} files (more than {MAX_FRAMES:,} frames or "
                      f"{MAX_BYTES / 1e9:g} GB); dump less often, run shorter, or force it (--force-dump)")


def schedule(grid: TimeGrid, every_samples: int) -> Schedule:
    """Frames every ``every_samples`` samples of the drive of ``grid`` (``--dump-every``)."""
    if isinstance(every_samples, bool) or not isinstance(every_samples, int) or every_samples < 1:
        raise ConfigError("dump_every", f"must be a whole number of samples >= 1, got {every_samples!r}")
    if every_samples > grid.drive_samples:
        raise ConfigError("dump_every", f"{every_samples} samples is longer than the drive "
                          f"({grid.drive_samples} samples): there would be no frame")
    return Schedule(grid.settle_steps, every_samples * grid.steps_per_sample, grid.total_steps)


@dataclass(frozen=True)
class Frame:
    """The spheres at one step: ids (1-based, as LIGGGHTS numbers them), centres and velocities (lab frame)."""

    step: int
    time_s: float
    """Time since the drive started."""
    ids: np.ndarray
    x_m: np.ndarray
    """(n, 3) centres, m."""
    v_m_s: np.ndarray
    """(n, 3) velocities, m/s."""


@dataclass
class Recorder:
    """Collects frames on ``schedule``'s steps; ``dt_s`` converts steps to drive time."""

    schedule: Schedule
    dt_s: float
    frames: list = field(default_factory=list)

    def start_at(self, grid: TimeGrid) -> None:
        """The drive starts where ``grid``'s settling ended (an automatic settling ends where the bed has
        settled): the frames follow it, every as many steps as planned."""
        self.schedule = Schedule(grid.settle_steps, self.schedule.every_steps, grid.total_steps)

    def add(self, step: int, ids: np.ndarray, x_m: np.ndarray, v_m_s: np.ndarray) -> None:
        self.frames.append(frame(step, self.schedule.first_step, self.dt_s, ids, x_m, v_m_s))


def frame(step: int, first_step: int, dt_s: float, ids, x_m, v_m_s) -> Frame:
    """A :class:`Frame` of copies, rows in the order of the ids (engines hand them over in any order)."""
    order = np.argsort(np.asarray(ids), kind="stable")
    return Frame(int(step), (int(step) - first_step) * dt_s, np.asarray(ids, dtype=np.int64)[order],
                 np.array(x_m, dtype=float)[order], np.array(v_m_s, dtype=float)[order])
