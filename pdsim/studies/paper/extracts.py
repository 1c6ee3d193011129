"""What Figs. 3 and 5 and their verdicts read of a run beyond its result: small extracts of its time
series, computed here once, from a run directory or read back from a results bundle.

- :class:`ImpulseHistogram` (Fig. 3(d-f)): the impulse of the spheres on the floor against the phase
  within the period, as counts on a phase x impulse grid and the mean per 1/100 period;
- :class:`Landing` (Fig. 5(a-e) and the periodicity verdict): the floor, the lowest sphere and the
  floor force over the last :data:`LANDING_PERIODS` periods;
- :class:`~pdsim.analysis.readings.Readings` (Fig. 4's claims read each way, :mod:`.readings`): m from the
  spring force and from the walls' force, A_gamma measured and the drive's, eight numbers.

Both are a few kilobytes, where a run's series are megabytes, so that the report can be
regenerated from a clone (:mod:`.bundle`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from pdsim.analysis.readings import Readings
from pdsim.model.config import RunConfig
from pdsim.rundir.timeseries import TimeSeries
from pdsim.studies.paper import claims

LANDING_PERIODS = 24
"""Periods at the end of a run over which Fig. 5's landings are tested for periodicity."""
FIG5_ACCELS = (4.61, 7.56, 10.78, 6.99, 9.66)
"""The A_gamma/g of Fig. 5(a-e), in the paper's order: three periodic points, then two local minima of m."""

PHASE_BINS = 100
"""Fig. 3(d-f)'s mean per 1/100 period, as the paper draws it."""
PUSH_BINS = 60


@dataclass(frozen=True)
class ImpulseHistogram:
    """Fig. 3(d-f): where in the period the spheres push the floor, over all analysed periods.

    The push is −I, I = F_p τ the impulse of a sample window (τ the sample interval), in mN s,
    so that the spheres pushing the floor down count positive."""

    phase_edges: np.ndarray
    """(PHASE_BINS + 1,) phase within the period as a fraction, from the start of quarter (1)."""
    push_edges_mN_s: np.ndarray
    """(PUSH_BINS + 1,) from the lowest to the 99.5th percentile push (and a margin)."""
    counts: np.ndarray
    """(PHASE_BINS, PUSH_BINS) sample windows per cell."""
    mean_push_mN_s: np.ndarray
    """(PHASE_BINS,) mean push per phase bin."""


@dataclass(frozen=True)
class Landing:
    """Fig. 5(a-e): the last :data:`LANDING_PERIODS` periods (fewer if the run is shorter)."""

    t_s: np.ndarray
    floor_z_m: np.ndarray
    lowest_centre_z_m: np.ndarray
    """The lowest sphere's centre."""
    floor_force_N: np.ndarray
    """The spheres' force on the floor (``fp_floor_N``)."""
    samples_per_period: np.ndarray
    """A 0-d array (so that every field stores alike)."""

    @property
    def per_period(self) -> int:
        return int(self.samples_per_period)

    @property
    def height_m(self) -> np.ndarray:
        """The lowest sphere's centre above the floor."""
        return self.lowest_centre_z_m - self.floor_z_m

    def periodicity(self) -> claims.Periodicity:
        """Does the lowest sphere's height above the floor repeat, over the periods this landing holds?"""
        return claims.periodicity(self.height_m, self.per_period)


def impulse_histogram(series: TimeSeries, config: RunConfig) -> ImpulseHistogram:
    from pdsim import analysis

    phase, impulse = analysis.impulse_by_phase(series, config)
    push = -1e3 * impulse
    phase_edges = np.linspace(0.0, 1.0, PHASE_BINS + 1)
    which = np.clip(np.digitize(phase, phase_edges) - 1, 0, PHASE_BINS - 1)
    mean = np.bincount(which, push, PHASE_BINS) / np.maximum(np.bincount(which, minlength=PHASE_BINS), 1)
    top = float(np.percentile(push, 99.5)) if push.size else 1.0
    low = min(0.0, float(mean.min()), float(np.percentile(push, 0.5)) if push.size else 0.0)
    hi = 1.15 * top if top > 0 else 1.0
    push_edges = np.linspace(1.1 * low, hi, PUSH_BINS + 1)
    counts, _, _ = np.histogram2d(phase, push, bins=(phase_edges, push_edges))
    return ImpulseHistogram(phase_edges, push_edges, counts.astype(np.int64), mean)


def landing(series: TimeSeries, config: RunConfig) -> Landing:
    s = series.samples_per_period
    last = slice(max(0, len(series) - LANDING_PERIODS * s), len(series))
    return Landing(series.column("t_s")[last].copy(), series.column("z_m")[last].copy(),
                   series.column("z_low_m")[last].copy(), series.column("fp_floor_N")[last].copy(),
                   np.array(s))


def readings(series: TimeSeries, config: RunConfig) -> Readings:
    from pdsim.analysis import readings as read

    return read.of_series(series, config)


EXTRACTS = {"impulse_histogram": (impulse_histogram, ImpulseHistogram), "landing": (landing, Landing),
            "readings": (readings, Readings)}
"""kind -> (computed from a run's series and configuration, its record)."""


def to_arrays(kind: str, key: str, extract) -> dict[str, np.ndarray]:
    """An extract as named arrays, ``<key>/<kind>/<field>``, for one ``.npz`` file of many runs."""
    return {f"{key}/{kind}/{f.name}": np.asarray(getattr(extract, f.name)) for f in fields(extract)}


def from_arrays(kind: str, key: str, arrays) -> object:
    record = EXTRACTS[kind][1]
    # a record's float fields come back as floats, not 0-d arrays (they are stored as those)
    return record(**{f.name: float(arrays[f"{key}/{kind}/{f.name}"]) if f.type == "float"
                     else arrays[f"{key}/{kind}/{f.name}"] for f in fields(record)})


def _shape_of(kind: str) -> dict:
    """field -> the shape it must have (None: any length, the same for every such field) in a ``kind``."""
    if kind == "readings":
        return {f.name: () for f in fields(Readings)}
    if kind == "impulse_histogram":
        return {"phase_edges": (PHASE_BINS + 1,), "push_edges_mN_s": (PUSH_BINS + 1,),
                "counts": (PHASE_BINS, PUSH_BINS), "mean_push_mN_s": (PHASE_BINS,)}
    return {"t_s": None, "floor_z_m": None, "lowest_centre_z_m": None, "floor_force_N": None,
            "samples_per_period": ()}


def check(kind: str, parts: dict) -> str:
    """What is wrong with the arrays ``parts`` (field -> array) read back as an extract of ``kind``; '' if
    nothing: every field there, of its shape, finite numbers (edges increasing, counts and the samples
    per period whole and not negative)."""
    shapes = _shape_of(kind)
    for name in parts:
        if name not in shapes:
            return f"{name!r} is no field of a {kind}"
    length = None
    for name, shape in shapes.items():
        if name not in parts:
            return f"{name} is missing"
        array = parts[name]
        if array.dtype.kind not in "iuf":
            return f"{name} holds {array.dtype} values, not numbers"
        if shape is None:
            if array.ndim != 1 or not len(array) or (length is not None and len(array) != length):
                return f"{name} has the shape {array.shape}; the series must be one length, not empty"
            length = len(array)
        elif array.shape != shape:
            return f"{name} has the shape {array.shape}, not {shape}"
        if name.endswith("_err_kg"):
            # an error is unknown (nan) when a run has too few periods for it, never negative
            if (array < 0).any() or np.isinf(array).any():
                return f"{name} is not an error (negative or infinite)"
        elif not np.isfinite(array).all():
            return f"{name} holds a value that is not finite"
    if kind == "impulse_histogram":
        if any((np.diff(parts[n]) <= 0).any() for n in ("phase_edges", "push_edges_mN_s")):
            return "its bin edges do not increase"
        if parts["counts"].dtype.kind == "f" or (parts["counts"] < 0).any():
            return "its counts are not whole numbers of at least zero"
    elif kind == "landing" and (parts["samples_per_period"].dtype.kind == "f" or int(parts["samples_per_period"]) < 1):
        return "samples_per_period is not a whole number of at least 1"
    return ""
