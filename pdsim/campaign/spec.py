"""Campaign files: a base configuration plus sweep axes, read as TOML (pdsim.files), checked before any run.

    description = "what this campaign is for"      # optional
    output = "fig2.out"                             # optional; relative to this file
    [base]                                          # any RunConfig field, by its RunConfig name
    confinement = "q1d"
    frequency_hz = 160
    dt = "paper"
    [base.material]                                 # nested: Material / PrimarySystem fields
    friction = 0.3
    [sweep]                                         # a list of values for any field ...
    confinement = ["1d", "q1d", "q2d", "3d"]
    accel_g = {start = 1.5, stop = 13, count = 16, spacing = "log"}   # ... or a range (float fields)
    seeds = 4                                       # ... 4 replicas of every point (seeds 1-4)
    [sweep.material]
    friction = [0.1, 0.3]
    [liggghts]                                      # optional: an engine's profile, by engine name
    launcher = "mpirun -np 2"
    [slurm]                                         # optional: the Slurm executor's options
    partition = "short"                             # (pdsim.campaign.slurm_options)

The runs are the Cartesian product of the axes, in file order (the first axis
varies slowest). Without ``output`` the campaign's directory is
``<dir of the file>/<file stem>.out``. The same ``[base]`` table, without
the ``base.`` prefix, is what ``pdsim run --config FILE`` reads.

The values are judged by the one schema (:mod:`pdsim.model.schema`, RunConfig's
pydantic model): :func:`read` checks the file's structure and that every key
names a field; :func:`expand` builds every RunConfig and refuses duplicates.
Both name the file, the key as written (``base.material.radius_m``,
``sweep.accel_g``) and the reason.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pdsim import engines
from pdsim.model import schema
from pdsim.model.config import RunConfig, anchor_files
from pdsim.errors import ConfigError, TomlFileError, shorten
from pdsim import files
from pdsim.campaign.errors import CampaignError
from pdsim.campaign.keys import canonical_json, normalise

TOP_KEYS = ("description", "output", "base", "sweep", "slurm")
SEEDS = "seeds"
"""``[sweep] seeds = N``: N replicas of every point with consecutive seeds."""
RANGE_KEYS = ("start", "stop", "count", "spacing")
SPACINGS = ("linear", "log")
MAX_RUNS = 100_000
"""Most runs one campaign file may expand to: each is planned, keyed and surveyed on every command
(about a millisecond each), and no study of this damper needs more."""
RANGE_DIGITS = 12
"""Range values are rounded to this many significant digits, so a run's key does not
depend on the last bit of a particular numpy's linspace/geomspace."""

_NESTED = schema.nested_models(RunConfig)


@dataclass(frozen=True)
class Axis:
    name: str
    """The field swept, dotted for nested fields ('accel_g', 'material.friction')."""
    values: tuple


@dataclass(frozen=True)
class Campaign:
    path: Path
    output_dir: Path
    description: str
    base: dict
    """Checked base values; nested dataclass fields as dicts."""
    axes: tuple[Axis, ...]
    profiles: dict = field(default_factory=dict)
    """Engine name -> its profile table (e.g. ``{"liggghts": {"launcher": "mpirun -np 2"}}``)."""
    ensemble: object = None
    """``[sweep] seeds = "auto"``: the :class:`~pdsim.analysis.ensemble.Target` every state point's seeds
    must reach (``base.target_error`` on m/m_p); its runs are of fixed length, and the seed axis holds
    the first ``min_seeds`` (:mod:`pdsim.campaign.ensembles` adds the others)."""
    slurm: object = None
    """The ``[slurm]`` table, checked: :class:`~pdsim.campaign.slurm_options.SlurmOptions` (None without one);
    not part of any run's key."""

    @property
    def runs_dir(self) -> Path:
        return self.output_dir / "runs"

    @property
    def swept(self) -> tuple[str, ...]:
        return tuple(axis.name for axis in self.axes)


@dataclass(frozen=True)
class Point:
    """One run of a campaign: its configuration and its coordinates on the axes."""

    index: int
    config: RunConfig
    params: dict
    """Axis name -> value, in axis order."""

    @property
    def label(self) -> str:
        return _label(self.params)


def _label(params: dict) -> str:
    return " ".join(f"{name}={_short(value)}" for name, value in params.items()) or "base"


def _short(value) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


# -- reading -------------------------------------------------------------------


def read_toml(path: Path, what: str = "(file)") -> dict:
    """A TOML file as a dict (:func:`pdsim.files.read_toml`: a regular file, not too large, valid TOML);
    CampaignError naming the file if it cannot be read or parsed."""
    path = Path(path)
    try:
        return files.read_toml(path, TomlFileError)
    except TomlFileError as err:
        raise CampaignError(path, what, f"cannot read it: {err.reason}") from None


def read(path: Path) -> Campaign:
    """Parse and check the structure of a campaign file and that its keys are fields (no RunConfig yet)."""
    path = Path(path)
    data = read_toml(path)
    allowed = (*TOP_KEYS, *engines.names())
    for key in data:
        if key not in allowed:
            hint = "; RunConfig fields go under [base] or [sweep]" if key in RunConfig.model_fields else ""
            raise CampaignError(path, key, f"unknown key; allowed at the top level: {', '.join(allowed)}{hint}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise CampaignError(path, "description", f"must be a string, got {schema.type_name(description)}")
    output = data.get("output", f"{path.stem}.out")
    if not isinstance(output, str) or not output.strip():
        raise CampaignError(path, "output", "must be a non-empty string (a directory, relative to this file)")
    base = check_table(path, _table(path, data, "base"), "base.")
    sweep_table = _table(path, data, "sweep")
    axes = []
    target = _ensemble(path, sweep_table.get(SEEDS), base, sweep_table)
    if target is not None:
        # the target is the ensemble's: each seed is a run of fixed length
        base = {k: v for k, v in base.items() if k not in ("target_error", "max_periods")}
    for key, value in sweep_table.items():
        if key == SEEDS and target is not None:
            axes.append(_seeds_axis(path, target.min_seeds, base, sweep_table))
        elif key == SEEDS:
            axes.append(_seeds_axis(path, value, base, sweep_table))
        elif key in _NESTED:
            if not isinstance(value, dict):
                raise CampaignError(path, f"sweep.{key}", f"must be a table of {key} fields, got "
                                    f"{schema.type_name(value)}")
            for sub, values in value.items():
                axes.append(_axis(path, f"{key}.{sub}", values))
        else:
            axes.append(_axis(path, key, value))
    flat_base = {k: v for k, v in schema.flatten(base).items() if not (k == "seed" and SEEDS in sweep_table)}
    for axis in axes:
        if axis.name in flat_base:
            raise CampaignError(path, f"sweep.{axis.name}", "is also set in [base]; give it in one place")
    missing = [name for name, info in RunConfig.model_fields.items()
               if info.is_required() and name not in base and name not in {a.name for a in axes}]
    if missing:
        raise CampaignError(path, f"base.{missing[0]}", "is required (in [base] or as a [sweep] axis)")
    profiles = {name: _profile(path, name, data[name]) for name in engines.names() if name in data}
    slurm = _slurm(path, data["slurm"]) if "slurm" in data else None
    return Campaign(
        path=path.resolve(),
        output_dir=(path.resolve().parent / output).resolve(),
        description=description,
        base=base,
        axes=tuple(axes),
        profiles=profiles,
        ensemble=target,
        slurm=slurm,
    )


def _slurm(path: Path, table):
    from pdsim.campaign import slurm_options

    if not isinstance(table, dict):
        raise CampaignError(path, "slurm", f"must be a table ([slurm]), got {schema.type_name(table)}")
    try:
        return slurm_options.check(table)
    except ConfigError as err:
        raise CampaignError(path, err.parameter, err.reason) from None


def _ensemble(path: Path, value, base: dict, sweep: dict):
    """``seeds = "auto"`` or ``seeds = {auto = true, min = 4, max = 16}``: the ensemble target, else None."""
    where = f"sweep.{SEEDS}"
    if value == "auto":
        value = {"auto": True}
    if not isinstance(value, dict):
        return None
    for key in value:
        if key not in ("auto", "min", "max"):
            raise CampaignError(path, f"{where}.{key}", "unknown key; an adaptive ensemble takes auto, min, max")
    if value.get("auto", True) is not True:
        raise CampaignError(path, f"{where}.auto", "must be true (or give seeds = N)")
    if "target_error" in sweep:
        raise CampaignError(path, "sweep.target_error", "seeds = auto needs one target: give it in [base]")
    if "target_error" not in base:
        raise CampaignError(path, where, "auto needs base.target_error, the error of m/m_p every state point's "
                            "seeds must reach")
    from pdsim.analysis import ensemble

    try:
        return ensemble.Target(base["target_error"], min_seeds=value.get("min", ensemble.MIN_SEEDS),
                               max_seeds=value.get("max", ensemble.MAX_SEEDS))
    except ConfigError as err:
        name = {"min_seeds": "min", "max_seeds": "max"}.get(err.parameter)
        raise CampaignError(path, f"{where}.{name}" if name else "base.target_error", err.reason) from None


def check_table(path: Path, table: dict, prefix: str) -> dict:
    """A [base]-style table whose every key names a RunConfig field (values are judged later)."""
    for dotted in schema.flatten(table):
        _lookup(path, prefix + dotted, dotted)
    for name in _NESTED:
        if name in table and not isinstance(table[name], dict):
            raise CampaignError(path, prefix + name, f"must be a table of {name} fields, got "
                                f"{schema.type_name(table[name])}")
    return table


def _lookup(path: Path, where: str, dotted: str):
    try:
        return schema.lookup(RunConfig, dotted)
    except ConfigError as err:
        raise CampaignError(path, where, err.reason) from None


def _profile(path: Path, name: str, table) -> dict:
    if not isinstance(table, dict):
        raise CampaignError(path, name, f"must be a table (the {name} engine's profile), got "
                            f"{schema.type_name(table)}")
    for key, value in table.items():
        if not isinstance(value, str):
            raise CampaignError(path, f"{name}.{key}", f"must be a string, got {schema.type_name(value)}")
    try:
        engines.get(name, **table)
    except TypeError as err:
        raise CampaignError(path, name, f"not a profile of the {name} engine ({err})") from None
    except ConfigError as err:
        raise CampaignError(path, f"{name}.{err.parameter}", err.reason) from None
    return dict(table)


def _table(path: Path, data: dict, key: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise CampaignError(path, key, f"must be a table ([{key}]), got {schema.type_name(value)}")
    return value


def _axis(path: Path, name: str, spec) -> Axis:
    where = f"sweep.{name}"
    info = _lookup(path, where, name)
    if isinstance(spec, dict):
        if not schema.takes_float(info):
            raise CampaignError(path, where, "a {start, stop, count, spacing} range needs a numeric parameter")
        return Axis(name, _range(path, where, spec))
    if not isinstance(spec, list):
        raise CampaignError(path, where, f"a sweep axis must be a list of values or a range table, got "
                            f"{schema.type_name(spec)}")
    if not spec:
        raise CampaignError(path, where, "an empty list would give no runs")
    # a list value of a list-valued field (box_m) is kept as a tuple, so the point stays hashable
    return Axis(name, tuple(tuple(v) if isinstance(v, list) else v for v in spec))


def _seeds_axis(path: Path, count, base: dict, sweep: dict) -> Axis:
    """``seeds = N``: N independent replicas of every point, seeds base.seed, base.seed + 1, ..."""
    where = f"sweep.{SEEDS}"
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise CampaignError(path, where, f"must be a whole number >= 1 (replicas per point), got {count!r}")
    if count > MAX_RUNS:  # before the seeds are listed
        raise CampaignError(path, where, f"{count:,} seeds are more than the {MAX_RUNS:,} runs a campaign may have")
    if "seed" in sweep:
        raise CampaignError(path, where, "give either seeds = N or a list of seed values, not both")
    first = base.get("seed", RunConfig.model_fields["seed"].default)
    if isinstance(first, bool) or not isinstance(first, int):
        raise CampaignError(path, "base.seed", f"must be a whole number, got {first!r}")
    return Axis("seed", tuple(range(first, first + count)))


def _range(path: Path, where: str, spec: dict) -> tuple:
    for key in spec:
        if key not in RANGE_KEYS:
            raise CampaignError(path, f"{where}.{key}", f"unknown range key; allowed: {', '.join(RANGE_KEYS)}")
    for key in ("start", "stop", "count"):
        if key not in spec:
            raise CampaignError(path, f"{where}.{key}", "missing (a range needs start, stop and count)")
    count = spec["count"]
    ends = []
    for key in ("start", "stop"):
        value = spec[key]
        try:
            # as a float: numpy makes an integer beyond 64 bits an array of objects it cannot space
            ends.append(float(value) if _is_number(value) else math.nan)
        except OverflowError:
            ends.append(math.nan)
        if not math.isfinite(ends[-1]):
            raise CampaignError(path, f"{where}.{key}", f"must be a finite number, got {shorten(repr(value))}")
    start, stop = ends
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise CampaignError(path, f"{where}.count", f"must be a whole number >= 1, got {count!r}")
    if count > MAX_RUNS:  # before its values are made: 10^9 of them are 7.45 GiB
        raise CampaignError(path, f"{where}.count", f"{count:,} values are more than the {MAX_RUNS:,} runs a "
                            "campaign may have")
    spacing = spec.get("spacing", "linear")
    if spacing not in SPACINGS:
        raise CampaignError(path, f"{where}.spacing", f"must be one of {', '.join(SPACINGS)}, got {spacing!r}")
    if spacing == "log":
        if start <= 0 or stop <= 0:
            raise CampaignError(path, where, f"log spacing needs start and stop > 0, got {start!r}, {stop!r}")
        values = np.geomspace(start, stop, count)
    else:
        values = np.linspace(start, stop, count)
    return tuple(float(f"{v:.{RANGE_DIGITS}g}") for v in values)


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


# -- building the runs ---------------------------------------------------------


def state_label(params: dict) -> str:
    """A run's state point within its campaign: its coordinates but the seed."""
    return _label({k: v for k, v in params.items() if k != "seed"})


def expand(campaign: Campaign, seeds: dict[str, int] | None = None) -> list[Point]:
    """Every run of the campaign as a validated RunConfig; nothing runs if any is refused.

    ``seeds`` (an adaptive ensemble's): state point (:func:`state_label`) -> how many seeds it has now,
    beyond the first ``min_seeds``; the added runs come after the others, so no run's index moves."""
    names = campaign.swept
    count = math.prod(len(axis.values) for axis in campaign.axes)
    if count > MAX_RUNS:
        raise CampaignError(campaign.path, "sweep", f"expands to {count:,} runs, more than {MAX_RUNS:,}; "
                            "split the study into several campaign files")
    combos = list(itertools.product(*(axis.values for axis in campaign.axes)))
    if seeds and campaign.ensemble is not None:
        seed_axis = names.index("seed")
        first = campaign.axes[seed_axis].values[0]
        base_combos = [c for c in combos if c[seed_axis] == first]
        for combo in base_combos:
            have = len(campaign.axes[seed_axis].values)
            wanted = seeds.get(state_label(dict(zip(names, combo))), have)
            combos += [combo[:seed_axis] + (first + k,) + combo[seed_axis + 1:] for k in range(have, wanted)]
    points, seen = [], {}
    for index, combo in enumerate(combos):
        params = dict(zip(names, combo))
        label = _label(params)
        config = build(campaign, params, f"run {index + 1} of {len(combos)}: {label}")
        identity = canonical_json(normalise(config.to_dict()))
        if identity in seen:
            raise CampaignError(
                campaign.path, "sweep",
                f"runs {seen[identity] + 1} and {index + 1} are the same run after normalisation "
                f"({label}); remove the duplicate value",
            )
        seen[identity] = index
        points.append(Point(index=index, config=config, params=params))
    return points


def load(path: Path) -> tuple[Campaign, list[Point]]:
    campaign = read(path)
    return campaign, expand(campaign)


def build(campaign: Campaign, params: dict, where: str) -> RunConfig:
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in campaign.base.items()}
    for name, value in params.items():
        schema.set_dotted(data, name, list(value) if isinstance(value, tuple) else value)
    anchor_files(data, campaign.path.parent)  # a file a campaign names is relative to it
    try:
        config = RunConfig(**data)
        engines.check_supported(config)
        return config
    except ConfigError as err:
        key = _toml_key(err.parameter, campaign)
        raise CampaignError(campaign.path, key, f"{err.reason} ({where})") from err


def _toml_key(parameter: str, campaign: Campaign) -> str:
    """The campaign key behind a RunConfig error: ``sweep.<field>`` if swept, else ``base.<field>``."""
    return "/".join(("sweep." if part in campaign.swept else "base.") + part for part in parameter.split("/"))
