"""The engine layer: the registry and the two engines.

``registry``  the one place that knows the engines' names (:func:`get`, :func:`names`);
``liggghts``  Debian's LIGGGHTS on a rendered deck (``deck``) and its output parser (``engine``);
``native``    the numba engine.

An engine consumes a :class:`~pdsim.model.build.Setup` and returns a
:class:`~pdsim.rundir.timeseries.TimeSeries`; nothing above this layer knows which engine ran.
"""

from pdsim.engines.registry import (DEFAULT, Engine, EngineOutput, ProgressFn, check_supported,  # noqa: F401
                                    code_digest, engine_class, get, names, program, validate_name,
                                    version_without_running)
