"""Helpers shared by the engine tests: a run's samples as one array, free flights fitted between contacts."""

from __future__ import annotations

import numpy as np

from pdsim.model import timestep
from pdsim.model.config import RunConfig
from pdsim.rundir.layout import RunDir
from pdsim.rundir.timeseries import COLUMNS, TimeSeries
from pdsim.run import simulate

COLUMN = {name: k for k, name in enumerate(COLUMNS)}
"""The column of each field of the common time series in :func:`raw_columns`' array."""


def raw_columns(config: RunConfig, path) -> np.ndarray:
    """The run's samples (rows) of every column of the common time series, whichever engine ran."""
    result = simulate(config, path)
    assert result.valid
    series = TimeSeries.load(RunDir(path).timeseries)
    assert len(series) == timestep.time_grid(config).drive_steps // timestep.time_grid(config).steps_per_sample
    return np.column_stack([series.column(name) for name in COLUMNS])


def flight_fits(t, z, fp, g):
    """Free-flight parabolas z = a + b t - g t^2/2 between contacts; returns [(a, b, t_first, t_last)].

    A sample is in free flight when the windows on both sides of it saw no
    floor force: a contact is shorter than a sample interval, but never
    missing from the window means.
    """
    quiet = fp == 0.0
    free = quiet & np.concatenate([quiet[1:], [True]])
    segments, start = [], None
    for i, f in enumerate(free):
        if f and start is None:
            start = i
        if (not f or i == len(free) - 1) and start is not None:
            stop = i if not f else i + 1
            if stop - start >= 8:
                tt, zz = t[start:stop], z[start:stop] + 0.5 * g * t[start:stop] ** 2
                b, a = np.polyfit(tt, zz, 1)
                segments.append((a, b, tt[0], tt[-1]))
            start = None
    return segments
