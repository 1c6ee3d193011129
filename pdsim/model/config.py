"""Every parameter of one run, validated once, with the values derived from them.

A :class:`RunConfig` is frozen: once built it is known to be consistent, so
the renderers, engines and analysis downstream never re-check it. Units are in
the names (``_m``, ``_s``, ``_hz``, ``_kg``) or stated in the docstrings.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import cached_property

from pydantic import Field, field_validator, model_validator

from pdsim.model import contact, primary
from pdsim.errors import ConfigError
from pdsim.model.primary import PrimarySystem
from pdsim.model.schema import Count, CountOrZero, Pair, Schema, finite, flag
from pdsim.model.timegrid import TimeGrid

PAPER_DT_S = 8.75e-8
"""Table 1's time step."""

AUTO_DT_CONTACT_FRACTION = 1.0 / 20.0
"""``dt auto``: this fraction of the shortest Hertz contact time at the largest expected impact speed."""

MAX_DT_CONTACT_FRACTION = 1.0 / 10.0
"""A time step above this fraction of that contact time is refused: the explicit integration of a
Hertz contact resolved by fewer than ten steps loses energy conservation and can blow up."""

MAX_STEPS = 10**11
"""Most time steps one run may take: 1e11 steps are days of computing even for the 15-sphere column,
and beyond them the step counts of absurd frequencies or time steps overflow what the engines count."""

PAPER_DURATION_S = 13.12
"""Simulated time of every run of the paper (section 4): the default cap of an adaptive run."""


def paper_periods(frequency_hz: float, transient: int) -> int:
    """Analysed periods of a run of the paper's length at ``frequency_hz`` after ``transient``."""
    return math.floor(PAPER_DURATION_S * frequency_hz + 1e-9) - transient
DEFAULT_BLOCKS = 10

BYTES_PER_SPHERE = 2000
"""What a sphere costs in memory, roughly: LIGGGHTS's atom arrays, neighbour lists and mesh
contact records (the native engine needs a few hundred bytes); the deck adds a line per sphere."""


def _memory_bytes() -> int:
    import os

    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 2**34

DRIVES = ("coupled", "kinematic")

DEFAULT_ENGINE = "liggghts"
"""The reference engine. Which engines exist, and what each can do, the engine layer's registry
knows (:mod:`pdsim.engines.registry`); it refuses an unknown name or an unsupported request
(:func:`~pdsim.engines.registry.check_supported`) before anything runs."""
ENGINE_NAME = r"^[a-z][a-z0-9_]*$"


class Material(Schema):
    """The spheres and walls of Table 1 (the walls are of the same steel)."""

    youngs_modulus_pa: float = Field(2.03e11, gt=0, description="Young's modulus E, Pa")
    poisson_ratio: float = Field(0.28, gt=-1.0, lt=0.5, description="Poisson ratio nu, in (-1, 0.5)")
    density_kg_m3: float = Field(8030.0, gt=0, description="density, kg/m^3")
    friction: float = Field(0.3, ge=0, description="dynamic friction coefficient mu of Eq. (7)")
    gamma_n: float = Field(3.660e3, ge=0, description="normal damping coefficient of Eq. (6), kg s^-1 m^-1/2")
    gamma_s: float = Field(1.098e4, ge=0, description="shear damping coefficient of Eq. (7), kg s^-1 m^-1/2")
    radius_m: float = Field(0.003, gt=0, description="sphere radius, m")

    @property
    def diameter_m(self) -> float:
        return 2.0 * self.radius_m

    @property
    def particle_mass_kg(self) -> float:
        return self.density_kg_m3 * 4.0 / 3.0 * math.pi * self.radius_m**3


@dataclass(frozen=True)
class Confinement:
    """One of the paper's four enclosures (section 2)."""

    name: str
    box_diameters: tuple[float, float]
    """Lateral inner dimensions of the box in particle diameters."""
    particles: int
    damping_factor: float
    """Multiplies gamma_n and gamma_s (x10 for the columns, section 3)."""
    strict_1d: bool = False
    """Motion only along z, no rotation, no contact with the lateral walls."""


CONFINEMENTS: dict[str, Confinement] = {
    "1d": Confinement("1d", (1.1, 1.1), 15, 10.0, strict_1d=True),
    "q1d": Confinement("q1d", (1.1, 1.1), 15, 10.0),
    "q2d": Confinement("q2d", (1.1, 16.1), 250, 1.0),
    "3d": Confinement("3d", (6.1, 6.1), 250, 1.0),
}


def _contact_divisor(text: str) -> float | None:
    """N of a time step 'contact/N' (positive and finite), else None."""
    head, _, tail = text.partition("/")
    if head.strip() != "contact":
        return None
    try:
        n = float(tail)
    except ValueError:
        return None
    return n if math.isfinite(n) and n > 0 else None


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
                                       "of m/m_p is at most this (absolute), or max_periods are analysed; native "
                                       "engine", json_schema_extra=flag("target-error"))
    max_periods: Count | None = Field(None, description="cap on the analysed periods of a target_error run "
                                      f"(default: the paper's {PAPER_DURATION_S} s minus the transient, at least "
                                      "periods)", json_schema_extra=flag("max-periods"))
    transient: CountOrZero = Field(20, description="periods run and discarded before the analysed ones")
    particles: CountOrZero | None = Field(None, description="number of spheres (default: the confinement's, 15 or 250)")
    drive: str = Field("coupled", description=f"one of {', '.join(DRIVES)}")
    dt: str | float = Field("auto", description="'paper' (8.75e-8 s, Table 1), 'auto' (1/20 of the Hertz contact "
                            "time), 'contact/N' (1/N of it) or seconds; rounded down so a period is a whole "
                            "number of steps and samples")
    samples_per_period: Count = Field(200, description="samples per drive period (at least 8)",
                                      json_schema_extra=flag("samples-per-period"))
    settle_s: float = Field(0.1, ge=0, description="time the bed settles in the resting box before the drive, s",
                            json_schema_extra=flag("settle"))
    """With the default drag a 250-sphere bed has about 1e-5 of its potential energy d m_p g left as
    kinetic energy by then."""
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

    @field_validator("confinement", "drive")
    @classmethod
    def _one_of(cls, value: str, info) -> str:
        choices = {"confinement": tuple(CONFINEMENTS), "drive": DRIVES}[info.field_name]
        if value not in choices:
            raise ConfigError(info.field_name, f"unknown {value!r}; choose one of {', '.join(choices)}")
        return value

    @field_validator("engine")
    @classmethod
    def _engine_name(cls, value: str) -> str:
        import re

        if not re.match(ENGINE_NAME, value):
            raise ConfigError("engine", f"{value!r} is not an engine's name; choose liggghts or native")
        return value

    @field_validator("dt")
    @classmethod
    def _dt_kind(cls, value):
        if isinstance(value, str):
            if value not in ("paper", "auto") and _contact_divisor(value) is None:
                raise ConfigError("dt", f"must be 'paper', 'auto', 'contact/N' (the Hertz contact time over N) or a "
                                  f"time in seconds, got {value!r}")
        elif not value > 0:
            raise ConfigError("dt", f"must be positive, got {value!r}")
        return value

    @model_validator(mode="after")
    def _consistent(self):
        if (self.accel_g is None) == (self.amplitude_m is None):
            raise ConfigError("accel_g/amplitude_m", "give exactly one of accel_g (in g) and amplitude_m (in m)")
        if self.samples_per_period < 8:
            raise ConfigError("samples_per_period", f"must be at least 8, got {self.samples_per_period}")
        need = self.n_particles * BYTES_PER_SPHERE
        if need > _memory_bytes() // 2:
            raise ConfigError("particles", f"{self.n_particles} spheres need about {need / 2**30:.1f} GiB "
                              f"(~{BYTES_PER_SPHERE} bytes each), more than half of this machine's "
                              f"{_memory_bytes() / 2**30:.0f} GiB")
        if self.blocks is not None and self.blocks > self.periods:
            raise ConfigError("blocks", f"{self.blocks} blocks need at least as many periods, got {self.periods}")
        if self.max_periods is not None and self.target_error is None:
            raise ConfigError("max_periods", "caps a run with target_error; give target_error too, or set periods")
        if self.max_periods is not None and self.max_periods < self.periods:
            raise ConfigError("max_periods", f"{self.max_periods} is fewer than the {self.periods} periods a "
                              "target_error run analyses at least")
        d = self.material.diameter_m
        for axis, width in zip("xy", self.box_size_m):
            if not width > d:
                raise ConfigError(
                    "box_m", f"{axis} width {width:.4g} m is not wider than a particle (diameter {d:.4g} m)"
                )
        try:
            finite("frequency_hz", self.omega_rad_s)
            finite("frequency_hz", self.period_s)
            finite("accel_g/amplitude_m", self.drive_amplitude_m)
            contact_time = finite("material", self.contact_time_s)
            requested = finite("dt", self.requested_dt_s)
        except (OverflowError, ZeroDivisionError) as err:
            raise ConfigError("frequency_hz", f"derived values overflow ({err})") from None
        limit = MAX_DT_CONTACT_FRACTION * contact_time
        if requested > limit:
            raise ConfigError(
                "dt",
                f"{requested:.3g} s exceeds 1/10 of the Hertz contact time ({contact_time:.3g} s at "
                f"{self.impact_speed_m_s:.3g} m/s): the explicit integration would be inaccurate or unstable",
            )
        try:
            steps = self.settle_s / requested + (self.transient + self.planned_periods) * self.period_s / requested
        except OverflowError:
            steps = math.inf
        if not steps <= MAX_STEPS:
            raise ConfigError(
                "dt", f"the run would take {steps:.3g} time steps of {requested:.3g} s (settling plus "
                f"{self.transient + self.planned_periods} periods of {self.period_s:.3g} s), more than {MAX_STEPS:.0e}"
            )
        return self

    def warnings(self) -> list[str]:
        """Things that are allowed but worth saying before the run."""
        out = []
        if self.target_accel_g < 1.0:
            out.append(
                f"A_gamma/g = {self.target_accel_g:.3g} < 1: the model has no static friction (section 5.1), "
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
        if self.box_m is not None:
            return self.box_m
        d = self.material.diameter_m
        return (self.spec.box_diameters[0] * d, self.spec.box_diameters[1] * d)

    @property
    def particles_mass_kg(self) -> float:
        """m_p, the total mass of the spheres."""
        return self.n_particles * self.material.particle_mass_kg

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
    def n_blocks(self) -> int:
        """Blocks of periods for the uncertainties: ``blocks``, or min(10, periods)."""
        return min(DEFAULT_BLOCKS, self.periods) if self.blocks is None else self.blocks

    @cached_property
    def pair_particle(self) -> contact.PairCoefficients:
        return contact.pair_coefficients(self.material, self.damping, wall=False)

    @cached_property
    def pair_wall(self) -> contact.PairCoefficients:
        return contact.pair_coefficients(self.material, self.damping, wall=True)

    @property
    def target_accel_g(self) -> float:
        """A_gamma/g aimed at: given, or that of the rigidly loaded primary system for U."""
        if self.accel_g is not None:
            return float(self.accel_g)
        g = self.primary.gravity_m_s2
        if self.drive == "kinematic":
            return self.amplitude_m * self.omega_rad_s**2 / g
        return primary.accel_for_base_amplitude(
            self.primary, self.particles_mass_kg, self.omega_rad_s, self.amplitude_m
        ) / g

    @property
    def drive_amplitude_m(self) -> float:
        """U of Eq. (4) (coupled) or the box amplitude (kinematic)."""
        if self.amplitude_m is not None:
            return float(self.amplitude_m)
        accel = self.accel_g * self.primary.gravity_m_s2
        if self.drive == "kinematic":
            return accel / self.omega_rad_s**2
        return primary.base_amplitude_for_accel(self.primary, self.particles_mass_kg, self.omega_rad_s, accel)

    @property
    def impact_speed_m_s(self) -> float:
        """Largest impact speed the time step is sized for: 4 A_gamma / omega, at least 0.1 m/s.

        A sphere thrown by the floor leaves at most at the floor's peak speed
        A_gamma/omega and lands at about twice the floor speed difference; the
        factor 4 leaves room for multi-period flights.
        """
        accel = self.target_accel_g * self.primary.gravity_m_s2
        return max(0.1, 4.0 * accel / self.omega_rad_s)

    @property
    def contact_time_s(self) -> float:
        """Shortest Hertz contact time (particle-particle or particle-wall) at :attr:`impact_speed_m_s`."""
        v = self.impact_speed_m_s
        return min(
            contact.hertz_contact_time_s(self.pair_particle, v),
            contact.hertz_contact_time_s(self.pair_wall, v),
        )

    @property
    def requested_dt_s(self) -> float:
        if self.dt == "paper":
            return PAPER_DT_S
        if self.dt == "auto":
            return AUTO_DT_CONTACT_FRACTION * self.contact_time_s
        if isinstance(self.dt, str):
            return self.contact_time_s / _contact_divisor(self.dt)
        return float(self.dt)

    @property
    def steps_per_sample(self) -> int:
        return max(1, math.ceil(self.period_s / (self.samples_per_period * self.requested_dt_s) - 1e-9))

    @property
    def steps_per_period(self) -> int:
        return self.steps_per_sample * self.samples_per_period

    @property
    def dt_s(self) -> float:
        """Effective time step: the requested one rounded down to fit a whole number of steps in a sample."""
        return self.period_s / self.steps_per_period

    @property
    def sample_interval_s(self) -> float:
        return self.dt_s * self.steps_per_sample

    @property
    def settle_steps(self) -> int:
        """Steps of the settling phase, a whole number of samples."""
        k = self.steps_per_sample
        return k * math.ceil(self.settle_s / (self.dt_s * k) - 1e-9)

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

    def total_steps_for(self, periods: int) -> int:
        """Steps of a run that analysed ``periods`` periods (an adaptive run's actual length)."""
        return self.settle_steps + (self.transient + periods) * self.steps_per_period

    @property
    def time_grid(self) -> TimeGrid:
        return TimeGrid(self.dt_s, self.settle_steps, self.steps_per_sample, self.samples_per_period,
                        self.drive_periods)

    @property
    def drive_steps(self) -> int:
        return self.time_grid.drive_steps

    @property
    def total_steps(self) -> int:
        return self.time_grid.total_steps
