"""The one columnar format every engine produces and the analysis reads.

Samples are uniform in time, ``samples_per_period`` to a period, t = 0 at the
start of the drive. Two kinds of column:

* point values at t: ``t_s, u_m, z_m, zdot_m_s, z_low_m, z_high_m, n_grains``,
  ``floor_ref_m`` (the floor's own displacement since the drive started: what
  the engine moved the walls by, which must follow z) and ``F_N`` for the
  coupled drive (Eq. 2 at the sample instant);
* window means over (t - dt_sample, t]: ``gamma_m_s2, fp_floor_N, fp_wall_N``
  (and ``F_N`` for the kinematic drive). Contact forces are impulses a few
  tens of microseconds long; a point sample of them would alias, a window
  mean keeps every impulse whole.

Files are ``.npz`` (uncompressed, exact doubles) written atomically.

The series is a mapping of plain numpy columns, not a pandas frame: a run process
then never imports pandas (about 75 MB of its peak memory, issue 22); ``frame``
builds one for those who want it.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pdsim.errors import ReadError
from pdsim.rundir.layout import atomic_write

COLUMNS = (
    "t_s",
    "u_m",
    "z_m",
    "zdot_m_s",
    "gamma_m_s2",
    "F_N",
    "fp_floor_N",
    "fp_wall_N",
    "z_low_m",
    "z_high_m",
    "n_grains",
    "floor_ref_m",
)
ALWAYS_WINDOW = frozenset({"gamma_m_s2", "fp_floor_N", "fp_wall_N"})

SAMPLE_FIELDS = (
    "step", "z_m", "zdot_m_s", "F_N", "fp_floor_N", "fp_wall_N", "z_low_m", "z_high_m", "n_grains", "floor_ref_m",
)
"""What an engine records every sample: step number; box position and velocity (point values);
F of Eq. (2) (coupled, point value; anything for kinematic); window means of the vertical forces
on the floor and on the lateral walls; lowest and highest sphere centre; spheres in the domain;
the floor's displacement since the drive started."""


@dataclass(frozen=True)
class TimeSeries:
    """Sampled signals of one run plus what is needed to read them.

    ``columns`` maps each name of :data:`COLUMNS` to a 1-D array, all of one
    length (any mapping of columns is accepted, a pandas DataFrame too; the
    arrays are held read-only). ``window_columns`` names the columns that are
    window means; ``sample_interval_s`` is the window length and sample spacing.
    """

    columns: dict
    sample_interval_s: float
    samples_per_period: int
    window_columns: frozenset = field(default=ALWAYS_WINDOW)
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        names = list(self.columns.keys())
        missing = [c for c in COLUMNS if c not in names]
        if missing:
            raise ValueError(f"time series lacks columns {missing}")
        if not ALWAYS_WINDOW <= set(self.window_columns):
            raise ValueError("gamma and the particle forces are always window means")
        held = {}
        for name in names:
            array = np.asarray(self.columns[name])
            if array.ndim != 1:
                raise ValueError(f"time series column {name} is not one-dimensional")
            if array.flags.writeable:
                array = array.view()
                array.flags.writeable = False
            held[name] = array
        if len({a.size for a in held.values()}) > 1:
            raise ValueError("time series columns differ in length")
        object.__setattr__(self, "columns", held)

    def __len__(self) -> int:
        return self.columns["t_s"].size

    @property
    def frame(self):
        """The columns as a pandas DataFrame (a copy; pandas is imported only here)."""
        import pandas as pd

        return pd.DataFrame({name: array.copy() for name, array in self.columns.items()})

    @property
    def period_s(self) -> float:
        return self.sample_interval_s * self.samples_per_period

    @property
    def fp_N(self) -> np.ndarray:
        """F_p of Eq. (1): the total vertical force of the particles on the box (window means)."""
        return self.columns["fp_floor_N"] + self.columns["fp_wall_N"]

    def column(self, name: str) -> np.ndarray:
        """One column, read-only (copy it to change it)."""
        return self.columns[name]

    def floor_height_m(self) -> np.ndarray | float:
        """The floor's lab height at each sample: the box's position ``z_m`` when it moves along z; driven
        sideways (meta ``drive_axis``), the floor rests at z = 0 while ``z_m`` is its offset along the axis."""
        if self.meta.get("drive_axis", "z") != "z":
            return 0.0
        return self.columns["z_m"]

    def save(self, path: Path) -> None:
        header = {
            "sample_interval_s": self.sample_interval_s,
            "samples_per_period": self.samples_per_period,
            "window_columns": sorted(self.window_columns),
            "meta": self.meta,
            "columns": list(COLUMNS),
        }
        arrays = {"header": np.array(json.dumps(header))}
        arrays.update({name: np.asarray(self.columns[name], dtype=float) for name in COLUMNS})
        # Uncompressed: on a q1d run of 4000 periods deflate took 23x the CPU of a plain write at
        # level 1 (1.7 s against 72 ms; 49x at level 6) and 4x to read, to save 38 % of the bytes,
        # most of them on the nearly constant columns; the doubles that carry the physics hardly
        # compress (benchmarks/bench_series.py, 2026-12-17). np.load reads both, so
        # the series of older runs, deflated, read as before. The archive goes straight into the file.
        def write(handle) -> None:
            with zipfile.ZipFile(handle, "w", compression=zipfile.ZIP_STORED) as archive:
                for name, array in arrays.items():
                    with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                        np.lib.format.write_array(member, array, allow_pickle=False)

        atomic_write(Path(path), write)

    @classmethod
    def load(cls, path: Path) -> "TimeSeries":
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                header = json.loads(str(data["header"]))
                columns = {name: data[name] for name in header["columns"]}
            return cls(
                columns=columns,
                sample_interval_s=float(header["sample_interval_s"]),
                samples_per_period=int(header["samples_per_period"]),
                window_columns=frozenset(header["window_columns"]),
                meta=dict(header["meta"]),
            )
        except (OSError, KeyError, ValueError, EOFError, TypeError, zipfile.BadZipFile) as err:
            raise ReadError(path, f"not a pdsim time series, or damaged ({err})") from err


def _lid_meta(box) -> dict:
    """A closed box's lid: its height above the floor, or the gap it was placed at above the settled bed;
    a mesh cavity is closed, with its top at the walls' height."""
    if box.cavity is not None:
        return {"lid": True, "cavity": True}
    if not box.closed:
        return {}
    return {"lid": True, **({"lid_height_m": box.lid_height_m} if box.lid_height_m is not None else
                            {"lid_gap_m": box.lid_gap_m})}


def from_samples(setup, raw_columns: dict, engine: str, extra_meta: dict | None = None) -> TimeSeries:
    """Build the common series from an engine's raw samples (columns :data:`SAMPLE_FIELDS`).

    ``setup`` is the run's :class:`~pdsim.model.build.Setup`; the box position and
    velocity at t = 0 are its ``drive.z0_m`` and ``drive.v0_m_s``.

    gamma's window mean is (z'(t) - z'(t - Delta)) / Delta, exact for either
    drive. For the kinematic drive u is the prescribed box position and F the
    force the drive exerts on the container: M gamma - F_p + M g; on a structure of several modes F is
    that too, with M the reference mass m and eta are reported on (the modes have no one spring force).
    Driven sideways, g along the axis is 0 and the series says its axis (meta ``drive_axis``).
    """
    n = len(raw_columns["z_m"])
    drive = setup.drive
    dt_sample = setup.time.sample_interval_s
    # each derived column computed in its own array, without temporaries of the series' length: a
    # full-length run holds 420,000 samples, 3.4 MB a column (the numbers are those of the plain
    # expressions, dt * arange(1, n + 1), A cos(w t) and diff(concatenate([v0], z')) / dt)
    t = np.arange(1, n + 1, dtype=float)
    t *= dt_sample
    M, g = setup.primary.mass_kg, setup.drive.gravity_m_s2
    z, zdot = raw_columns["z_m"], raw_columns["zdot_m_s"]
    if drive.coupled:
        u = np.multiply(t, drive.omega_rad_s)
        np.cos(u, out=u)
        u *= drive.amplitude_m
    else:
        u = z
    gamma = np.empty(n)
    if n:
        gamma[0] = zdot[0] - drive.v0_m_s
        np.subtract(zdot[1:], zdot[:-1], out=gamma[1:])
        gamma /= dt_sample
    if drive.coupled and not drive.modal:
        force = raw_columns["F_N"]
        window = ALWAYS_WINDOW
    else:
        fp = raw_columns["fp_floor_N"] + raw_columns["fp_wall_N"]
        force = M * gamma - fp + M * g
        window = ALWAYS_WINDOW | {"F_N"}
    has_spheres = setup.spheres.count > 0
    columns = {
        "t_s": t,
        "u_m": u,
        "z_m": z,
        "zdot_m_s": zdot,
        "gamma_m_s2": gamma,
        "F_N": force,
        "fp_floor_N": raw_columns["fp_floor_N"],
        "fp_wall_N": raw_columns["fp_wall_N"],
        "z_low_m": raw_columns["z_low_m"] if has_spheres else np.full(n, np.nan),
        "z_high_m": raw_columns["z_high_m"] if has_spheres else np.full(n, np.nan),
        "n_grains": raw_columns["n_grains"],
        "floor_ref_m": raw_columns["floor_ref_m"],
    }
    meta = {
        "engine": engine,
        "drive": drive.kind,
        "wall_height_m": setup.box.height_m,
        "z0_m": drive.z0_m,
        "zdot0_m_s": drive.v0_m_s,
        "radius_m": setup.spheres.radius_m,
        **_lid_meta(setup.box),
        **({"drive_axis": "xyz"[drive.axis]} if drive.axis != 2 else {}),
        **(extra_meta or {}),
    }
    return TimeSeries(columns, dt_sample, setup.time.samples_per_period, frozenset(window), meta)
