"""The statistical inefficiency of a correlated series and the start of its steady state.

The estimators of Chodera et al. (J. Chem. Theory Comput. 3, 26 (2007)) and Chodera
(J. Chem. Theory Comput. 12, 1799 (2016)), the field's standard, as pymbar's
``timeseries`` implements them; here in numpy so that a run's process need not import
pymbar (and the part of scipy it brings, about 45 MB of a native run's peak memory).
``tests/analysis/test_autocorrelation.py`` checks that both functions return pymbar's numbers.

g = 1 + 2 sum_{t=1}^{N-1} (1 - t/N) C_t, with C_t the normalised fluctuation
autocorrelation at lag t, summed until C_t first falls to zero or below after lag
``MIN_LAG``. In the fast variant the lags grow by one more each time (1, 2, 4, 7, ...)
and each C_t stands for the lags it skips.
"""

from __future__ import annotations

import numpy as np

MIN_LAG = 3
"""Lags always summed before the first non-positive autocorrelation may end the sum."""


def inefficiency(values: np.ndarray, fast: bool = False) -> float:
    """g >= 1 of ``values`` (1 for independent samples, and for fewer than three or constant ones)."""
    x = np.asarray(values, dtype=float)
    n = x.size
    dx = x - x.mean()
    variance = (dx * dx).mean()
    if n < 3 or variance == 0.0:
        return 1.0
    g = 1.0
    lag, stride = 1, 1
    while lag < n - 1:
        c = np.sum(dx[: n - lag] * dx[lag:]) / ((n - lag) * variance)
        if c <= 0.0 and lag > MIN_LAG:
            break
        g += 2.0 * c * (1.0 - lag / n) * stride
        lag += stride
        if fast:
            stride += 1
    return max(1.0, g)


def steady_start(values: np.ndarray, every: int = 1) -> tuple[int, float, float]:
    """(t0, g, n_eff): the start among 0, every, 2 every, ... that maximises the effective sample
    size n_eff = (N - t0 + 1) / g of what follows it (g from the fast variant). Starts not tried
    count as n_eff = 1, and a constant tail as g = N - t0 + 1, as in pymbar."""
    x = np.asarray(values, dtype=float)
    n = x.size
    n_eff = np.ones(max(n - 1, 1))
    g = np.ones_like(n_eff)
    for t in range(0, n - 1, every):
        tail = x[t:]
        g[t] = inefficiency(tail, fast=True) if np.ptp(tail) > 0.0 else float(n - t + 1)
        n_eff[t] = (n - t + 1) / g[t]
    best = int(n_eff.argmax())
    return best, float(g[best]), float(n_eff[best])
