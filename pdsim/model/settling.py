"""When a bed counts as settled: measured at the drive's start, in both engines.

The bed rests in the static box before the drive. A constant settling time is right only for the bed it
was tuned on (the paper's equal spheres settle in well under 0.1 s; a polydisperse q2d bed still falls
then), so a run measures two things at the end of settling:

* the spheres' kinetic energy (translation and rotation) over their potential energy above the floor,
  ``sum m_i g h_i`` with h_i a centre's height above the floor: at most :data:`KE_PE_MAX`;
* the share of the bed's weight that the floor, the walls and a lid carry (the vertical force of the
  spheres on the box over m_p g): at least :data:`CARRIED_MIN`.

``settle_s = "auto"`` settles in chunks of :data:`CHECK_S` and stops once both hold at every check
over :data:`WINDOW_S`, or at ``settle_max_s``; a fixed ``settle_s`` is measured at its end. A bed that
fails the measure at the drive's start gives an invalid run whose reason names ``settle_s``.

Why these thresholds. A bed at rest has KE/PE of 1e-7 or less and carries 100 % of its weight; a
falling bed carries a fraction that is its deficit of acceleration, so the carried share is the direct
test (95 %: a bed carrying less is still falling by more than 0.05 g on average). KE/PE at 1e-4 is the
kinetic energy of every sphere moving at ~sqrt(2e-4 g h) (3 mm/s for h = 5 mm), a tenth or less of the
box's velocity amplitude A_gamma/omega at any drive pdsim is used for (0.04 m/s at 160 Hz, 4 g), and two
orders of magnitude above the noise floor of a resting Hertz bed, so that a rattling sphere or two does
not hold a settled bed back (docs/validation.md, "Run health", has the measured values).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

AUTO = "auto"
"""``settle_s = "auto"``: settle until measured settled (the default)."""

KE_PE_MAX = 1e-4
"""Most kinetic over potential energy of a settled bed."""
CARRIED_MIN = 0.95
"""Least share of the bed's weight that the box carries once it has settled."""
CHECK_S = 0.0025
"""Simulated time between two measures of an automatic settling, s."""
WINDOW_S = 0.01
"""An automatic settling ends once every measure over this long has met both thresholds, s."""
DEFAULT_MAX_S = 1.0
"""Default cap of an automatic settling (``settle_max_s``), s: ten times the paper's 0.1 s."""


@dataclass(frozen=True)
class Measure:
    """The bed at one instant of settling."""

    time_s: float
    """Settling time so far, s."""
    kinetic_J: float
    """Kinetic energy of the spheres (translation and rotation; LIGGGHTS: translation only), J."""
    potential_J: float
    """sum m_i g h_i over the spheres, h_i the centre's height above the floor, J."""
    carried: float
    """Vertical force of the spheres on the box over their weight m_p g (1: all of it)."""

    @property
    def ke_over_pe(self) -> float:
        if self.potential_J > 0:
            return self.kinetic_J / self.potential_J
        return 0.0 if self.kinetic_J == 0 else math.inf

    def meets(self) -> bool:
        return self.ke_over_pe <= KE_PE_MAX and self.carried >= CARRIED_MIN

    def describe(self) -> str:
        return (f"the box carries {100 * self.carried:.1f} % of the bed's weight (at least {100 * CARRIED_MIN:g} % "
                f"needed), kinetic over potential energy {self.ke_over_pe:.2g} (at most {KE_PE_MAX:g})")


EMPTY = Measure(0.0, 0.0, 0.0, 1.0)
"""The measure of a box without spheres: settled by definition."""


@dataclass(frozen=True)
class Sums:
    """What an engine reports of the bed at one step of settling, from which :func:`measure` follows."""

    time_s: float
    kinetic_J: float
    """Translational and rotational kinetic energy, J."""
    momentum: float
    """sum m_i v_z,i, kg m/s."""
    heights: float
    """sum z_i (lab frame), m."""
    mass_heights: float
    """sum m_i z_i (lab frame), kg m."""


def measure(before: Sums, now: Sums, weight_N: float, gravity_m_s2: float, drag_N_s_m: float,
            floor_z_m: float) -> Measure:
    """The bed at ``now`` (:class:`Measure`); its carried share is the mean over the window since ``before``.

    A single step's wall force swings with every impact; its mean over the window follows from the bed's
    momentum balance (gravity, the walls and the settling drag -c v act on it):
    mean walls' force = m_p g + dP_z/dt + c d(sum z)/dt. Both engines measure the bed this way."""
    span = now.time_s - before.time_s
    carried = (1.0 + ((now.momentum - before.momentum) + drag_N_s_m * (now.heights - before.heights))
               / (weight_N * span)) if span > 0 and weight_N > 0 else math.nan
    potential = gravity_m_s2 * now.mass_heights - weight_N * floor_z_m
    return Measure(now.time_s, now.kinetic_J, potential, carried)


def check_steps(steps_per_sample: int, dt_s: float) -> int:
    """Steps between two measures of an automatic settling: :data:`CHECK_S`, in whole samples (so that
    the drive starts on the sampling grid, as after a fixed settle_s)."""
    return steps_per_sample * max(1, math.ceil(CHECK_S / (dt_s * steps_per_sample) - 1e-9))


class Watch:
    """An automatic settling's measures, one per :data:`CHECK_S`: :meth:`add` says when it may stop."""

    def __init__(self, check_every_s: float):
        self.needed = max(1, math.ceil(WINDOW_S / check_every_s - 1e-9)) + 1
        self.met = 0
        self.last: Measure | None = None

    def add(self, measure: Measure) -> bool:
        """Takes the next measure; True once every measure over :data:`WINDOW_S` has met the thresholds."""
        self.last = measure
        self.met = self.met + 1 if measure.meets() else 0
        return self.met >= self.needed


def verdict(measure: Measure, auto: bool, cap_s: float) -> str:
    """Why a run whose bed was ``measure`` at the drive's start is invalid; empty if it had settled."""
    if measure.meets():
        return ""
    if not math.isfinite(measure.carried):
        return "the bed's state at the end of settling could not be measured (settle_s)"
    if auto:
        return (f"the bed had not settled by settle_max_s = {cap_s:g} s (settle_s = auto): {measure.describe()}; "
                "give a longer settle_max_s, a stronger settle_drag_s, or a lower drop_height_m")
    return (f"the bed had not settled after settle_s = {measure.time_s:.4g} s: {measure.describe()}; give "
            "settle_s = \"auto\" or a longer settle_s")


def meta(bed: Measure | None, grid) -> dict:
    """What a run's series records of its settling (``settle_*``; :func:`from_meta` reads it back);
    ``bed`` None: no settling (``settle_s = 0``), nothing measured."""
    out = {"settle_steps": int(grid.settle_steps), "settle_time_s": float(grid.settle_steps * grid.dt_s)}
    if bed is not None:
        out.update(settle_kinetic_J=float(bed.kinetic_J), settle_potential_J=float(bed.potential_J),
                   settle_carried=float(bed.carried))
    return out


def from_meta(meta: dict) -> Measure | None:
    """The bed's measure at the drive's start from a series' ``meta``; None where none was taken (a run
    made before pdsim measured it, or ``settle_s = 0``)."""
    if "settle_carried" not in meta:
        return None
    return Measure(float(meta.get("settle_time_s", math.nan)), float(meta["settle_kinetic_J"]),
                   float(meta["settle_potential_J"]), float(meta["settle_carried"]))
