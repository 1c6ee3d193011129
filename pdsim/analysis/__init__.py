"""The analysis layer: from a run's time series to m, eta and honest errors.

``fourier``     fundamentals of a signal over whole periods (Eqs. 8-10);
``apparent``    :func:`analyse`, the apparent mass and loss factor (Eq. 11) and :class:`Result`;
``statistics``  correlation-aware errors within a run, and seed pooling across runs;
``stopping``    when an adaptive run has reached its target error, read from a result;
``adaptive``    :class:`StopRule`, the callable an engine asks during an adaptive run;
``ibbm``        the completely inelastic bouncing ball, Eq. (12);
``rolling``     a sphere on a floor driven sideways, its apparent mass in closed form (Eq. 7, viscous).
"""

_EXPORTS = {name: "apparent" for name in (
    "Result", "analyse", "period_fundamentals", "impulse_by_phase", "analysed_indices", "whole",
    "motion_phase", "Fundamentals")}
_EXPORTS["Result"] = "result"


def __getattr__(name):
    # lazily: the analysis needs scipy, which the command line's start must not pay for
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
