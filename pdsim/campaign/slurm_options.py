"""The Slurm executor's options: a campaign's ``[slurm]`` table and the command line's, checked before
anything is submitted (docs/campaigns.md, "Slurm").

    [slurm]
    partition = "short"          # sbatch --partition
    account = "damping"          # sbatch --account
    time = "0:30:00"             # sbatch --time: each array task is one run, so this is a run's limit
    mem = "2G"                   # sbatch --mem, with its unit (Slurm reads a bare number as MB)
    cpus_per_task = 1            # sbatch --cpus-per-task
    max_running = 16             # at most this many runs at once (the array's %N)
    python = "/shared/venv/bin/python"   # the Python that has pdsim on the nodes (default: this one)
    setup = "module load liggghts"       # shell lines the batch script runs first
    options = ["--qos=normal"]           # any other sbatch options, as written

The command line's options (``--partition``, ``--account``, ``--time``, ``--mem``, ``--cpus-per-task``,
``--max-running``) win over the table's. This module imports nothing heavy: the command line checks
its options with it before loading a campaign.
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass

from pdsim.errors import ConfigError

_TIME = re.compile(r"^(\d+-)?\d+(:\d{1,2}){0,2}$")
"""Slurm's time formats: minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS."""

_MEM = re.compile(r"^\d+[KMGT]$")
"""With its unit: Slurm reads a bare number as megabytes, and \"2\" meant as 2 GB would ask for 2 MB."""

_NAME = re.compile(r"^[A-Za-z0-9_.,-]+$")
"""A partition or account: Slurm's names (a comma separates partitions to choose between)."""


@dataclass(frozen=True)
class SlurmOptions:
    partition: str | None = None
    account: str | None = None
    time: str | None = None
    """A run's time limit (one run per array task), in Slurm's format."""
    mem: str | None = None
    cpus_per_task: int = 1
    max_running: int | None = None
    python: str | None = None
    """The Python interpreter with pdsim installed on the nodes; None: the submitting one's."""
    setup: str = ""
    options: tuple[str, ...] = ()

    def sbatch_lines(self) -> list[str]:
        """The ``#SBATCH`` directives these options ask for (the array and the output are the script's)."""
        lines = [f"--{flag}={value}" for flag, value in (
            ("partition", self.partition), ("account", self.account), ("time", self.time), ("mem", self.mem))
            if value is not None]
        lines.append(f"--cpus-per-task={self.cpus_per_task}")
        return [*lines, *self.options]


FIELDS = tuple(f.name for f in dataclasses.fields(SlurmOptions))


def in_table(key: str) -> str:
    return f"slurm.{key}"


def on_command_line(key: str) -> str:
    return "--" + key.replace("_", "-")


def check(values: dict, name=in_table) -> SlurmOptions:
    """The options in ``values`` (a ``[slurm]`` table, or the command line's, by field name) checked;
    ConfigError naming the option (``name(field)``) and the reason."""
    for key in values:
        if key not in FIELDS:
            raise ConfigError(name(key), f"unknown key; the Slurm options are {', '.join(FIELDS)}")
    out = {}
    for key in ("partition", "account"):
        if values.get(key) is not None:
            out[key] = _text(values[key], name(key), _NAME, "a Slurm name (letters, digits, _ . , -)")
    if values.get("time") is not None:
        out["time"] = _text(values["time"], name("time"), _TIME,
                            "a Slurm time: minutes, HH:MM:SS or D-HH:MM:SS (e.g. \"0:30:00\")")
    if values.get("mem") is not None:
        out["mem"] = _text(values["mem"], name("mem"), _MEM, "a Slurm memory size with its unit (K, M, G or T), e.g. \"2G\" or \"500M\"")
    for key in ("cpus_per_task", "max_running"):
        value = values.get(key)
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 100_000:
            raise ConfigError(name(key), f"must be a whole number from 1 to 100000, got {value!r}")
        out[key] = value
    if values.get("python") is not None:
        python = values["python"]
        if not isinstance(python, str) or not python.startswith("/"):
            raise ConfigError(name("python"), f"must be an absolute path to a Python interpreter, got {python!r}")
        out["python"] = python
    if values.get("setup") is not None:
        if not isinstance(values["setup"], str):
            raise ConfigError(name("setup"), f"must be a string of shell lines, got {values['setup']!r}")
        out["setup"] = values["setup"]
    if values.get("options") is not None:
        options = values["options"]
        if not isinstance(options, (list, tuple)) or not all(isinstance(o, str) and o.startswith("--")
                                                               and "\n" not in o for o in options):
            raise ConfigError(name("options"), "must be a list of sbatch options, each starting with --, "
                              f"got {options!r}")
        reserved = [o for o in options if o.split("=")[0] in ("--array", "--output", "--error", "--parsable")]
        if reserved:
            raise ConfigError(name("options"), f"{reserved[0]} is the executor's own (one task a run, its "
                              "output beside the script)")
        out["options"] = tuple(options)
    return SlurmOptions(**out)


def merged(table: SlurmOptions | None, command_line: dict) -> SlurmOptions:
    """The campaign's options with the command line's given ones (not None) in their place."""
    given = {k: v for k, v in command_line.items() if v is not None}
    checked = check(given, name=on_command_line)
    return dataclasses.replace(table or SlurmOptions(), **{k: getattr(checked, k) for k in given})


def _text(value, where: str, pattern: re.Pattern, what: str) -> str:
    if isinstance(value, int) and not isinstance(value, bool) and where.endswith("time"):
        value = str(value)  # minutes, as Slurm reads a bare number
    if not isinstance(value, str) or not pattern.match(value):
        raise ConfigError(where, f"must be {what}, got {value!r}")
    return value
