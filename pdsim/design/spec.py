"""The design file of ``pdsim design optimize FILE.toml``, read and checked once: a :class:`Plan`.

The design file::

    description = "..."
    output = "glass.opt"          # relative to this file
    trials = 12                   # the budget: designs tried, each run with `seeds` seeds
    seeds = 2
    confirm = 3                   # the best designs re-run directly with fresh seeds (0: none)
    confirm_seeds = 2             # their seeds, numbered after the study's (default: seeds, at least 2)

    [base]                        # the damper and its structure, as a campaign's [base]
    ...
    [space]                       # the fields varied: [low, high] (whole numbers for a count), or choices
    particles = [50, 800]
    "material.radius_m" = [0.0015, 0.004]
    "material.friction" = {choices = [0.2, 0.4]}

    [objective]                   # maximised at the operating point (frequency_hz, accel_g)
    name = "eta"                  # eta, eta_per_mass_ratio (eta/(m_p/M)), eta_per_kg (eta/m_p) or
    frequency_hz = 100            # negative_mass (-m/m_p)
    accel_g = 4                   # or [low, high]: the operating point searched with the design

or, for the structure's response over an operating envelope::

    [objective]
    name = "peak_reduction_per_mass_ratio"   # or peak_reduction
    band_hz = [26, 38]            # the frequency band the structure is excited in
    base_amplitude_m = 5e-5       # its excitation: base amplitude U, or force_N (F_0 on the mass)
    modes_file = "beam.csv"       # optional: a structure of modes (a modal table) in place of the primary
    [objective.surface]           # each design's surfaces are fitted to its runs over this grid
    accel_g = [0.5, 1, 2, 4, 8]
    frequency_hz = [26, 31, 38]

The objectives are :mod:`pdsim.design.objectives`'; a response objective's envelope is read by
:mod:`pdsim.design.envelope`, and refused before a run if it lies outside its grid. The base with each
corner of the space is made a configuration here, so a design file that would fail mid-study fails
at once, naming its key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from pdsim.design import envelope as envelopes
from pdsim.design.objectives import OBJECTIVES, RESPONSE_OBJECTIVES
from pdsim.errors import ConfigError

KEYS = ("description", "output", "trials", "seeds", "confirm", "confirm_seeds", "base", "space", "objective")


@dataclass(frozen=True)
class Plan:
    """A read and checked design file."""

    path: Path
    output: Path
    trials: int
    seeds: int
    base: dict
    space: dict
    objective: str
    frequency_hz: float
    """The operating point of a point objective (for a response objective: the grid's first)."""
    accel_g: float
    envelope: envelopes.Envelope | None = None
    operating: dict = field(default_factory=dict)
    """A point objective's operating point searched with the design: {"accel_g": [low, high], ...}."""
    confirm: int = 0
    """How many of the best designs are re-run directly with fresh seeds (:mod:`pdsim.design.confirm`)."""
    confirm_seeds: int = 2
    """Their seeds, numbered from ``seeds + 1``: none the study used."""

    @property
    def searched(self) -> dict:
        """Everything the optimiser proposes: the damper's fields and a searched operating point."""
        return {**self.space, **self.operating}

    @property
    def runs_per_design(self) -> int:
        """The runs a design spends: its seeds at the point, over the grid, or at most its adaptive budget."""
        if self.envelope is not None and self.envelope.adaptive:
            return self.envelope.adaptive[1]
        grid = len(self.envelope.accel_g) * len(self.envelope.frequency_hz) if self.envelope else 1
        return grid * self.seeds


OPERATING_POINT = {
    "frequency_hz": "the frequency is the objective's (objective.frequency_hz, or objective.surface.frequency_hz "
                    "for a response objective)",
    "accel_g": "the acceleration is the objective's (objective.accel_g, or objective.surface.accel_g for a "
               "response objective)",
    "amplitude_m": "a design is driven at the objective's acceleration (objective.accel_g), not at a base amplitude",
    "seed": "each design is run with the seeds 1..seeds (the design file's `seeds`), and the best are "
            "confirmed with the seeds after them (`confirm_seeds`)",
}
"""Fields of a run that a design file sets itself: in ``[space]`` or ``[base]`` they would be replaced
by the operating point or the seeds, and a design would be labelled with values that never ran."""
CHOICE_TYPES = (str, int, float, bool)
"""What a choice can be: the values optuna's categorical distribution stores."""


def read(path: Path) -> Plan:
    """The design file at ``path``, checked: a ConfigError naming the key if anything is wrong (a
    :class:`DesignFileError` if it is no TOML file at all)."""
    from pdsim import files
    from pdsim.errors import DesignFileError
    from pdsim.model import schema
    from pdsim.model.config import RunConfig, anchor_files

    data = files.read_toml(path, DesignFileError)
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise ConfigError(unknown[0], f"unknown key of a design file; known: {', '.join(KEYS)}")
    trials, seeds = data.get("trials", 12), data.get("seeds", 2)
    for name, value in (("trials", trials), ("seeds", seeds)):
        if not _whole(value) or value < 1:
            raise ConfigError(name, f"must be a whole number of at least 1, got {value!r}")
    if trials > MAX_TRIALS:
        raise ConfigError("trials", f"is {trials}; at most {MAX_TRIALS} designs a file (each is run with seeds)")
    if seeds > MAX_SEEDS:
        raise ConfigError("seeds", f"is {seeds}; at most {MAX_SEEDS} seeds a design")
    confirm, confirm_seeds = _confirmation(data, trials, seeds)
    if not isinstance(data.get("description", ""), str):
        raise ConfigError("description", f"must be a string, got {data['description']!r}")
    base = data.get("base", {})
    if not isinstance(base, dict):
        raise ConfigError("base", "must be a table of the damper's fields")
    for name in OPERATING_POINT:
        if name in base:
            raise ConfigError(f"base.{name}", f"is set by the design file itself: {OPERATING_POINT[name]}; "
                              "remove it from [base]")
    anchor_files(base, Path(path).parent)
    space = data.get("space")
    if not isinstance(space, dict) or not space:
        raise ConfigError("space", "is empty: name at least one field to vary, with [low, high] or choices")
    fields = schema.leaf_fields(RunConfig)
    for name, spec in space.items():
        if name in OPERATING_POINT:
            raise ConfigError(f"space.{name}", f"is the operating point or the seed, not a field of the damper: "
                              f"{OPERATING_POINT[name]}; to compare operating points, write one design file "
                              "for each")
        if name not in fields:
            raise ConfigError(f"space.{name}", "is not a field of the configuration")
        if isinstance(spec, dict):
            choices = spec.get("choices")
            if not isinstance(choices, list) or not choices or set(spec) != {"choices"}:
                raise ConfigError(f"space.{name}", "a table here must be {choices = [...]} with at least one value")
            bad = next((c for c in choices if not isinstance(c, CHOICE_TYPES)
                        or (isinstance(c, float) and not math.isfinite(c))), None)
            if bad is not None:
                raise ConfigError(f"space.{name}", f"a choice must be a finite number, a string or true/false, "
                                  f"got {bad!r}")
        elif not (isinstance(spec, list) and len(spec) == 2
                  and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in spec)
                  and spec[0] < spec[1]):
            raise ConfigError(f"space.{name}", f"must be [low, high] with low < high (finite numbers), or "
                              f"{{choices = [...]}}, got {spec!r}")
    objective = data.get("objective")
    if not isinstance(objective, dict):
        raise ConfigError("objective", "is missing: give its name, and its operating point or envelope")
    name = objective.get("name")
    if not isinstance(name, str) or name not in OBJECTIVES:
        raise ConfigError("objective.name", f"unknown {name!r}; choose one of {', '.join(OBJECTIVES)}")
    output = data.get("output", f"{Path(path).stem}.opt")
    if not isinstance(output, str) or not output.strip() or "\0" in output:
        raise ConfigError("output", f"must be the name of a directory, got {output!r}")
    where = (Path(path).resolve(), (Path(path).resolve().parent / output).resolve(), trials, seeds, base, space, name)
    if name in RESPONSE_OBJECTIVES:
        envelope = envelopes.read(objective, Path(path).resolve().parent)
        if envelope.adaptive:
            _check_adaptive(envelope, seeds)
        plan = Plan(*where, envelope.frequency_hz[0], envelope.accel_g[0], envelope)
    else:
        envelopes.known(objective, ("name", "frequency_hz", "accel_g"))
        point, operating = {}, {}
        for key in ("frequency_hz", "accel_g"):
            value = objective.get(key)
            if isinstance(value, list):  # searched with the design, as [low, high]
                numbers = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
                if not (numbers and len(value) == 2 and value[0] < value[1]):
                    raise ConfigError(f"objective.{key}", f"a searched operating point is [low, high] with "
                                      f"low < high, got {value!r}")
                for v in value:
                    envelopes.positive(v, f"objective.{key}")
                operating[key] = [float(v) for v in value]
                point[key] = float(value[0])
            else:
                point[key] = envelopes.positive(value, f"objective.{key}")
        plan = Plan(*where, point["frequency_hz"], point["accel_g"], None, operating)
    plan = replace(plan, confirm=confirm, confirm_seeds=confirm_seeds)
    # the base with each corner of the space, and a point inside it (a count given a range of floats
    # would fail there, mid-study), is a damper
    for corner in (_low, _high, _inside):
        config = config_of(plan, {n: corner(s) for n, s in plan.searched.items()}, 1)
        if plan.envelope is not None:
            envelopes.check_edges(plan.envelope, config)
            if plan.confirm:  # the confirmation's direct runs of it are dampers too
                direct_of(plan, {n: corner(s) for n, s in plan.searched.items()}, 1, sum(plan.envelope.band_hz) / 2)
    return plan


def _check_adaptive(envelope, seeds: int) -> None:
    """Surfaces that sample themselves: the design file's seeds and budget pay for the initial design, as
    ``design fit --adaptive`` checks its options (named here by their keys)."""
    from pdsim.design import adaptive

    if seeds < 2:
        raise ConfigError("seeds", "must be at least 2 for surfaces that sample themselves: a point's noise is its "
                          "seeds' spread")
    try:
        adaptive.check_target(target_of(envelope), seeds)
    except ConfigError as err:
        key = {"--budget": "objective.surface.budget"}.get(err.parameter, "objective.surface.target_peak_error")
        raise ConfigError(key, err.reason) from None


def target_of(envelope):
    """What a design's surfaces sample themselves to (:class:`pdsim.design.adaptive.Target`)."""
    from pdsim.design import adaptive

    error, budget = envelope.adaptive
    return adaptive.Target(peak_error=error, band_hz=envelope.band_hz, level=envelope.level,
                           excitation=envelope.excitation, budget_runs=budget)


MAX_TRIALS = 10_000
MAX_SEEDS = 1_000
CONFIRM = 3
"""The best designs re-run directly unless the design file says otherwise (never more than its budget)."""


def _confirmation(data: dict, trials: int, seeds: int) -> tuple[int, int]:
    """The design file's ``confirm`` and ``confirm_seeds``, checked: how many of the best designs are re-run
    directly, and with how many fresh seeds (at least two, for an error from their spread)."""
    confirm = data.get("confirm", min(CONFIRM, trials))
    if not _whole(confirm) or not 0 <= confirm <= trials:
        raise ConfigError("confirm", f"must be a whole number from 0 (no confirmation) to trials ({trials}), "
                          f"got {confirm!r}")
    confirm_seeds = data.get("confirm_seeds", max(seeds, 2))
    if not _whole(confirm_seeds) or not 2 <= confirm_seeds <= MAX_SEEDS:
        raise ConfigError("confirm_seeds", f"must be a whole number from 2 to {MAX_SEEDS} (the confirmation's "
                          f"seeds, for an error from their spread), got {confirm_seeds!r}")
    return confirm, confirm_seeds


def _whole(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _low(spec):
    return spec["choices"][0] if isinstance(spec, dict) else spec[0]


def _inside(spec):
    if isinstance(spec, dict):
        return spec["choices"][len(spec["choices"]) // 2]
    if all(isinstance(v, int) for v in spec):
        return (spec[0] + spec[1]) // 2
    return spec[0] + 0.37 * (spec[1] - spec[0])


def _high(spec):
    return spec["choices"][-1] if isinstance(spec, dict) else spec[1]


def config_of(plan: Plan, params: dict, seed: int):
    """The run configuration of one design at one seed; a ConfigError naming the field if it is not one."""
    from pdsim.model import schema
    from pdsim.model.config import RunConfig

    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in plan.base.items()}
    data.update(frequency_hz=plan.frequency_hz, accel_g=plan.accel_g, seed=seed)
    for name, value in params.items():  # a searched operating point among them replaces the plan's
        schema.set_dotted(data, name, value)
    data.pop("amplitude_m", None)
    try:
        return RunConfig(**data)
    except ConfigError as err:
        raise ConfigError(f"base/space: {err.parameter}", err.reason) from None


def direct_of(plan: Plan, params: dict, seed: int, frequency_hz: float):
    """A response objective's design run directly on its structure at ``frequency_hz``: driven at the
    envelope's level (the base amplitude U, or the force F_0 on the mass), on the envelope's modes where it
    has them; what a design's predicted peak is confirmed by (:mod:`pdsim.design.confirm`)."""
    from pdsim.model.config import RunConfig

    envelope = plan.envelope
    data = config_of(plan, params, seed).to_dict()
    data.pop("accel_g")
    primary = {**data["primary"], "excitation": envelope.excitation}
    if envelope.excitation == "base":
        data["amplitude_m"] = envelope.level
        primary.pop("force_amplitude_N", None)
    else:
        primary["force_amplitude_N"] = envelope.level
    if envelope.modes:
        primary["modes"] = envelope.modes
    try:
        return RunConfig(**{**data, "primary": primary, "frequency_hz": frequency_hz})
    except ConfigError as err:
        raise ConfigError(f"base/space (its direct runs, for confirm): {err.parameter}", err.reason) from None
