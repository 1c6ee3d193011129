"""Every parameter of one run, validated once: :class:`RunConfig`, its fields and their validators.

A :class:`RunConfig` is frozen: once built it is known to be consistent, so
the renderers, engines and analysis downstream never re-check it. Units are in
the names (``_m``, ``_s``, ``_hz``, ``_kg``) or stated in the docstrings. The
values derived from it live with what they describe: the time step and grid in
:mod:`~pdsim.model.timestep`, the drive amplitude in :mod:`~pdsim.model.drive`,
the contact coefficients in :mod:`~pdsim.model.contact`, all of them gathered
in the engine-neutral :func:`~pdsim.model.build.setup`; here only views of
the fields themselves (the box, the number and mass of the spheres, the period).
"""

from __future__ import annotations

import math
import re
import warnings

from pydantic import Field, field_validator, model_validator

from pdsim.errors import ConfigError
from pdsim.model import drive, settling, timestep
from pdsim.model.confinements import CONFINEMENTS, Confinement
from pdsim.model.enclosure import Enclosure
from pdsim.model.grains import Grains
from pdsim.model.material import Material
from pdsim.model.primary import PrimarySystem
from pdsim.model.schema import Count, CountOrZero, Pair, Schema, added_later, finite, flag

PAPER_DURATION_S = 13.12
"""Simulated time of every run of the paper (section 4): the default cap of an adaptive run."""




def paper_periods(frequency_hz: float, transient: int) -> int:
    """Analysed periods of a run of the paper's length at ``frequency_hz`` after ``transient``."""
    return math.floor(PAPER_DURATION_S * frequency_hz + 1e-9) - transient

DEFAULT_BLOCKS = 10
"""Groups of periods of the block errors unless ``blocks`` says otherwise."""

DRIVES = ("coupled", "kinematic")

DEFAULT_ENGINE = "liggghts"
"""The reference engine. Which engines exist, and what each can do, the engine layer's registry
knows (:mod:`pdsim.engines.registry`); it refuses an unknown name or an unsupported request
(:func:`~pdsim.engines.registry.check_supported`) before anything runs."""
ENGINE_NAME = r"^[a-z][a-z0-9_]*$"


class RunConfig(Schema):
    """One particle-damper run: a box of spheres on the primary system of Fig. 1.

    Exactly one of ``accel_g`` (target acceleration amplitude A_gamma/g of the
    primary mass) and ``amplitude_m`` (base amplitude U for the coupled drive,
    box amplitude for the kinematic one) is given. Every field is settable from
    a campaign file, ``pdsim run --config`` and ``pdsim run --set NAME=VALUE``;
    the ``flag`` of a field is its short command-line option.
    """

    confinement: str = Field(description=f"one of {', '.join(CONFINEMENTS)}",
                             json_schema_extra=flag("confinement"))
    frequency_hz: float = Field(gt=0, description="drive frequency f, Hz", json_schema_extra=flag("frequency"))
    accel_g: float | None = Field(None, gt=0, description="target acceleration amplitude A_gamma/g of the primary mass",
                                  json_schema_extra=flag("accel"))
    amplitude_m: float | None = Field(None, gt=0, description="base amplitude U (coupled) or box amplitude "
                                      "(kinematic), m", json_schema_extra=flag("amplitude"))
    periods: Count = Field(50, description="periods analysed, after the transient (with target_error: at least "
                           "these)")
    target_error: float | None = Field(None, gt=0, description="run on in chunks until the correlation-aware error "
                                       "of m/m_p is at most this (absolute), or max_periods are analysed (both "
                                       "engines)", json_schema_extra=flag("target-error"))
    max_periods: Count | None = Field(None, description="cap on the analysed periods of a target_error run "
                                      f"(default: the paper's {PAPER_DURATION_S} s minus the transient, at least "
                                      "periods)", json_schema_extra=flag("max-periods"))
    transient: CountOrZero | str = Field(20, description="periods run and discarded before the analysed ones, or "
                                         "'auto': three time constants 2(M + m_p)/C of the loaded primary's "
                                         "envelope, at least 20 (a run near a sharp resonance)")
    """``auto`` is replaced by its number when the configuration is made (:func:`auto_transient`): a run's
    record and key hold the periods it discarded."""
    particles: CountOrZero | None = Field(None, description="number of spheres (default: the confinement's, 15 or 250)")
    drive: str = Field("coupled", description=f"one of {', '.join(DRIVES)}")
    drive_axis: str = Field("z", description="the axis the box and the primary move along: x, y or z (gravity "
                            "stays along -z; m and eta are along it)", json_schema_extra=added_later())
    dt: str | float = Field("auto", description="'paper' (8.75e-8 s, Table 1), 'auto' (1/20 of the Hertz contact "
                            "time), 'contact/N' (1/N of it) or seconds; rounded down so a period is a whole "
                            "number of steps and samples")
    samples_per_period: Count = Field(200, description="samples per drive period (at least 8)",
                                      json_schema_extra=flag("samples-per-period"))
    settle_s: float | str = Field("auto", description="how long the bed settles in the resting box before the drive: "
                                  "'auto' (until measured settled: kinetic over potential energy at most 1e-4 and "
                                  "the box carrying at least 95 percent of the weight, over 10 ms; at most settle_max_s) "
                                  "or seconds (measured at its end)", json_schema_extra=flag("settle"))
    """A bed that has not settled at the drive's start gives an invalid run (:mod:`pdsim.model.settling`).
    The paper's runs settled for 0.1 s, with the default drag enough for its equal spheres; shipped
    campaigns give that value, and their runs keep their keys."""
    settle_max_s: float = Field(settling.DEFAULT_MAX_S, gt=0, description="cap on an automatic settling (settle_s = auto), s",
                                json_schema_extra=added_later())
    settle_check: bool = Field(True, description="a bed not measured settled at the drive's start makes the run "
                               "invalid; false: measured and recorded only (a drop on purpose, a short test)",
                               json_schema_extra=added_later())
    settle_drag_s: float = Field(0.02, ge=0, description="time constant m/c of a viscous drag on every sphere while "
                                 "it settles, s; 0 for none", json_schema_extra=flag("settle-drag"))
    """Without it a bed with no static friction takes far longer than settle_s to stop sloshing."""
    blocks: Count | None = Field(None, description=f"groups of periods whose spread gives the uncertainties "
                                 f"(default min({DEFAULT_BLOCKS}, periods))")
    drop_height_m: float = Field(0.0, ge=0, description="extra height of the initial lattice above the floor, m",
                                 json_schema_extra=flag("drop-height"))
    seed: CountOrZero = Field(1, description="seed of the small jitter of the initial lattice (lateral; "
                              "upward in strict 1D): runs with other seeds are independent replicas")
    box_m: Pair | None = Field(None, description="lateral inner size of the box (x, y), m; default: the "
                               "confinement's", json_schema_extra=flag("box"))
    limit_force: bool = Field(False, description="clip the normal force at zero (Eq. 6 as written is not clipped)",
                              json_schema_extra=flag("limit-force"))
    damping_factor: float | None = Field(None, ge=0, description="multiplies gamma_n and gamma_s (default: the "
                                         "confinement's, 10 for 1d and q1d, 1 otherwise)",
                                         json_schema_extra=flag("damping-factor"))
    engine: str = Field(DEFAULT_ENGINE, description="the engine that runs it: liggghts (the reference) or native")
    material: Material = Field(default_factory=Material, description="the spheres and walls (Table 1)")
    primary: PrimarySystem = Field(default_factory=PrimarySystem, description="the primary system M, K, C, g")
    enclosure: Enclosure = Field(default_factory=Enclosure, description="the cavity: the paper's open box, or "
                                 "closed by a lid", json_schema_extra=added_later())
    grains: Grains = Field(default_factory=Grains, description="sizes and materials of the spheres: the paper's "
                           "equal spheres of material, or a size distribution and a mixture",
                           json_schema_extra=added_later())

    @classmethod
    def from_toml(cls, path) -> "RunConfig":
        """A configuration from a TOML file: a table of fields (nested ones as sub-tables, as in
        ``--config``), or a campaign file, whose ``[base]`` is read. Errors name the file and the field."""
        table = read_toml_table(path)
        try:
            return cls(**table)
        except ConfigError as err:
            raise ConfigError(f"{path}: {err.parameter}", err.reason) from None

    @field_validator("confinement", "drive", "drive_axis")
    @classmethod
    def _one_of(cls, value: str, info) -> str:
        choices = {"confinement": tuple(CONFINEMENTS), "drive": DRIVES, "drive_axis": drive.AXES}[info.field_name]
        if value not in choices:
            raise ConfigError(info.field_name, f"unknown {value!r}; choose one of {', '.join(choices)}")
        return value

    @field_validator("engine")
    @classmethod
    def _engine_name(cls, value: str) -> str:
        if not re.match(ENGINE_NAME, value):
            raise ConfigError("engine", f"{value!r} is not an engine's name; choose liggghts or native")
        return value

    @field_validator("settle_s")
    @classmethod
    def _settle_kind(cls, value):
        if isinstance(value, str):
            if value != settling.AUTO:
                raise ConfigError("settle_s", f"must be 'auto' (settle until measured settled) or a time in "
                                  f"seconds, got {value!r}")
        elif not value >= 0:
            raise ConfigError("settle_s", f"must be >= 0 seconds, got {value!r}")
        return value

    @field_validator("dt")
    @classmethod
    def _dt_kind(cls, value):
        if isinstance(value, str):
            if value not in ("paper", "auto") and timestep.contact_divisor(value) is None:
                raise ConfigError("dt", f"must be 'paper', 'auto', 'contact/N' (the Hertz contact time over N) or a "
                                  f"time in seconds, got {value!r}")
        elif not value > 0:
            raise ConfigError("dt", f"must be positive, got {value!r}")
        return value

    @field_validator("transient")
    @classmethod
    def _transient_kind(cls, value):
        if isinstance(value, str) and value != "auto":
            raise ConfigError("transient", f"must be a whole number of periods or 'auto', got {value!r}")
        return value

    @model_validator(mode="after")
    def _consistent(self):
        if self.transient == "auto":
            # frozen: set once here, before anything reads it
            object.__setattr__(self, "transient", auto_transient(self))
        self._check_excitation()
        if self.samples_per_period < 8:
            raise ConfigError("samples_per_period", f"must be at least 8, got {self.samples_per_period}")
        if self.blocks is not None and self.blocks > self.periods:
            raise ConfigError("blocks", f"{self.blocks} blocks need at least as many periods, got {self.periods}")
        if self.max_periods is not None and self.target_error is None:
            raise ConfigError("max_periods", "caps a run with target_error; give target_error too, or set periods")
        if self.max_periods is not None and self.max_periods < self.periods:
            raise ConfigError("max_periods", f"{self.max_periods} is fewer than the {self.periods} periods a "
                              "target_error run analyses at least")
        from pdsim.model import bounds

        bounds.check_counts(self)
        d = 2.0 * self.max_radius_m
        shape = self.enclosure.shape
        if shape != "box":
            name, size = {"cylinder": ("a cylinder", "enclosure.radius_m"),
                          "mesh": ("a mesh cavity", "its STL file's")}[shape]
            if self.box_m is not None:
                raise ConfigError("box_m", f"is the rectangular box's; {name}'s size is {size}")
            if self.strict_1d:
                raise ConfigError("enclosure.shape", f"a strict 1D column touches no lateral wall; {name} "
                                  "needs another confinement (q1d, q2d or 3d: their spheres and damping)")
        if shape == "cylinder" and not self.enclosure.radius_m > d / 2 * 1.02:
            raise ConfigError("enclosure.radius_m", f"{self.enclosure.radius_m:.4g} m is not wider than a "
                              f"sphere (radius {d / 2:.4g} m)")
        if shape == "mesh":
            self.enclosure.cavity()  # refuses a file that is not a closed surface
        bounds.check_cavity(self)  # before a lattice fills it
        if not self.grains.default and self.strict_1d:
            raise ConfigError("grains", "the strict 1D column is of the paper's equal spheres; sizes, a "
                              "mixture or a deposition need another confinement")
        if self.enclosure.native_mesh_walls and self.strict_1d:
            raise ConfigError("enclosure.native_mesh_walls", "the strict 1D column touches only the floor (and a "
                              "lid), as planes: there are no walls to meet as triangles")
        for axis, width in zip("xy", self.box_size_m):
            if not width > d:
                raise ConfigError(
                    "box_m", f"{axis} width {width:.4g} m is not wider than a particle (diameter {d:.4g} m)"
                )
        try:
            finite("frequency_hz", self.omega_rad_s)
            finite("frequency_hz", self.period_s)
            finite("accel_g/amplitude_m", drive.level(self))
        except (OverflowError, ZeroDivisionError) as err:
            raise ConfigError("frequency_hz", f"derived values overflow ({err})") from None
        timestep.check(self)
        bounds.check_drive(self)
        from pdsim.model import budget

        samples = timestep.time_grid(self).drive_samples
        budget.check(budget.series_bytes(samples), "samples_per_period/periods", f"the time series of {samples} "
                     "samples of the drive", "fewer samples a period, or fewer periods")
        if self.enclosure.closed:
            self._check_lid()
        if self.enclosure.shape == "mesh" or self.grains.packing != "lattice":
            from pdsim.model import placement, resources

            resources.check_memory(self.n_particles)  # before the spheres are placed

            # refuses a cavity that cannot hold the spheres, and positions that overlap or lie outside it
            placement.initial_positions(self)
        return self

    def _check_excitation(self) -> None:
        """The drive's level given once, and in the form the excitation takes; the axis and the modes where
        the drive can carry them."""
        p = self.primary
        if p.force_driven:
            if self.drive != "coupled":
                raise ConfigError("primary.excitation", "a force drives the primary: the kinematic drive has none "
                                  "(drive = 'coupled')")
            if self.amplitude_m is not None:
                raise ConfigError("amplitude_m", "is the base amplitude U, but the primary is driven by a force "
                                  "(primary.excitation = 'force'): give primary.force_amplitude_N (N) or accel_g")
            if (self.accel_g is None) == (p.force_amplitude_N is None):
                raise ConfigError("accel_g/primary.force_amplitude_N", "give exactly one of accel_g (in g) and "
                                  "primary.force_amplitude_N (in N) for a force-driven primary")
        else:
            if p.force_amplitude_N is not None:
                raise ConfigError("primary.force_amplitude_N", "is the force of a force-driven primary, but it is "
                                  "driven through its base: set primary.excitation = 'force', or give "
                                  "amplitude_m or accel_g")
            if (self.accel_g is None) == (self.amplitude_m is None):
                raise ConfigError("accel_g/amplitude_m", "give exactly one of accel_g (in g) and amplitude_m (in m)")
        if p.modes and self.drive != "coupled":
            raise ConfigError("primary.modes", "the modes carry the damper through the coupled drive; the kinematic "
                              "drive prescribes the box's motion (drive = 'coupled')")
        if self.drive_axis != "z" and self.strict_1d:
            raise ConfigError("drive_axis", f"the strict 1D column moves along z only, not {self.drive_axis}; "
                              "drive it sideways in q1d, q2d or 3d")

    def _check_lid(self) -> None:
        d = 2.0 * self.max_radius_m
        gap = self.enclosure.lid_gap_m
        if gap is not None and gap < d:
            raise ConfigError("enclosure.lid_gap_m", f"{gap:.4g} m is less than a sphere diameter ({d:.4g} m): "
                              "the lid would rest on the bed's highest spheres and not the others; for a lid "
                              "that clamps the bed give enclosure.lid_height_m")
        if gap is not None and timestep.time_grid(self).settle_steps < 1:
            raise ConfigError("settle_s", "is 0, but enclosure.lid_gap_m places the lid above the bed at the end "
                              "of settling; give settle_s > 0, or a lid at a height (enclosure.lid_height_m)")
        if self.enclosure.lid_height_m is not None:
            from pdsim.model import placement  # numpy, and the lattice: only for a lid at a height

            placement.initial_positions(self)  # refuses a lid the spheres cannot be placed under

    def warnings(self) -> list[str]:
        """Things that are allowed but worth saying before the run."""
        out = []
        accel_g = drive.target_accel_g(self)
        if accel_g < 1.0:
            out.append(
                f"A_gamma/g = {accel_g:.3g} < 1: the model has no static friction (section 5.1), "
                "so m and eta here are not the rigid-body values (m = m_p, eta = 0)"
            )
        return out

    def warn(self) -> None:
        for text in self.warnings():
            warnings.warn(text, stacklevel=2)

    # -- derived values -------------------------------------------------------

    @property
    def spec(self) -> Confinement:
        return CONFINEMENTS[self.confinement]

    @property
    def n_particles(self) -> int:
        return self.spec.particles if self.particles is None else self.particles

    @property
    def strict_1d(self) -> bool:
        return self.spec.strict_1d

    @property
    def box_size_m(self) -> tuple[float, float]:
        """Lateral inner size of the box (x, y), m; of a cylinder, its bounding square; of a mesh cavity, its
        bounding box's."""
        if self.enclosure.shape == "cylinder":
            return (2.0 * self.enclosure.radius_m, 2.0 * self.enclosure.radius_m)
        if self.enclosure.shape == "mesh":
            x, y, _ = self.enclosure.cavity().extents_m
            return (x, y)
        if self.box_m is not None:
            return self.box_m
        d = self.material.diameter_m
        return (self.spec.box_diameters[0] * d, self.spec.box_diameters[1] * d)

    @property
    def grain_classes(self) -> list:
        """The classes of spheres (:meth:`~pdsim.model.grains.Grains.kinds`): one for the paper's grains."""
        return self.grains.kinds(self.material)

    @property
    def class_counts(self) -> list[int]:
        """How many spheres each class has (:func:`~pdsim.model.grains.counts`)."""
        from pdsim.model.grains import counts

        return counts([c.fraction for c in self.grain_classes], self.n_particles)

    @property
    def max_radius_m(self) -> float:
        """The largest sphere's radius: what the lattice, the walls' clearance and the skin are sized by."""
        if self.grains.default:
            return self.material.radius_m
        return max(c.radius_m for c, n in zip(self.grain_classes, self.class_counts) if n) if self.n_particles \
            else max(c.radius_m for c in self.grain_classes)

    @property
    def particles_mass_kg(self) -> float:
        """m_p, the total mass of the spheres."""
        if self.grains.default:
            return self.n_particles * self.material.particle_mass_kg
        return math.fsum(n * c.mass_kg for c, n in zip(self.grain_classes, self.class_counts))

    @property
    def mass_ratio(self) -> float:
        """m_p / M."""
        return self.particles_mass_kg / self.primary.mass_kg

    @property
    def omega_rad_s(self) -> float:
        return 2.0 * math.pi * self.frequency_hz

    @property
    def period_s(self) -> float:
        return 1.0 / self.frequency_hz

    @property
    def damping(self) -> float:
        """The factor on gamma_n and gamma_s in force: ``damping_factor``, or the confinement's."""
        return self.spec.damping_factor if self.damping_factor is None else float(self.damping_factor)

    @property
    def settle_auto(self) -> bool:
        """Whether the bed settles until measured settled (``settle_s = "auto"``)."""
        return self.settle_s == settling.AUTO

    @property
    def settle_cap_s(self) -> float:
        """The longest the bed may settle: a fixed ``settle_s``, or ``settle_max_s`` for ``auto``, s."""
        return self.settle_max_s if self.settle_auto else float(self.settle_s)

    @property
    def n_blocks(self) -> int:
        """Blocks of periods for the uncertainties: ``blocks``, or min(10, periods)."""
        return min(DEFAULT_BLOCKS, self.periods) if self.blocks is None else self.blocks

    @property
    def adaptive(self) -> bool:
        """Whether the run stops at ``target_error`` (:mod:`pdsim.analysis.adaptive`) rather than after ``periods``."""
        return self.target_error is not None

    @property
    def planned_periods(self) -> int:
        """Analysed periods the run is set up for: ``periods``, or an adaptive run's cap."""
        if not self.adaptive:
            return self.periods
        if self.max_periods is not None:
            return self.max_periods
        return max(self.periods, paper_periods(self.frequency_hz, self.transient))

    @property
    def drive_periods(self) -> int:
        """Drive periods the run is set up for (an adaptive run may stop sooner)."""
        return self.transient + self.planned_periods


AUTO_TRANSIENT_TAUS = 3.0
"""``transient = "auto"`` discards this many envelope time constants: a transient then keeps e^-3 = 5 % of its
amplitude (the envelope test of every run, :mod:`pdsim.analysis.apparent`, says whether that was enough)."""
MIN_TRANSIENT = 20
"""The fewest periods ``transient = "auto"`` discards: the fixed default, enough off resonance."""


def auto_transient(config: "RunConfig") -> int:
    """Periods ``transient = "auto"`` discards: :data:`AUTO_TRANSIENT_TAUS` time constants of the primary's
    envelope, tau = 2 (M + m_p) / C = Q / (pi f_n) (the load taken as rigid), in drive periods, at least
    :data:`MIN_TRANSIENT`. The kinematic drive has no primary: the minimum."""
    c = config.primary.damping_N_s_m
    if config.drive != "coupled":
        return MIN_TRANSIENT
    if config.primary.modes:
        # each mode's envelope decays with 1/(zeta w); the slowest decides
        slowest = min(m.damping_ratio * m.omega_rad_s for m in config.primary.modes)
        if not slowest > 0:
            raise ConfigError("transient", "auto needs damped modes (every damping_ratio > 0): an undamped "
                              "envelope never settles; give a number of periods")
        periods = AUTO_TRANSIENT_TAUS * config.frequency_hz / slowest
        return max(MIN_TRANSIENT, math.ceil(periods - 1e-9))
    if not c > 0:
        raise ConfigError("transient", "auto needs a damped primary (primary.damping_N_s_m > 0): an undamped "
                          "envelope never settles; give a number of periods")
    tau_s = 2.0 * (config.primary.mass_kg + config.particles_mass_kg) / c
    periods = AUTO_TRANSIENT_TAUS * tau_s * config.frequency_hz
    if not math.isfinite(periods) or periods > 1e9:
        raise ConfigError("transient", f"auto would discard {periods:.3g} periods; give a number of periods")
    return max(MIN_TRANSIENT, math.ceil(periods - 1e-9))


def read_toml_table(path) -> dict:
    """The table of a TOML file; of a campaign file (it has ``[base]`` and ``[sweep]``), its ``[base]``,
    so that one point of a campaign is ``RunConfig.from_toml(CAMPAIGN).replace(accel_g=...)``; a file it
    names (:data:`FILE_FIELDS`) is relative to it. A file that is not a regular file of TOML is
    :class:`~pdsim.errors.TomlFileError`, naming it."""
    from pdsim import files
    from pdsim.errors import TomlFileError

    table = files.read_toml(path, TomlFileError)
    if isinstance(table.get("base"), dict) and "sweep" in table:
        table = table["base"]
    from pathlib import Path

    anchor_files(table, Path(path).parent)  # a file it names is relative to it
    return table


FILE_FIELDS = (("enclosure", "mesh_file"), ("grains", "positions_file"), ("primary", "modes_file"))
"""Fields naming a file: in a configuration or campaign file, relative to that file (a run's key holds the
file's content, not its path: :func:`pdsim.campaign.keys.run_key`)."""


def anchor_files(data: dict, folder) -> None:
    """Makes the relative paths of :data:`FILE_FIELDS` in the table ``data`` absolute, from ``folder``."""
    from pathlib import Path

    for table, field in FILE_FIELDS:
        inner = data.get(table)
        if isinstance(inner, dict) and isinstance(inner.get(field), str):
            path = Path(inner[field]).expanduser()
            if not path.is_absolute():
                inner[field] = str((Path(folder) / path).resolve())
