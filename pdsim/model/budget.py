"""The memory a piece of work needs, estimated from its inputs before any of it is built, and refused
when it is more than this machine can give.

A run's inputs can ask for far more than a machine has: a cavity in millimetres read as metres is a
lattice of 10^11 sites, a positions file of a billion rows. Building
such a thing first and failing later takes the machine (the kernel kills the process, or everything
else on it); estimating it from a few numbers costs nothing. Each estimate here is one function of the
inputs, with its cost per item measured on this project's code (the figures are in docs/cli.md,
"Bounds"); :func:`check` compares it with :data:`FRACTION` of the memory there is. Not part of a
configuration's validity: the same configuration fits a bigger machine.
"""

from __future__ import annotations

import functools
import math
import os

from pdsim.errors import ConfigError

FRACTION = 0.5
"""Share of the memory (:func:`memory_bytes`) one piece of work may take: the rest is for the engine's
own arrays, the other worker of a campaign and the system."""

BYTES_PER_TRIANGLE = 8000
"""A cavity's triangle, read and checked by trimesh and tested against the lattice's sites (its tree
of bounding boxes, the signed distance's candidates): 590 MB for an 82,000-triangle sphere."""

BYTES_PER_SITE = 200
"""A lattice site: its centre in the layers, their stacking and sorting (24 bytes a copy), the jitter,
and a mesh cavity's clearance of it (tested a chunk at a time, :func:`pdsim.model.cavity.clearance_m`)."""

BYTES_PER_POSITION = 300
"""A row of a positions file: its text, the parser's floats and the array and neighbour tree of the
checks (:func:`pdsim.model.packing.from_file`)."""


BYTES_PER_SAMPLE = 400
"""A sample of the drive's time series: the engine's row of ten float64 (80 bytes), the text of the
series file and the analysis's arrays read back from it."""


@functools.lru_cache(maxsize=1)
def _meminfo_total_bytes() -> int | None:
    """The machine's memory, read once per process: every configuration checks it (3,900 of a bundle's runs
    read /proc/meminfo 3,900 times, 0.1 s of a report)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("MemTotal:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def memory_bytes() -> tuple[int, str]:
    """The memory work here may have, and what limits it: the machine's memory (/proc/meminfo's
    MemTotal), or this process's address-space limit (``ulimit -v``) where that is lower."""
    import resource

    physical = _meminfo_total_bytes()
    if physical is None:
        try:
            physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError, AttributeError):
            physical = 2**34
    try:
        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    except (ValueError, OSError):
        soft = resource.RLIM_INFINITY
    if soft != resource.RLIM_INFINITY and soft < physical:
        return soft, "this process's address-space limit (ulimit -v)"
    return physical, "this machine's memory"


def allowed_bytes() -> int:
    """What one piece of work may take: :data:`FRACTION` of :func:`memory_bytes`."""
    return int(FRACTION * memory_bytes()[0])


def check(need_bytes: float, parameter: str, what: str, change: str) -> None:
    """Refuse, as bad input naming ``parameter``, work of ``need_bytes`` (``what`` it is) above
    :func:`allowed_bytes`; ``change`` says what to do instead."""
    available, source = memory_bytes()
    if not need_bytes <= FRACTION * available:
        raise ConfigError(parameter, f"{what} would need about {_size(need_bytes)}, more than "
                          f"{FRACTION:.0%} of {source} ({_size(available)}); {change}")


def _size(n_bytes: float) -> str:
    if not math.isfinite(n_bytes):
        return "more bytes than can be counted"
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.3g} {unit}"
    return f"{n_bytes / 2**10:.3g} KiB"


def mesh_bytes(triangles: int) -> float:
    """A cavity of ``triangles`` triangles, read, checked and tested against the lattice."""
    return float(triangles) * BYTES_PER_TRIANGLE


def lattice_bytes(sites: float) -> float:
    """A lattice of ``sites`` sites (:func:`pdsim.model.placement.lattice_sites`)."""
    return float(sites) * BYTES_PER_SITE


def positions_bytes(rows: int) -> float:
    """A positions file of ``rows`` rows, read and checked."""
    return float(rows) * BYTES_PER_POSITION


def series_bytes(samples: int) -> float:
    """The time series of a run of ``samples`` samples of the drive, written and analysed."""
    return float(samples) * BYTES_PER_SAMPLE
