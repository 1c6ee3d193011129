"""How the verdicts write a number: a value with its error, a difference as an effect with its 95 %
interval, a significance and a p-value, each as a bound where two to four seeds cannot resolve more.

Text is plain Unicode with two marks, ``_γ``/``_p`` (a subscript) and ``^(...)`` (a superscript),
which :mod:`.report` turns into HTML after escaping it and ``claims.md`` keeps as they are.
"""

from __future__ import annotations

import math

from pdsim.studies.paper.tolerances import Z95

MAX_SIGMA = 5.0
"""Significances are written up to this; beyond, as '> 5σ' (what two to four seeds can resolve)."""
MIN_P = 1e-6
"""p-values below this are written as 'p < 10^(−6)': the tail of a χ² with errors from few seeds."""


def pm(value: float, err: float, digits: int = 2) -> str:
    if not math.isfinite(value):
        return "n/a"
    return f"{value:.{digits}f} ± {err:.{digits}f}" if math.isfinite(err) else f"{value:.{digits}f}"


def effect(value: float, err: float, digits: int = 3) -> str:
    """A difference with its 95 % interval: '+0.082 (95 % CI +0.061 to +0.103)'."""
    if not math.isfinite(value):
        return "n/a"
    if not math.isfinite(err):
        return f"{value:+.{digits}f}"
    return (f"{value:+.{digits}f} (95 % CI {value - Z95 * err:+.{digits}f} to "
            f"{value + Z95 * err:+.{digits}f})")


def sigmas(z: float) -> str:
    """A significance, written as a bound beyond :data:`MAX_SIGMA`."""
    if not math.isfinite(z):
        return "n/a"
    return f"{z:+.1f}σ" if abs(z) <= MAX_SIGMA else ("> 5σ" if z > 0 else "< −5σ")


def p_text(p: float) -> str:
    if p < MIN_P:
        return "p < 10^(−6)"
    if p < 1e-4:
        # no e-notation in the text: 1.0·10^(−6), not 1e-06
        mantissa, exponent = f"{p:.1e}".split("e")
        return f"p = {mantissa}·10^(−{abs(int(exponent))})"
    return f"p = {p:.2g}"
