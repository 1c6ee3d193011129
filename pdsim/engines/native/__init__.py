"""The native engine: a numba DEM of exactly the model of the LIGGGHTS deck.

``kernels``  compiled contact forces (Eqs. 6-7), neighbour list, velocity Verlet
             of the spheres and of the primary mass (Eqs. 1-4);
``params``   their run-time arguments, built from the engine-neutral model
             (:func:`pdsim.model.build.setup`);
``engine``   :class:`~pdsim.engines.native.engine.NativeEngine`, the engine interface.
"""
