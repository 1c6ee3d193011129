"""The model layer: what one run is, independent of any engine.

``schema``    the pydantic base of every configuration (frozen, strict, dotted names);
``config``    :class:`RunConfig`, the fields of one run and their validators;
``geometry``, ``placement``, ``contact``, ``primary``, ``timegrid``: the box and its meshes, where the
              spheres start, the contact law (Eqs. 6-7), the primary system (Eqs. 1-4) and the time
              grid, each derived from a RunConfig;
``build``     :func:`setup`, the engine-neutral :class:`Setup` every engine consumes.

Nothing here imports from a layer above (engines, analysis, run directories, studies, CLI).
"""

_EXPORTS = {
    "RunConfig": "config", "Material": "material", "CONFINEMENTS": "confinements",
    "setup": "build", "Setup": "build", "settled": "build", "PROXY_GAP_DIAMETERS": "build", "initial_state": "build",
}


def __getattr__(name):
    # lazily, so that importing one small module of the layer does not build every pydantic model
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
