"""One run from configuration to result, for any engine.

config -> run directory (config.json, inputs) -> engine -> TimeSeries
(timeseries.npz) -> analysis -> result.json. The result is written last and
atomically: a directory with a valid result.json is a finished run.
"""

from __future__ import annotations

import json
from pathlib import Path

from . import analysis
from .config import RunConfig
from .errors import ReadError
from .rundir import RunDir, write_json
from .timeseries import TimeSeries


def engine_function(name: str):
    """The ``run_engine(config, run_dir, progress) -> (TimeSeries, wall_s)`` of an engine."""
    if name == "liggghts":
        from .liggghts import run_engine

        return run_engine
    if name == "native":
        from .native import run_engine

        return run_engine
    raise ValueError(f"unknown engine {name!r}")


def simulate(config: RunConfig, workdir: Path, progress=None) -> analysis.Result:
    """Run ``config`` in ``workdir`` and analyse it; keeps every file in ``workdir``."""
    run_dir = RunDir(Path(workdir))
    run_dir.path.mkdir(parents=True, exist_ok=True)
    run_dir.result.unlink(missing_ok=True)
    write_json(run_dir.config, config.to_dict())
    series, wall = engine_function(config.engine)(config, run_dir, progress)
    series.save(run_dir.timeseries)
    result = analysis.analyse(series, config, wall_s=wall, workdir=str(run_dir.path))
    write_json(run_dir.result, result.to_dict())
    return result


def load(workdir: Path) -> tuple[RunConfig, TimeSeries, analysis.Result]:
    """Read back a finished run directory."""
    run_dir = RunDir(Path(workdir))
    if not run_dir.result.exists():
        raise ReadError(run_dir.result, "no result: the run did not finish")
    try:
        config = RunConfig.from_dict(json.loads(run_dir.config.read_text()))
        result = analysis.Result.from_dict(json.loads(run_dir.result.read_text()))
    except (OSError, ValueError, TypeError) as err:
        raise ReadError(run_dir.path, f"unreadable run record ({err})") from err
    return config, TimeSeries.load(run_dir.timeseries), result
