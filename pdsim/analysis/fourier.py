"""Fundamental Fourier components over whole periods, Eqs. (9)-(10).

X = (1/nT) * integral_0^{nT} x(t) e^{-i w t} dt, for samples spaced evenly,
a whole number to the period. For a point-sampled signal the rectangle rule
is exact for every harmonic below half the sampling rate. For a window-mean
signal (each sample the mean of x over the preceding interval Delta) the
exact integral of a sinusoid over a window is e^{-i w (t - Delta/2)}
sinc(w Delta/2), so dividing by the sinc recovers X exactly for a sinusoid and
keeps each impulse at its window's centre.

As the paper writes Eq. (10), |X| is *half* the physical amplitude of a
sinusoid x = A cos(w t + phi): A = 2|X|. Ratios (Eq. 11) and phases (Eq. 8) are
unaffected; amplitudes reported as A_gamma/g use 2|X|.
"""

from __future__ import annotations

import numpy as np

PERIODS_PER_PASS = 256
"""Periods whose fundamentals :func:`per_period` computes in one pass (bounds its temporaries)."""


def _phasors(t_s: np.ndarray, omega_rad_s: float, window_s: float | None):
    """e^{-i w t} at ``t_s`` and the factor a window mean divides by (Eqs. 9-10).

    ``window_s``: None for point samples; the window length for window means over
    (t - window_s, t], whose fundamental is that of the window's centre, damped by sinc(w window / 2).
    """
    if window_s is None:
        return np.exp(-1j * omega_rad_s * t_s), 1.0
    centre = t_s - 0.5 * window_s
    return np.exp(-1j * omega_rad_s * centre), np.sinc(0.5 * omega_rad_s * window_s / np.pi)


def fundamental(values: np.ndarray, t_s: np.ndarray, omega_rad_s: float, window_s: float | None = None) -> complex:
    """Complex fundamental of ``values`` sampled at ``t_s`` (whole periods, even spacing)."""
    values = np.asarray(values, dtype=float)
    t = np.asarray(t_s, dtype=float)
    if values.shape != t.shape or values.size == 0:
        raise ValueError("fundamental needs equal, non-empty arrays of values and times")
    phasor, damping = _phasors(t, omega_rad_s, window_s)
    return complex(np.mean(values * phasor) / damping)


def per_period(values: np.ndarray, t_s: np.ndarray, omega_rad_s: float, samples_per_period: int,
               window_s: float | None = None) -> np.ndarray:
    """The fundamental of each whole period of ``values`` (``samples_per_period`` samples each).

    w T = 2 pi, so every period shares the phasors of the first: one period's
    e^{-i w t} instead of one per sample. Also more exact than e^{-i w t} at
    large t, whose phase carries the rounding of w t (about 1e-12 rad after
    4000 periods). The sums are numpy's row sums of a contiguous copy, not a
    BLAS product, whose order of summation may depend on the memory layout: a
    series read back from its file must give the run's numbers to the last bit.
    """
    values = np.asarray(values, dtype=float).reshape(-1, samples_per_period)
    phasor, damping = _phasors(np.asarray(t_s, dtype=float)[:samples_per_period], omega_rad_s, window_s)
    out = np.empty(values.shape[0], dtype=complex)
    # a few hundred periods at a time: the products never hold more than that of the series
    for start in range(0, values.shape[0], PERIODS_PER_PASS):
        block = np.ascontiguousarray(values[start:start + PERIODS_PER_PASS])
        out.real[start:start + len(block)] = (block * phasor.real).sum(axis=1)
        out.imag[start:start + len(block)] = (block * phasor.imag).sum(axis=1)
    return out / (samples_per_period * damping)


def amplitude(component: complex) -> float:
    """Physical amplitude A of A cos(w t + phi) whose Eq. (9)-(10) component is ``component``."""
    return 2.0 * abs(component)
