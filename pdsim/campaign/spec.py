"""Campaign files: a base configuration plus sweep axes, read with tomllib, checked before any run.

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
    [sweep.material]
    friction = [0.1, 0.3]

The runs are the Cartesian product of the axes, in file order (the first axis
varies slowest). Without ``output`` the campaign's directory is
``<dir of the file>/<file stem>.out``.

Checking happens in two steps: :func:`read` checks the file's structure and
the type of every value against RunConfig's own field types; :func:`expand`
builds every RunConfig (so RunConfig's own validation judges the values) and
refuses duplicates. Both name the file, the key and the reason.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import tomllib
import types
import typing
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import RunConfig
from ..errors import ConfigError
from .errors import CampaignError
from .keys import canonical_json, normalise

TOP_KEYS = ("description", "output", "base", "sweep")
RANGE_KEYS = ("start", "stop", "count", "spacing")
SPACINGS = ("linear", "log")
RANGE_DIGITS = 12
"""Range values are rounded to this many significant digits, so a run's key does not
depend on the last bit of a particular numpy's linspace/geomspace."""

_FIELDS = {f.name: f for f in dataclasses.fields(RunConfig)}
_HINTS = typing.get_type_hints(RunConfig)
_NESTED = {name: hint for name, hint in _HINTS.items() if dataclasses.is_dataclass(hint)}
"""Fields that are dataclasses themselves (material, primary): TOML tables of their fields."""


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


def read(path: Path) -> Campaign:
    """Parse and check the structure and types of a campaign file (no RunConfig built yet)."""
    path = Path(path)
    try:
        with open(path, "rb") as handle:
            data = tomllib.load(handle)
    except OSError as err:
        raise CampaignError(path, "(file)", f"cannot read it ({err.strerror or err})") from err
    except tomllib.TOMLDecodeError as err:
        raise CampaignError(path, "(file)", f"not valid TOML ({err})") from err
    for key in data:
        if key not in TOP_KEYS:
            hint = f"; RunConfig fields go under [base] or [sweep]" if key in _FIELDS else ""
            raise CampaignError(path, key, f"unknown key; allowed at the top level: {', '.join(TOP_KEYS)}{hint}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise CampaignError(path, "description", f"must be a string, got {_toml_type(description)}")
    output = data.get("output", f"{path.stem}.out")
    if not isinstance(output, str) or not output.strip():
        raise CampaignError(path, "output", "must be a non-empty string (a directory, relative to this file)")
    base_table = _table(path, data, "base")
    sweep_table = _table(path, data, "sweep")

    base = {}
    for key, value in base_table.items():
        base[key] = _check_field(path, f"base.{key}", key, value)
    axes = []
    for key, value in sweep_table.items():
        if key in _NESTED:
            if not isinstance(value, dict):
                raise CampaignError(path, f"sweep.{key}", f"must be a table of {key} fields, got {_toml_type(value)}")
            for sub, values in value.items():
                axes.append(_axis(path, f"{key}.{sub}", values))
        else:
            axes.append(_axis(path, key, value))
    for axis in axes:
        head, _, sub = axis.name.partition(".")
        if (sub and sub in base.get(head, {})) or (not sub and head in base):
            raise CampaignError(path, f"sweep.{axis.name}", "is also set in [base]; give it in one place")
    missing = [
        name for name, f in _FIELDS.items()
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        and name not in base and name not in {a.name for a in axes}
    ]
    if missing:
        raise CampaignError(path, f"base.{missing[0]}", "is required (in [base] or as a [sweep] axis)")
    return Campaign(
        path=path.resolve(),
        output_dir=(path.resolve().parent / output).resolve(),
        description=description,
        base=base,
        axes=tuple(axes),
    )


def _table(path: Path, data: dict, key: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise CampaignError(path, key, f"must be a table ([{key}]), got {_toml_type(value)}")
    return value


def _axis(path: Path, name: str, spec) -> Axis:
    where = f"sweep.{name}"
    if isinstance(spec, dict):
        hint = _field_hint(path, where, name)
        if float not in _options(hint):
            raise CampaignError(path, where, "a {start, stop, count, spacing} range needs a numeric parameter")
        return Axis(name, _range(path, where, spec))
    if not isinstance(spec, list):
        raise CampaignError(path, where, f"a sweep axis must be a list of values or a range table, got {_toml_type(spec)}")
    if not spec:
        raise CampaignError(path, where, "an empty list would give no runs")
    values = tuple(_check_dotted(path, f"{where}[{i}]", name, value) for i, value in enumerate(spec))
    return Axis(name, values)


def _range(path: Path, where: str, spec: dict) -> tuple:
    for key in spec:
        if key not in RANGE_KEYS:
            raise CampaignError(path, f"{where}.{key}", f"unknown range key; allowed: {', '.join(RANGE_KEYS)}")
    for key in ("start", "stop", "count"):
        if key not in spec:
            raise CampaignError(path, f"{where}.{key}", "missing (a range needs start, stop and count)")
    start, stop, count = spec["start"], spec["stop"], spec["count"]
    for key, value in (("start", start), ("stop", stop)):
        if not _is_number(value) or not math.isfinite(value):
            raise CampaignError(path, f"{where}.{key}", f"must be a finite number, got {value!r}")
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise CampaignError(path, f"{where}.count", f"must be a whole number >= 1, got {count!r}")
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


# -- type checks against RunConfig's field types -------------------------------


def _field_hint(path: Path, where: str, name: str):
    head, _, sub = name.partition(".")
    if head not in _HINTS:
        near = [name for name in _HINTS if name.startswith(head + "_")]
        hint = f"did you mean {near[0]!r} (units are in the names)? " if near else ""
        raise CampaignError(path, where, f"unknown parameter {head!r}; {hint}known: {', '.join(_HINTS)}")
    if not sub:
        return _HINTS[head]
    if head not in _NESTED:
        raise CampaignError(path, where, f"{head!r} has no fields")
    hints = typing.get_type_hints(_NESTED[head])
    if sub not in hints:
        raise CampaignError(path, where, f"unknown {head} field {sub!r}; known: {', '.join(hints)}")
    return hints[sub]


def _check_dotted(path: Path, where: str, name: str, value):
    return _check_value(path, where, _field_hint(path, where, name), value)


def _check_field(path: Path, where: str, name: str, value):
    hint = _field_hint(path, where, name)
    if name in _NESTED:
        if not isinstance(value, dict):
            raise CampaignError(path, where, f"must be a table of {name} fields, got {_toml_type(value)}")
        return {sub: _check_dotted(path, f"{where}.{sub}", f"{name}.{sub}", v) for sub, v in value.items()}
    return _check_value(path, where, hint, value)


def _options(hint) -> tuple:
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        return tuple(o for o in typing.get_args(hint) if o is not type(None))
    return (hint,)


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_value(path: Path, where: str, hint, value):
    """The value if it has one of the hint's types (TOML has no null: optional fields are left out)."""
    options = _options(hint)
    for option in options:
        if option is bool and isinstance(value, bool):
            return value
        if option in (int, float) and _is_number(value):
            return value  # whole-number and range checks are RunConfig's
        if option is str and isinstance(value, str):
            return value
        if typing.get_origin(option) is tuple and isinstance(value, list):
            size = len(typing.get_args(option))
            if len(value) != size or not all(_is_number(v) for v in value):
                raise CampaignError(path, where, f"must be a list of {size} numbers, got {value!r}")
            return tuple(value)
    wanted = " or ".join(_describe(o) for o in options)
    raise CampaignError(path, where, f"must be {wanted}, got {_toml_type(value)} {value!r}")


def _describe(option) -> str:
    if typing.get_origin(option) is tuple:
        return f"a list of {len(typing.get_args(option))} numbers"
    return {bool: "true or false", int: "a whole number", float: "a number", str: "a string"}.get(
        option, getattr(option, "__name__", str(option))
    )


def _toml_type(value) -> str:
    for kind, name in ((bool, "a boolean"), (int, "an integer"), (float, "a float"), (str, "a string"),
                       (list, "a list"), (dict, "a table")):
        if isinstance(value, kind):
            return name
    return type(value).__name__


# -- building the runs ---------------------------------------------------------


def expand(campaign: Campaign) -> list[Point]:
    """Every run of the campaign as a validated RunConfig; nothing runs if any is refused."""
    names = campaign.swept
    combos = list(itertools.product(*(axis.values for axis in campaign.axes)))
    points, seen = [], {}
    for index, combo in enumerate(combos):
        params = dict(zip(names, combo))
        label = _label(params)
        config = _build(campaign, params, f"run {index + 1} of {len(combos)}: {label}")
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


def _build(campaign: Campaign, params: dict, where: str) -> RunConfig:
    kwargs = {k: (dict(v) if k in _NESTED else v) for k, v in campaign.base.items()}
    for name, value in params.items():
        head, _, sub = name.partition(".")
        if sub:
            kwargs.setdefault(head, {})[sub] = value
        else:
            kwargs[head] = value
    for name, cls in _NESTED.items():
        if name in kwargs:
            kwargs[name] = cls(**kwargs[name])
    try:
        return RunConfig(**kwargs)
    except ConfigError as err:
        key = _toml_key(err.parameter, campaign)
        raise CampaignError(campaign.path, key, f"{err.reason} ({where})") from err
    except (ValueError, ArithmeticError, TypeError) as err:
        raise CampaignError(campaign.path, "base/sweep", f"{err} ({where})") from err


def _toml_key(parameter: str, campaign: Campaign) -> str:
    """The campaign key behind a RunConfig error (its parameter names are the CLI's: 'frequency')."""
    keys = []
    for part in parameter.split("/"):
        name = part if part in _FIELDS else next((f for f in _FIELDS if f.startswith(part + "_")), part)
        keys.append(("sweep." if name in campaign.swept else "base.") + name)
    return "/".join(keys)
