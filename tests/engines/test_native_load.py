"""The serial kernels load from numba's cache without numba's registries first (the same machine code);
a kernel that must be compiled gets them from numba's compiler."""

from __future__ import annotations

from numba.core.caching import FunctionCache

from pdsim.engines.native import engine, kernels


def test_the_serial_kernels_load_without_refreshing_numbas_contexts():
    for name in engine.SERIAL_KERNELS:
        cache = getattr(kernels, name)._cache
        assert isinstance(cache, FunctionCache) and type(cache) is not FunctionCache, name
        assert "refresh" not in type(cache).load_overload.__code__.co_names


def test_the_blocked_kernels_keep_numbas_own_load():
    for name in ("advance_blocked", "split_pairs"):
        assert type(getattr(kernels, name)._cache) is FunctionCache
