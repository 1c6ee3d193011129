"""A results bundle: the runs behind the report in a few megabytes, so that anyone with a clone can
regenerate the figures and the claims (``pdsim report --from BUNDLE``) without the run directories.

A bundle is a directory of three files:

- ``runs.csv``: one row per complete, valid run of every campaign that feeds the report: the
  campaign (``source``), the columns of its collected table (state, key, every result field with
  its error), the run's provenance (engine version, git commit, host, start, wall time; ``record``
  says whether the row was read from the run's directory or from a collected table) and its full
  configuration as JSON (``config``). Plain CSV, not Parquet: it is diffable in review (a rerun
  shows which rows moved), readable without pyarrow, and its floats are written shortest-exact,
  so that the numbers read back are the runs' own, bit for bit.
- ``extracts.npz``: the extracts (:mod:`.extracts`) the figures and verdicts read — exactly those
  the report asked for when the bundle was written, nothing more.
- ``bundle.json``: the format version, when and by which pdsim it was written, the campaigns.
"""

from __future__ import annotations

import dataclasses
import json
import math
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd

from pdsim.analysis import ensemble
from pdsim.errors import ReadError
from pdsim.model.config import RunConfig
from pdsim.rundir.layout import atomic_write, atomic_write_text
from pdsim.studies.paper import extracts
from pdsim.studies.paper.study import DERIVED, Source, Study, describe
from pdsim.version import __version__

FORMAT = 1
RUNS, EXTRACTS, META = "runs.csv", "extracts.npz", "bundle.json"
FILES = (RUNS, EXTRACTS, META)


class BundleStore:
    """The configurations and extracts of a bundle's runs."""

    def __init__(self, path: Path, configs: dict[str, RunConfig]):
        self.path = path
        self.configs = configs
        self._arrays = None

    def config(self, key: str) -> RunConfig:
        return self.configs[key]

    def extract(self, kind: str, key: str):
        if self._arrays is None:
            try:
                with np.load(self.path / EXTRACTS) as data:
                    self._arrays = {name: data[name] for name in data.files}
            except (OSError, ValueError) as err:
                raise ReadError(self.path / EXTRACTS, f"unreadable extracts ({err})") from err
        try:
            return extracts.from_arrays(kind, key, self._arrays)
        except KeyError:
            raise ReadError(self.path / EXTRACTS, f"holds no {kind} of run {key}: the bundle was written "
                            "for another set of figures; write it again from the campaigns") from None


def write(study: Study, out: Path) -> dict:
    """Write ``study`` as a bundle into ``out``, with the extracts its report asked for (draw the report
    from ``study`` first: :attr:`~.study.DirectoryStore.requested`). Returns the bundle's summary."""
    out.mkdir(parents=True, exist_ok=True)
    rows = study.runs.drop(columns=[c for c in DERIVED if c in study.runs.columns])
    rows = rows.assign(config=[json.dumps(study.store.config(k).to_dict(), sort_keys=True, separators=(",", ":"))
                               for k in rows["key"]])
    atomic_write_text(out / RUNS, rows.to_csv(index=False))
    arrays = {}
    for kind, key in sorted(study.store.requested):
        arrays.update(extracts.to_arrays(kind, key, study.store.extract(kind, key)))
    atomic_write(out / EXTRACTS, lambda handle: np.savez_compressed(handle, **arrays))
    summary = {"format": FORMAT, "written": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
               "pdsim": __version__, "runs": len(rows),
               "from run directories": int((rows["record"] == "run directory").sum()),
               "from tables": int((rows["record"] != "run directory").sum()),
               "extracts": sorted({f"{kind}: {sum(1 for k, _ in study.store.requested if k == kind)} runs"
                                   for kind, _ in study.store.requested}),
               "campaigns": [{"name": s.name, "description": s.description}
                             | ({"ensemble": dataclasses.asdict(s.ensemble)} if s.ensemble is not None else {})
                             for s in study.sources]}
    atomic_write_text(out / META, json.dumps(summary, indent=1) + "\n")
    summary["bytes"] = sum((out / name).stat().st_size for name in FILES)
    return summary


def read(path: Path) -> Study:
    """The study a bundle holds; raises :class:`ReadError` naming what is missing or damaged."""
    path = Path(path)
    if not path.is_dir():
        raise ReadError(path, "not a results bundle (a directory with runs.csv, extracts.npz, bundle.json)")
    for name in FILES:
        if not (path / name).is_file():
            raise ReadError(path / name, "missing: not a complete results bundle")
    try:
        meta = json.loads((path / META).read_text())
        rows = pd.read_csv(path / RUNS, low_memory=False)
    except (OSError, ValueError) as err:
        raise ReadError(path, f"unreadable results bundle ({err})") from err
    if meta.get("format") != FORMAT:
        raise ReadError(path / META, f"format {meta.get('format')!r}; this pdsim reads format {FORMAT}")
    if "config" not in rows.columns or "key" not in rows.columns:
        raise ReadError(path / RUNS, "no config or key column: not a results bundle")
    try:
        configs = {k: RunConfig.from_dict(json.loads(c)) for k, c in zip(rows["key"], rows["config"])}
    except (ValueError, TypeError) as err:
        raise ReadError(path / RUNS, f"a run's configuration is unreadable ({err})") from err
    rows = describe(rows.drop(columns=["config"]), [configs[k] for k in rows["key"]])
    for name in ("valid", "converged"):
        if name in rows.columns:
            rows[name] = rows[name].map(_boolean)
    try:
        sources = tuple(Source(c["name"], c["description"], path,
                               ensemble.Target(**c["ensemble"]) if c.get("ensemble") else None)
                        for c in meta.get("campaigns", []))
    except (TypeError, ValueError) as err:  # ConfigError is a ValueError
        raise ReadError(path / META, f"a campaign's ensemble target is unreadable ({err})") from err
    return Study(rows, sources, BundleStore(path, configs))


def _boolean(value):
    if isinstance(value, str):
        return {"true": True, "false": False}.get(value.lower(), value)
    if isinstance(value, float) and math.isnan(value):
        return value
    return bool(value)
