"""Adaptive run length, the rules: a run goes on until m/m_p is known to ``target_error``, or ``max_periods``.

Most state points need far fewer periods than the paper's 13.12 s for a given error; this is
where the largest saving of a study is. The error is the correlation-aware one of
:mod:`pdsim.analysis.statistics`. A run stops at the first check where that error is at most the target
*and* rests on at least :data:`pdsim.analysis.statistics.N_EFF_MIN` effectively independent periods (below
that the error estimate itself is too uncertain to stop on), or when the cap is reached. Checks
come after another quarter of the analysed periods, or sooner when the error's 1/sqrt(n) decay
says the target is closer, so a run overshoots the length it needed by at most about a quarter.

A run's record keeps the configuration it was asked for (``periods`` is then the least it
analyses); the analysis uses :func:`analysed` to see the periods it actually ran, and
:func:`stop_reason` says why it ended, from the result alone, so a reanalysis says the same.
"""

from __future__ import annotations


from pdsim.analysis import statistics
from pdsim.model.config import RunConfig

CHECK_GROWTH = 0.25
"""The next check comes after at most this share of the periods analysed so far."""
MIN_CHECK_PERIODS = 10
"""... and after at least this many more periods."""

TARGET_REACHED = "target error reached"
CAP_REACHED = "max_periods reached"
INVALID = "stopped: the run is invalid"


def whole_periods(series) -> int:
    """Whole drive periods in a series."""
    return len(series) // series.samples_per_period


def analysed(config: RunConfig, series) -> RunConfig:
    """The configuration ``series`` is analysed with: for an adaptive run, the periods it ran
    (never fewer than ``periods``, so a short series is still refused as too short)."""
    if not config.adaptive:
        return config
    return config.replace(periods=max(config.periods, whole_periods(series) - config.transient))


def reached(config: RunConfig, error: float, n_eff: float) -> bool:
    """Whether an m/m_p error with ``n_eff`` independent periods behind it meets the target."""
    return error <= config.target_error and n_eff >= statistics.N_EFF_MIN


def stop_reason(config: RunConfig, result) -> str:
    """Why an adaptive run ended, read from its result ('' for a fixed-length run)."""
    if not config.adaptive:
        return ""
    if not result.valid:
        return INVALID
    if reached(config, result.m_over_mp_err, result.n_eff_m):
        return TARGET_REACHED
    return CAP_REACHED
