"""The runs of several campaigns as one table, and their state points pooled over seeds.

A source is a campaign file (its runs are surveyed afresh, as ``campaign collect`` does) or a table
that ``campaign collect`` wrote, beside the campaign's ``runs/`` directory. Every complete, valid
run keeps its run directory, and its configuration (``config.json``) says how it differs from the
paper's damper: its *variant*, empty for the paper's model (Table 1, its confinement's particles
and damping factor, coupled drive, the normal force not clipped, the auto time step). The figures
of the paper use the empty variant; the sensitivity study compares the others with it.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from pdsim.analysis import pooling
from pdsim.campaign.table import IDENTITY
from pdsim.model.config import RunConfig
from pdsim.model.confinements import CONFINEMENTS
from pdsim.model.material import Material
from pdsim.errors import ReadError
from pdsim.model.primary import PrimarySystem
from pdsim.run import load_config
from pdsim.rundir.layout import RunDir
from pdsim.model import drive

QUANTITIES = ("measured_accel_g", "m_over_mp", "eta_over_mass_ratio", "impulse_fraction_12")
"""Pooled over the seeds of a state point; the first three carry a run's own error (``*_err``)."""

POINT_KEYS = (*IDENTITY, "target_accel_g", "variant")
"""What makes a state point of the report: runs that share these are seeds of one point. Coarser than
a campaign's own point (:func:`pdsim.campaign.keys.point_key`) on purpose: the report pools the
seeds of one damper and acceleration from several campaigns, whose run lengths differ (adaptive
runs, Fig. 4's second seed), and tells the model's variants apart by ``variant``."""

ALSO_IN = "also_in"
"""Column of :attr:`Study.runs`: the other campaigns that hold the same run (same key), comma-separated."""

OWN_SECTION = ("negative_mass_factorial", "negative_mass_corner", "negative_mass_corner_wide", "negative_mass_columns",
               "negative_mass_confirm", "negative_mass_confirm_search")
"""Campaigns reported in a section of their own (:mod:`.negative_mass`), never pooled into the paper's
figures and claims: their cells of the paper's own model were run at other accelerations and run
lengths on purpose, and would otherwise become extra points of Fig. 2."""

_DEFAULT_PRIMARY = PrimarySystem()
_DEFAULT_MATERIAL = Material()


@dataclass(frozen=True)
class Source:
    name: str
    description: str
    runs_dir: Path
    ensemble: object = None
    """An ensemble campaign's target (:class:`pdsim.analysis.ensemble.Target`), else None."""


PROVENANCE = ("engine_version", "git_commit", "git_dirty", "end_utc")
"""Read from each run's ``provenance.json`` beside the table's own ``wall_s``, ``host`` and ``start_utc``."""

DERIVED = ("seed", "drive", "target_accel_g", "mass_kg", "mass_ratio", "damping", "limit_force", "dt_rule", "variant")
"""Columns :func:`describe` computes from each run's configuration (never stored, always derived)."""


class DirectoryStore:
    """The configurations and extracts of runs read from their run directories."""

    def __init__(self) -> None:
        self.run_dirs: dict[str, Path] = {}
        self.configs: dict[str, RunConfig] = {}
        self.requested: set[tuple[str, str]] = set()
        """(kind, key) of every extract asked for: what a bundle must hold to draw the same report."""

    def add(self, key: str, run_dir: Path, config: RunConfig) -> None:
        self.run_dirs[key] = run_dir
        self.configs[key] = config

    def config(self, key: str) -> RunConfig:
        return self.configs[key]

    @functools.lru_cache(maxsize=64)
    def extract(self, kind: str, key: str):
        from pdsim.rundir.timeseries import TimeSeries
        from pdsim.studies.paper.extracts import EXTRACTS

        path = RunDir(self.run_dirs[key]).timeseries
        try:
            series = TimeSeries.load(path)
        except (OSError, ValueError, KeyError) as err:
            raise ReadError(path, f"cannot read the series this figure needs ({err}); its run directory "
                            "is absent or damaged (a results bundle holds the extracts: --from)") from err
        found = EXTRACTS[kind][0](series, self.configs[key])
        # only what was found: a bundle written from this store holds every extract it records
        self.requested.add((kind, key))
        return found


@dataclass(frozen=True)
class Study:
    runs: pd.DataFrame
    """One row per complete, valid run: the campaign table's columns plus ``source``, ``variant``, the
    knobs of the sensitivity study (:data:`DERIVED`) and the runs' provenance (:data:`PROVENANCE`)."""
    sources: tuple[Source, ...]
    store: object = None
    """Where the runs' configurations and extracts come from: a :class:`DirectoryStore` or a bundle's
    (:class:`pdsim.studies.paper.bundle.BundleStore`); both have ``config(key)`` and ``extract(kind, key)``."""

    def points(self) -> pd.DataFrame:
        """One row per state point (:data:`POINT_KEYS`): seed means with their errors."""
        return pooled(self.runs)

    def paper_part(self) -> "Study":
        """The runs of the paper's figures and claims: every source but those of :data:`OWN_SECTION`."""
        return Study(self.runs[~self.runs["source"].isin(OWN_SECTION)], self.sources, self.store)

    def baseline(self) -> "Study":
        """The runs of the paper's own model (empty variant)."""
        return Study(self.runs[self.runs["variant"] == ""], self.sources, self.store)

    def of_campaign(self, name: str) -> pd.DataFrame:
        """The runs campaign ``name`` holds: those under its name and those it shares with a campaign read
        before it (one run, one row, under the first; :data:`ALSO_IN` names the others)."""
        runs = self.runs
        mine = runs["source"] == name
        if ALSO_IN in runs:
            mine |= runs[ALSO_IN].map(lambda also: isinstance(also, str) and name in also.split(", "))
        return runs[mine]

    def where(self, **equal) -> "Study":
        rows = self.runs
        for name, value in equal.items():
            rows = rows[np.isclose(rows[name], value)] if isinstance(value, float) else rows[rows[name] == value]
        return Study(rows, self.sources, self.store)

    def config(self, run) -> RunConfig:
        """The configuration of ``run`` (a row of :attr:`runs`)."""
        return self.store.config(run["key"])

    def extract(self, kind: str, run):
        """An extract (:mod:`.extracts`) of ``run``'s series, e.g. ``'landing'``."""
        return self.store.extract(kind, run["key"])


def load(paths: list[Path], *, tables: Path | None = None, run_programs: bool = False) -> Study:
    """Read every source; raises :class:`ReadError` naming the source that cannot be read.

    ``tables``: a directory of tables ``campaign collect`` wrote (``<campaign>.csv``), standing in for
    the runs of a campaign file whose run directories are gone (their configurations come from the
    campaign's plan, matched by key). ``run_programs``: let the plan ask the engines their versions
    (a campaign's own author writing a bundle), else recorded versions stand in (:func:`plan`).
    """
    frames, sources, store = [], [], DirectoryStore()
    for path in map(Path, paths):
        frame, source, configs = _read_source(path, tables, run_programs)
        frames.append(_complete_runs(frame, source, configs, store))
        sources.append(source)
    runs = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    if not runs.empty:
        runs = one_row_per_run(runs)
    if runs.empty:
        raise ReadError(Path(paths[0]) if paths else Path("."), "no complete, valid run in the given campaigns (if "
                        "their run directories are not on this machine, the shipped results bundle holds the "
                        "report's runs: pdsim report --from docs/results/bundle)")
    return Study(runs, tuple(sources), store)


class CombinedStore:
    """The stores of two studies read as one (a results bundle grown by campaigns): a run's
    configuration and extracts come from the store that holds it; every extract asked for is recorded,
    as :class:`DirectoryStore` does, so that a bundle written from the pair holds what its report read."""

    def __init__(self, first, second) -> None:
        self.stores = (first, second)
        self.requested: set[tuple[str, str]] = set()

    def _holder(self, key: str):
        return next((s for s in self.stores if key in s.configs), self.stores[0])

    def config(self, key: str) -> RunConfig:
        return self._holder(key).config(key)

    def extract(self, kind: str, key: str):
        """From the first store holding the run that has the extract: a bundle's run whose series a
        campaign has run again (same key) gains the extracts the bundle was written without."""
        holders = [s for s in self.stores if key in s.configs] or [self.stores[0]]
        for store in holders[:-1]:
            try:
                found = store.extract(kind, key)
            except ReadError:
                continue
            self.requested.add((kind, key))
            return found
        found = holders[-1].extract(kind, key)
        self.requested.add((kind, key))
        return found


def combine(first: Study, second: Study) -> Study:
    """``first`` (a results bundle) with the runs of ``second`` (campaigns) added: a run in both is one run,
    under ``first``'s campaign (:func:`one_row_per_run`); a campaign in both keeps ``first``'s description."""
    names = {s.name for s in first.sources}
    runs = pd.concat([first.runs.drop(columns=[ALSO_IN], errors="ignore"),
                      second.runs.drop(columns=[ALSO_IN], errors="ignore")], ignore_index=True)
    return Study(one_row_per_run(runs), first.sources + tuple(s for s in second.sources if s.name not in names),
                 CombinedStore(first.store, second.store))


def one_row_per_run(runs: pd.DataFrame) -> pd.DataFrame:
    """The same run (same key: same configuration, engine and model) in two campaigns is one run, not
    two seeds: one row, under the first campaign; it stays a run of both (:data:`ALSO_IN`,
    :meth:`Study.of_campaign`: the factorial's cell and the corner that reran it), in whatever order
    the campaigns are given."""
    holders = runs.groupby("key", sort=False)["source"].agg(list)
    runs = runs.drop_duplicates("key", ignore_index=True)
    runs[ALSO_IN] = [", ".join(s for s in holders[key] if s != source)
                     for key, source in zip(runs["key"], runs["source"])]
    return runs


def _read_source(path: Path, tables: Path | None, run_programs: bool):
    """(rows, source, (configuration, engine version) by key from the campaign's plan; None where they are
    read from the run directories)."""
    if not path.exists():
        raise ReadError(path, "no such file")
    if path.suffix == ".toml":
        from pdsim.campaign import spec
        from pdsim.campaign.runner import plan, survey
        from pdsim.campaign.table import table

        campaign, points = spec.load(path)
        if campaign.ensemble is not None:
            from pdsim.campaign import ensembles

            # every seed the finished runs' decisions asked for, not only the first ones
            planned = ensembles.grown(campaign, run_programs=run_programs)
        else:
            planned = plan(campaign, points, run_programs=run_programs)  # inspecting: by default runs no program
        frame = table(planned, survey(planned))
        source = Source(path.stem, campaign.description, campaign.runs_dir, campaign.ensemble)
        if tables is not None:
            frame = _fill_from_table(frame, tables / f"{path.stem}.csv")
        return frame, source, {p.key: (p.point.config, p.state["engine_version"]) for p in planned}
    return _read_table(path), Source(path.stem, path.stem, path.parent / "runs"), None


def _read_table(path: Path) -> pd.DataFrame:
    from pdsim import files
    from pdsim.errors import DamagedFile

    try:
        files.check_regular(path)  # a FIFO would wait for a writer forever
    except DamagedFile as err:
        raise ReadError(path, f"not a campaign table: {err.reason}") from None
    try:
        frame = (pd.read_parquet(path) if path.suffix == ".parquet"
                 else pd.read_csv(path, low_memory=False))
    except (OSError, ValueError) as err:
        raise ReadError(path, f"not a campaign table ({err})") from err
    missing = {"key", "status", "valid", "confinement", "frequency_hz"} - set(frame.columns)
    if missing:
        raise ReadError(path, f"not a campaign table, no column(s) {', '.join(sorted(missing))}")
    return frame


def _fill_from_table(frame: pd.DataFrame, path: Path) -> pd.DataFrame:
    """The campaign's runs, those without a complete run directory taken from its collected table
    when the table holds them complete under the same key (same configuration, engine and model)."""
    if not path.exists():
        return frame
    recorded = _read_table(path)
    if "row" in recorded.columns:
        recorded = recorded[recorded["row"] == "run"]
    recorded = recorded[recorded["status"] == "complete"]
    recorded = recorded.set_index("key")
    rows = frame.to_dict("records")
    for i, row in enumerate(rows):
        if row.get("row", "run") == "run" and row["status"] != "complete" and row["key"] in recorded.index:
            taken = recorded.loc[row["key"]].to_dict()
            rows[i] = {**row, **{k: v for k, v in taken.items() if k in row}, "key": row["key"],
                       "record": f"table {path.name}"}
    return pd.DataFrame(rows)


def _complete_runs(frame: pd.DataFrame, source: Source, configs: dict | None, store: DirectoryStore) -> pd.DataFrame:
    rows = frame[frame["row"] == "run"] if "row" in frame.columns else frame
    complete = rows[rows["status"] == "complete"]
    valid = complete["valid"].astype(bool).to_numpy()
    rows = complete[valid].copy()
    if rows.empty:
        return rows
    keys = list(complete["key"])
    all_dirs = [source.runs_dir / str(key) for key in keys]
    all_found = [configs[key][0] if configs is not None else load_config(d) for key, d in zip(keys, all_dirs)]
    # every complete run lends its series to the store, the invalid too: a bundle's run, valid when it was
    # written, that today's checks call invalid when run again (docs/validation.md, Run health) is the
    # same run, and its extracts are its own
    for key, run_dir, config in zip(keys, all_dirs, all_found):
        store.add(key, run_dir, config)
    run_dirs = [d for d, ok in zip(all_dirs, valid) if ok]
    found = [c for c, ok in zip(all_found, valid) if ok]
    rows["source"] = source.name
    if "record" not in rows.columns:
        rows["record"] = "run directory"
    rows["record"] = rows["record"].fillna("run directory")
    provenance = [_provenance(d) for d in run_dirs]
    for name in PROVENANCE:
        rows[name] = [p.get(name) for p in provenance]
    if configs is not None:
        # the key holds the engine's version: the plan's is the run's, with or without its directory
        rows["engine_version"] = [configs[key][1] or v for key, v in zip(rows["key"], rows["engine_version"])]
    return describe(rows, found)


def _provenance(run_dir: Path) -> dict:
    try:
        return json.loads((run_dir / "provenance.json").read_text())
    except (OSError, ValueError):
        return {}


def describe(rows: pd.DataFrame, configs: list[RunConfig]) -> pd.DataFrame:
    """``rows`` with the columns of :data:`DERIVED`, computed from each run's configuration."""
    rows = rows.copy()
    rows["seed"] = [c.seed for c in configs]
    rows["drive"] = [c.drive for c in configs]
    rows["target_accel_g"] = [drive.target_accel_g(c) for c in configs]
    rows["mass_kg"] = [c.primary.mass_kg for c in configs]
    rows["mass_ratio"] = rows["mp_kg"].to_numpy(float) / rows["mass_kg"].to_numpy(float)
    rows["damping"] = [c.damping for c in configs]
    rows["limit_force"] = [c.limit_force for c in configs]
    rows["dt_rule"] = [str(c.dt) for c in configs]
    rows["variant"] = [variant(c) for c in configs]
    return rows


def variant(config: RunConfig) -> str:
    """How ``config`` departs from the paper's model, e.g. ``'particles 30, kinematic'``; '' if not."""
    conf = CONFINEMENTS[config.confinement]
    parts = []
    if config.n_particles != conf.particles:
        parts.append(f"particles {config.n_particles}")
    if not math.isclose(config.damping, conf.damping_factor):
        parts.append(f"damping x{config.damping:g}")
    if config.drive != "coupled":
        parts.append(config.drive)
    if config.limit_force:
        parts.append("limit_force")
    if str(config.dt) != "auto":
        parts.append(f"dt {config.dt}")
    primary = config.primary
    if (primary.mass_kg, primary.stiffness_N_m, primary.damping_N_s_m) != (
            _DEFAULT_PRIMARY.mass_kg, _DEFAULT_PRIMARY.stiffness_N_m, _DEFAULT_PRIMARY.damping_N_s_m):
        parts.append(f"M {primary.mass_kg:g} kg")
    material = config.material
    for name, label in _MATERIAL_LABELS.items():
        if not math.isclose(getattr(material, name), getattr(_DEFAULT_MATERIAL, name)):
            parts.append(f"{label} {getattr(material, name):g}")
    if config.box_m is not None and not all(math.isclose(a, b) for a, b in zip(config.box_m, _confinement_box(config))):
        parts.append("box {:g} x {:g} mm".format(*(1e3 * w for w in config.box_m)))
    return ", ".join(parts)


def knob(label: str) -> str:
    """The model choice a :func:`variant` label changes ('particles 30' -> 'particles'); 'paper' for ''."""
    return label.split(" ")[0].rstrip(",") if label else "paper"


_MATERIAL_LABELS = {"radius_m": "radius_m", "density_kg_m3": "density", "youngs_modulus_pa": "E",
                    "poisson_ratio": "nu", "friction": "mu", "gamma_n": "gamma_n", "gamma_s": "gamma_s"}
"""Material fields a variant names when they differ from Table 1's (other grains: not the paper's model)."""


def _confinement_box(config: RunConfig) -> tuple[float, float]:
    """The confinement's own box for ``config``'s spheres (what ``box_m`` replaces)."""
    return config.replace(box_m=None).box_size_m


def distinct_seeds(runs: pd.DataFrame, by=()) -> pd.DataFrame:
    """The runs, one per seed of each state point (``by``). One seed is one packing: the same seed run
    again at another length (two campaigns) is not a second independent sample of it; its longest run
    is kept. Sorted longest first."""
    return runs.sort_values(["n_periods", "key"], ascending=[False, True]).drop_duplicates([*by, "seed"])


RECORD_FIELDS = ("seed", "valid", "converged", "equilibration_period", "transient_periods", "n_periods",
                 "mass_ratio", "source", *(c for name in QUANTITIES for c in (name, f"{name}_err")))
"""What the pooling rule (:func:`pdsim.analysis.ensemble.pooled_runs`), the pool and :func:`pooled` read of a run."""


def seed_groups(runs: pd.DataFrame, by=POINT_KEYS):
    """Per state point (``by``), in the order of its key: the key, the row labels of its distinct seeds
    (:func:`distinct_seeds`) and their :data:`RECORD_FIELDS` as dicts, in the same order. Sorted, grouped
    and turned into records once for all points: the report pools 3600 points, and frame by frame this
    cost most of a minute."""
    if runs.empty:
        return
    distinct = distinct_seeds(runs, by)
    records = distinct[[c for c in RECORD_FIELDS if c in distinct.columns]].to_dict("records")
    keys = list(distinct[list(by)].itertuples(index=False, name=None))
    codes = distinct.groupby(list(by), sort=True, dropna=False).ngroup().to_numpy()
    order = np.argsort(codes, kind="stable")
    for positions in np.split(order, np.flatnonzero(np.diff(codes[order])) + 1):
        yield keys[positions[0]], distinct.index[positions], [records[i] for i in positions]


def pooled(runs: pd.DataFrame) -> pd.DataFrame:
    """Seed means of :data:`QUANTITIES` per state point by the one pooling rule
    (:func:`pdsim.analysis.pooling.point`), with ``*_err`` and ``seeds`` (distinct seeds: of one seed run in
    several campaigns, the longest run)."""
    out = []
    for key, _, records in seed_groups(runs):
        row = dict(zip(POINT_KEYS, key))
        row["seeds"] = len(records)
        # pandas' mean, as the frames' own: a value missing from one seed does not blank the point
        row["mass_ratio"] = float(pd.Series([r["mass_ratio"] for r in records], dtype=float).mean())
        row["n_periods"] = float(pd.Series([r["n_periods"] for r in records], dtype=float).mean())
        row["sources"] = ", ".join(sorted({r["source"] for r in records}))
        pooled_records = pooling.point(records, QUANTITIES)  # the one pooling rule
        for name in QUANTITIES:
            p = pooled_records.get(name)
            row[name] = p.mean if p else float("nan")
            row[f"{name}_err"] = p.error if p else float("nan")  # the seed spread's alone where runs carry no errors
        out.append(row)
    columns = [*POINT_KEYS, "seeds", "mass_ratio", "n_periods", "sources",
               *(c for name in QUANTITIES for c in (name, f"{name}_err"))]
    frame = pd.DataFrame(out, columns=columns)
    return frame.sort_values(["confinement", "frequency_hz", "engine", "variant", "measured_accel_g"],
                             ignore_index=True)
