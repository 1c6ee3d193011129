"""The native engine: a numba DEM of exactly the model of the LIGGGHTS deck (issue 3).

``kernels``  compiled contact forces (Eqs. 6-7), neighbour list, velocity Verlet
             of the spheres and of the primary mass (Eqs. 1-4);
``params``   their run-time arguments, built from a RunConfig with the same
             functions that render the deck;
``engine``   ``run_engine(config, run_dir, progress)``, the engine contract.
"""

from .engine import compile_seconds, run_engine

__all__ = ["compile_seconds", "run_engine"]
