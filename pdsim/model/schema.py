"""The one schema behind RunConfig, campaign files and the command line.

Every configuration class derives from :class:`Schema`: a frozen pydantic
model that forbids unknown fields, takes no type coercion (a TOML string
``"0.3"`` is not a number) and refuses non-finite numbers. Validation errors
come out as one :class:`~pdsim.errors.ConfigError` naming the field by its
dotted path (``material.radius_m``), which each front end then spells the
way its user wrote it (``base.material.radius_m``, ``--set
material.radius_m``, ``--frequency``).

Why pydantic: the field constraints (``gt=0``, ranges), their descriptions
and the error locations of nested tables come from one declaration, so the
TOML checker and the CLI no longer keep their own copies of the types.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

import pydantic
from pydantic import BeforeValidator, ConfigDict, Field

from pdsim.errors import ConfigError, shorten


def _whole(value):
    """Whole-number floats are integers (state points store every number as a float)."""
    if isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _pair(value):
    """A TOML or JSON list of two numbers is the tuple the field holds."""
    if isinstance(value, list):
        return tuple(value)
    return value


Count = Annotated[int, BeforeValidator(_whole), Field(ge=1)]
"""A whole number >= 1."""
CountOrZero = Annotated[int, BeforeValidator(_whole), Field(ge=0)]
"""A whole number >= 0."""
Pair = Annotated[tuple[float, float], BeforeValidator(_pair)]


def flag(name: str) -> dict:
    """Field metadata: the command line's short flag for this field (``--frequency``)."""
    return {"flag": name}


def added_later() -> dict:
    """Field metadata: a field added after runs were keyed. A run's state (and so its key,
    :mod:`pdsim.campaign.keys`) holds it only when it differs from its default, so every run made
    before it existed keeps its key."""
    return {"added_later": True}


class Schema(pydantic.BaseModel):
    """Frozen, strict, closed: what every configuration class is."""

    model_config = ConfigDict(frozen=True, extra="forbid", strict=True, allow_inf_nan=False,
                              validate_default=True)

    def __init__(self, *args: Any, **data: Any):
        fields = list(type(self).model_fields)
        if len(args) > len(fields):
            raise TypeError(f"{type(self).__name__} takes at most {len(fields)} positional arguments")
        for name, value in zip(fields, args):
            if name in data:
                raise TypeError(f"{type(self).__name__} got {name!r} twice")
            data[name] = value
        try:
            super().__init__(**data)
        except pydantic.ValidationError as err:
            raise config_error(err) from None

    def replace(self, **changes):
        """A copy with ``changes``, validated again (pydantic's ``model_copy`` would not)."""
        return type(self)(**{**self.model_dump(), **changes})

    def to_dict(self) -> dict:
        """Plain JSON-ready state: every field, nested models as dicts, tuples as lists; a field
        :func:`added_later` only when it is not at its default."""
        data = self.model_dump(mode="json")
        for name, info in type(self).model_fields.items():
            value = getattr(self, name)
            extra = info.json_schema_extra
            if isinstance(extra, dict) and extra.get("added_later") and \
                    value == info.get_default(call_default_factory=True):
                del data[name]
            elif isinstance(value, Schema):
                data[name] = value.to_dict()
        return data

    @classmethod
    def from_dict(cls, data: dict):
        if not isinstance(data, dict):
            raise ConfigError("(configuration)", f"must be a table of fields, got {type(data).__name__}")
        return cls(**data)


def _describe(error: dict) -> str:
    kind = error["type"]
    value = error.get("input")
    shown = shorten(repr(value)) if not isinstance(value, dict) else "a table"
    if kind == "missing":
        return "is required"
    if kind == "extra_forbidden":
        return "is not a known field"
    if kind in ("float_type", "int_type", "bool_type", "string_type", "tuple_type"):
        wanted = {"float_type": "a number", "int_type": "a whole number", "bool_type": "true or false",
                  "string_type": "a string", "tuple_type": "a list of two numbers"}[kind]
        return f"must be {wanted}, got {type_name(value)} {shown}"
    if kind == "finite_number":
        return f"must be finite, got {shown}"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}[kind]
        limit = next(iter(error.get("ctx", {}).values()), "?")
        return f"must be {op} {limit:g}, got {shown}" if isinstance(limit, (int, float)) else \
            f"must be {op} {limit}, got {shown}"
    if kind in ("too_short", "too_long"):
        return f"must be a list of two numbers, got {shown}"
    if kind == "model_type" or kind == "dataclass_type":
        return f"must be a table of fields, got {type_name(value)}"
    return f"{error['msg']} (got {shown})"


def type_name(value) -> str:
    for kind, name in ((bool, "a boolean"), (int, "an integer"), (float, "a float"), (str, "a string"),
                       (list, "a list"), (tuple, "a list"), (dict, "a table")):
        if isinstance(value, kind):
            return name
    return type(value).__name__


def config_error(err: pydantic.ValidationError) -> ConfigError:
    """The first error of a pydantic validation, as a ConfigError naming the dotted field path.

    A cross-field check raises a ConfigError inside a validator; pydantic wraps it,
    and it is handed back unchanged.
    """
    first = err.errors()[0]
    # a union field's errors name the member tried (``function-after[...]``, ``str``): not a field
    first = {**first, "loc": tuple(part for part in first["loc"] if isinstance(part, int) or _field_name(part))}
    path = ".".join(str(part) for part in first["loc"] if not isinstance(part, int))
    original = first.get("ctx", {}).get("error")
    if isinstance(original, ConfigError):
        # a nested model's own error (``mass_kg``) seen from its parent (``primary``)
        if not path or original.parameter == path.rpartition(".")[2]:
            inner = path or original.parameter
        else:
            inner = f"{path}.{original.parameter}"
        return ConfigError(inner, original.reason)
    if any(isinstance(part, int) for part in first["loc"]):
        # an item of a list-valued field: too few items, or one that is not a number
        return ConfigError(path, f"must be a list of two numbers, got {first.get('input')!r}"
                           if first["type"] == "missing" else f"item {first['loc'][-1]}: {_describe(first)}")
    return ConfigError(path or "(configuration)", _describe(first))


_UNION_TAGS = frozenset({"str", "int", "float", "bool"})


def _field_name(part) -> bool:
    return isinstance(part, str) and part.isidentifier() and part not in _UNION_TAGS


def finite(name: str, value: float) -> float:
    """``value`` if it is a finite number, else a ConfigError naming ``name`` (for derived values)."""
    if not math.isfinite(value):
        raise ConfigError(name, f"gives a non-finite derived value ({value!r})")
    return value


def nested_models(cls: type[Schema]) -> dict[str, type[Schema]]:
    """Fields of ``cls`` that are schemas themselves (tables of their own in TOML)."""
    return {name: f.annotation for name, f in cls.model_fields.items()
            if isinstance(f.annotation, type) and issubclass(f.annotation, Schema)}


def leaf_fields(cls: type[Schema], prefix: str = "") -> dict[str, Any]:
    """Every settable field by dotted name (``material.radius_m``), with its pydantic FieldInfo."""
    out = {}
    nested = nested_models(cls)
    for name, info in cls.model_fields.items():
        if name in nested:
            out.update(leaf_fields(nested[name], f"{prefix}{name}."))
        else:
            out[prefix + name] = info
    return out


def lookup(cls: type[Schema], dotted: str):
    """The FieldInfo of a dotted field name; ConfigError naming it and the known ones otherwise."""
    head, _, sub = dotted.partition(".")
    fields, nested = cls.model_fields, nested_models(cls)
    if head not in fields:
        near = [name for name in fields if name.startswith(head + "_")]
        hint = f"did you mean {near[0]!r} (units are in the names)? " if near else ""
        raise ConfigError(dotted, f"unknown parameter {head!r}; {hint}known: {', '.join(fields)}")
    if not sub:
        return fields[head]
    if head not in nested:
        raise ConfigError(dotted, f"{head!r} has no fields")
    return lookup(nested[head], sub) if "." in sub else _sub(nested[head], head, sub)


def _sub(cls: type[Schema], head: str, sub: str):
    if sub in getattr(cls, "READ_INTO", {}):
        # a name the schema reads into a field of its own (a file of modes into the modes): that field's
        return cls.model_fields[cls.READ_INTO[sub]]
    if sub not in cls.model_fields or sub in nested_models(cls):
        raise ConfigError(f"{head}.{sub}", f"unknown {head} field {sub!r}; known: {', '.join(cls.model_fields)}")
    return cls.model_fields[sub]


def takes_float(info) -> bool:
    """Whether a field holds real numbers (so a {start, stop, count} range can sweep it)."""
    import types
    import typing

    hint = info.annotation
    options = typing.get_args(hint) if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union \
        else (hint,)
    return float in options


def set_dotted(data: dict, dotted: str, value) -> None:
    """``data['material']['radius_m'] = value`` for ``material.radius_m``."""
    head, _, sub = dotted.partition(".")
    if sub:
        inner = data.setdefault(head, {})
        if not isinstance(inner, dict):
            raise ConfigError(head, f"is set as a value and as a table ({head}.{sub})")
        set_dotted(inner, sub, value)
    else:
        data[head] = value


def flatten(data: dict, prefix: str = "") -> dict:
    """{'material': {'radius_m': r}} -> {'material.radius_m': r}."""
    out = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[prefix + key] = value
    return out
