"""The command line's view of the one schema: flags, ``--set NAME=VALUE`` and ``--config FILE``.

Every top-level field of :class:`~pdsim.model.config.RunConfig` gets a flag (its
``flag`` metadata, else its name with dashes); every field, nested ones
included, is settable with ``--set`` under the campaign file's name; and
``--config FILE`` reads a table like a campaign's ``[base]``. Values on the
command line are read as TOML values (``3``, ``2.5e-3``, ``true``,
``[0.02, 0.02]``, ``"text"``), a bare word as a string, and judged by the
schema like any other. Precedence, lowest first: the schema's defaults, a
command's own defaults, the config file, ``--set`` and the flags (naming
one field both ways is refused). Errors name the field the way the user gave
it: ``--frequency``, ``--set primary.mass_kg``, ``my.toml: material.radius_m``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pdsim import engines, files
from pdsim.model import schema
from pdsim.model.config import RunConfig
from pdsim.errors import ConfigError

NESTED = schema.nested_models(RunConfig)
_DEST = "field_"


def flag_of(name: str) -> str:
    extra = RunConfig.model_fields[name].json_schema_extra or {}
    return "--" + extra.get("flag", name.replace("_", "-"))


def _flag_fields() -> list[str]:
    return [name for name in RunConfig.model_fields if name not in NESTED]


def add_config_arguments(parser: argparse.ArgumentParser, defaults: dict | None = None,
                         skip: tuple[str, ...] = ()) -> None:
    """Flags for every top-level field (except ``skip``), plus ``--set`` and ``--config``.

    ``defaults``: the command's own defaults (shown in the help), applied below a config file.
    """
    defaults = defaults or {}
    group = parser.add_argument_group("run parameters", "every field, nested ones too, is also settable "
                                      "with --set NAME=VALUE; see docs/cli.md")
    for name in _flag_fields():
        if name in skip:
            continue
        info = RunConfig.model_fields[name]
        default = defaults.get(name, None if info.is_required() else info.get_default(call_default_factory=True))
        shown = f" (default {default})" if default is not None else ""
        help_text = f"{info.description}{shown}; --set {name}=VALUE"
        if info.annotation is bool:
            group.add_argument(flag_of(name), dest=_DEST + name, action=argparse.BooleanOptionalAction,
                               default=argparse.SUPPRESS, help=help_text)
        elif name == "box_m":
            group.add_argument(flag_of(name), dest=_DEST + name, nargs=2, metavar=("X_M", "Y_M"),
                               default=argparse.SUPPRESS, help=help_text)
        else:
            group.add_argument(flag_of(name), dest=_DEST + name, metavar="VALUE", default=argparse.SUPPRESS,
                               help=help_text)
    group.add_argument("--set", dest="settings", action="append", default=[], metavar="NAME=VALUE",
                       help="set any field by its campaign-file name, e.g. --set material.radius_m=0.002 "
                            "--set primary.mass_kg=3 (repeatable)")
    group.add_argument("--config", metavar="FILE", help="a TOML table of fields, like a campaign's [base], "
                       "or a campaign file (its [base] is read); flags and --set override it")
    parser.set_defaults(command_defaults=dict(defaults))


def literal(text: str, spelled: str = "a value"):
    """A command-line value: a TOML value if it is one, else the text itself."""
    try:
        return files.toml_value(text)
    except ValueError:
        return text
    except RecursionError:
        raise ConfigError(spelled, "is nested too deeply to be a value") from None


def config_from_args(args: argparse.Namespace, **fixed) -> RunConfig:
    """The RunConfig of parsed :func:`add_config_arguments`; ``fixed`` fields are set by the command itself."""
    data: dict = {}
    source: dict[str, str] = {}

    def put(dotted: str, value, spelled: str) -> None:
        schema.set_dotted(data, dotted, value)
        source[dotted] = spelled

    for name, value in (getattr(args, "command_defaults", None) or {}).items():
        put(name, value, flag_of(name))
    if getattr(args, "config", None):
        table = _read_config(Path(args.config))
        for dotted, value in schema.flatten(table).items():
            _known(dotted, f"{args.config}: {dotted}")
            put(dotted, value, f"{args.config}: {dotted}")
        for name in NESTED:
            if name in table and not isinstance(table[name], dict):
                raise ConfigError(f"{args.config}: {name}", f"must be a table of {name} fields")
    given_here: dict[str, str] = {}
    for item in getattr(args, "settings", None) or []:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ConfigError("--set", f"expects NAME=VALUE, got {item!r}")
        spelled = f"--set {name}"
        _known(name, spelled)
        if name in given_here:
            raise ConfigError(spelled, f"is given twice ({given_here[name]} and {spelled})")
        given_here[name] = spelled
        put(name, literal(text.strip(), spelled), spelled)
    for name in _flag_fields():
        if not hasattr(args, _DEST + name):
            continue
        raw = getattr(args, _DEST + name)
        spelled = flag_of(name)
        value = ([literal(v, spelled) for v in raw] if isinstance(raw, list) else raw if isinstance(raw, bool)
                 else literal(raw, spelled))
        if name in given_here:
            raise ConfigError(spelled, f"is given twice ({given_here[name]} and {spelled})")
        given_here[name] = spelled
        put(name, value, spelled)
    for name, value in fixed.items():
        put(name, value, name)
    try:
        config = RunConfig(**data)
        engines.check_supported(config)
        return config
    except ConfigError as err:
        raise ConfigError(_spell(err.parameter, source), _explain(err)) from None


def _known(dotted: str, spelled: str) -> None:
    try:
        schema.lookup(RunConfig, dotted)
    except ConfigError as err:
        raise ConfigError(spelled, err.reason) from None
    if dotted in NESTED:
        raise ConfigError(spelled, f"is a table; set its fields, e.g. {dotted}."
                          f"{next(iter(NESTED[dotted].model_fields))}=VALUE")


def _spell(parameter: str, source: dict[str, str]) -> str:
    parts = []
    for part in parameter.split("/"):
        if part in source:
            parts.append(source[part])
        elif part in RunConfig.model_fields and part not in NESTED:
            parts.append(flag_of(part))
        else:
            parts.append(f"--set {part}")
    return "/".join(parts)


def _explain(err: ConfigError) -> str:
    if err.reason == "is required":
        name = err.parameter
        return f"is required (give {flag_of(name) if name in RunConfig.model_fields else '--set ' + name}, " \
               f"--set {name}=VALUE or a --config file)"
    return err.reason


def _read_config(path: Path) -> dict:
    """The table of ``path`` (:func:`~pdsim.model.config.read_toml_table`), errors named as ``--config``."""
    from pdsim.model.config import read_toml_table

    from pdsim.errors import DamagedFile

    try:
        return read_toml_table(path)
    except DamagedFile as err:  # its message names the file and says it could not be read
        raise ConfigError("--config", str(err)) from None
    except ConfigError as err:
        raise ConfigError("--config", f"{path}: {err.reason}") from None
