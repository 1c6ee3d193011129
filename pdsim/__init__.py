"""pdsim: particle-damper simulations with the Discrete Element Method.

Ferreyra et al., "Effect of lateral confinement on the apparent mass of
particle dampers": a primary mass on a spring and damper, driven through its
base, carrying an open box of steel spheres; pdsim computes the apparent mass
m and loss factor eta the spheres add.

    from pdsim import RunConfig, simulate
    result = simulate(RunConfig(confinement="q1d", frequency_hz=160, accel_g=3, engine="native"), "runs/q1d")
"""

__version__ = "0.1.0"

__all__ = ["RunConfig", "simulate", "load", "__version__"]


def __getattr__(name):
    # lazily, so that ``import pdsim`` (and the CLI's start) does not pay for numpy, pandas and pydantic
    if name == "RunConfig":
        from pdsim.model.config import RunConfig

        return RunConfig
    if name in ("simulate", "load"):
        from pdsim import run

        return getattr(run, name)
    raise AttributeError(f"module 'pdsim' has no attribute {name!r}")
