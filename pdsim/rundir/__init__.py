"""The run-directory layer: where a run's files live and how they are written and read.

``layout``      :class:`RunDir` (the one list of a run's files), claiming a directory, atomic writes;
``timeseries``  :class:`TimeSeries`, the one columnar format of every engine (``timeseries.npz``);
``frames``      the spheres at chosen steps (particle output) as engines hand them over;
``dump``        particle output for ParaView and OVITO.
"""

from pdsim.rundir.layout import (RunDir, WorkdirRefused, atomic_write, atomic_write_bytes,  # noqa: F401
                                 atomic_write_text, write_json)
