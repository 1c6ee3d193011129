"""pdsim: particle-damper simulations with the Discrete Element Method.

Ferreyra et al., "Effect of lateral confinement on the apparent mass of
particle dampers": a primary mass on a spring and damper, driven through its
base, carrying an open box of steel spheres; pdsim computes the apparent mass
m and loss factor eta the spheres add. The Python API (docs/api.md):

    from pdsim import RunConfig, simulate
    result = simulate(RunConfig(confinement="q1d", frequency_hz=160, accel_g=3, engine="native"), "runs/q1d")

``RunConfig`` (and ``RunConfig.from_toml``), ``simulate``, ``load``, ``load_config``, ``load_frames``,
``reanalyse``, ``Ensemble`` (several seeds pooled) and ``Campaign`` (a campaign file from Python).
"""

from pdsim.version import __version__

_EXPORTS = {
    "RunConfig": "pdsim.model.config",
    "simulate": "pdsim.run", "load": "pdsim.run", "load_config": "pdsim.run", "load_frames": "pdsim.run",
    "reanalyse": "pdsim.run", "Ensemble": "pdsim.run",
    "Campaign": "pdsim.campaign.api",
}

__all__ = [*_EXPORTS, "__version__"]


def __getattr__(name):
    # lazily, so that ``import pdsim`` (and the command line's start) pays for no numerics
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'pdsim' has no attribute {name!r}")
