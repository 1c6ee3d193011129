"""Every parameter of one run, validated once, with the values derived from them.

A :class:`RunConfig` is frozen: once built it is known to be consistent, so
the renderers, engines and analysis downstream never re-check it. Units are in
the names (``_m``, ``_s``, ``_hz``, ``_kg``) or stated in the docstrings.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from functools import cached_property

from . import contact, primary
from .errors import ConfigError
from .primary import PrimarySystem

PAPER_DT_S = 8.75e-8
"""Table 1's time step."""

AUTO_DT_CONTACT_FRACTION = 1.0 / 50.0
"""``dt auto``: this fraction of the shortest Hertz contact time at the largest expected impact speed."""

MAX_DT_CONTACT_FRACTION = 1.0 / 10.0
"""A time step above this fraction of that contact time is refused: the explicit integration of a
Hertz contact resolved by fewer than ten steps loses energy conservation and can blow up."""

ENGINES = ("liggghts", "native")
DRIVES = ("coupled", "kinematic")


@dataclass(frozen=True)
class Material:
    """The spheres and walls of Table 1 (the walls are of the same steel)."""

    youngs_modulus_pa: float = 2.03e11
    poisson_ratio: float = 0.28
    density_kg_m3: float = 8030.0
    friction: float = 0.3
    gamma_n: float = 3.660e3
    """Normal damping coefficient of Eq. (6), kg s^-1 m^-1/2."""
    gamma_s: float = 1.098e4
    """Shear damping coefficient of Eq. (7), kg s^-1 m^-1/2."""
    radius_m: float = 0.003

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


def _positive(name: str, value, integer: bool = False, allow_zero: bool = False):
    if isinstance(value, bool):
        raise ConfigError(name, f"must be a number, got {value!r}")
    if integer:
        if not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise ConfigError(name, f"must be a whole number, got {value!r}")
    elif not isinstance(value, (int, float)):
        raise ConfigError(name, f"must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(name, f"must be finite, got {value!r}")
    if value < 0 or (value == 0 and not allow_zero):
        raise ConfigError(name, f"must be {'non-negative' if allow_zero else 'positive'}, got {value!r}")
    return value


@dataclass(frozen=True)
class RunConfig:
    """One particle-damper run: a box of spheres on the primary system of Fig. 1.

    Exactly one of ``accel_g`` (target acceleration amplitude A_gamma/g of the
    primary mass) and ``amplitude_m`` (base amplitude U for the coupled drive,
    box amplitude for the kinematic one) is given.
    """

    confinement: str
    frequency_hz: float
    accel_g: float | None = None
    amplitude_m: float | None = None
    periods: int = 50
    """Periods analysed, after the transient."""
    transient: int = 20
    """Periods run and discarded before the analysed ones."""
    particles: int | None = None
    """Number of spheres; None takes the confinement's (15 or 250)."""
    drive: str = "coupled"
    dt: str | float = "auto"
    """'paper' (8.75e-8 s, Table 1), 'auto' (1/50 of the contact time) or seconds.
    The effective step is rounded down so a period is a whole number of steps and samples."""
    samples_per_period: int = 200
    settle_s: float = 0.1
    """Time the bed settles in the resting box before the drive starts: with the default drag a
    250-sphere bed has about 1e-5 of its potential energy d m_p g left as kinetic energy by then."""
    settle_drag_s: float = 0.02
    """Time constant m/c of a viscous drag -c v on every sphere while it settles (not during the
    drive): without it a bed with no static friction takes far longer than settle_s to stop
    sloshing. 0 settles without drag."""
    blocks: int = 10
    """Groups of periods whose spread gives the uncertainties of m and eta."""
    drop_height_m: float = 0.0
    """Extra height of the initial lattice above the floor (a single-bounce experiment)."""
    seed: int = 1
    """Seeds the small lateral jitter of the initial lattice (none in strict 1D)."""
    box_m: tuple[float, float] | None = None
    """Lateral inner size of the box (x, y); None takes the confinement's."""
    limit_force: bool = False
    """Clip the normal force at zero (Eq. 6 as written is not clipped)."""
    engine: str = "liggghts"
    material: Material = field(default_factory=Material)
    primary: PrimarySystem = field(default_factory=PrimarySystem)

    def __post_init__(self):
        if self.confinement not in CONFINEMENTS:
            raise ConfigError(
                "confinement", f"unknown {self.confinement!r}; choose one of {', '.join(CONFINEMENTS)}"
            )
        _positive("frequency", self.frequency_hz)
        if (self.accel_g is None) == (self.amplitude_m is None):
            raise ConfigError("accel/amplitude", "give exactly one of accel (in g) and amplitude (in m)")
        if self.accel_g is not None:
            _positive("accel", self.accel_g)
        if self.amplitude_m is not None:
            _positive("amplitude", self.amplitude_m)
        for name in ("periods", "samples_per_period", "blocks"):
            object.__setattr__(self, name, _positive(name, getattr(self, name), integer=True))
        object.__setattr__(self, "transient", _positive("transient", self.transient, integer=True, allow_zero=True))
        object.__setattr__(self, "seed", _positive("seed", self.seed, integer=True, allow_zero=True))
        if self.particles is not None:
            object.__setattr__(self, "particles", _positive("particles", self.particles, integer=True, allow_zero=True))
        _positive("settle_s", self.settle_s, allow_zero=True)
        _positive("settle_drag_s", self.settle_drag_s, allow_zero=True)
        _positive("drop_height_m", self.drop_height_m, allow_zero=True)
        if self.samples_per_period < 8:
            raise ConfigError("samples_per_period", f"must be at least 8, got {self.samples_per_period}")
        if self.blocks > self.periods:
            raise ConfigError("blocks", f"{self.blocks} blocks need at least as many periods, got {self.periods}")
        if self.drive not in DRIVES:
            raise ConfigError("drive", f"unknown {self.drive!r}; choose one of {', '.join(DRIVES)}")
        if self.engine not in ENGINES:
            raise ConfigError("engine", f"unknown {self.engine!r}; choose one of {', '.join(ENGINES)}")
        if self.box_m is not None:
            box = tuple(_positive("box", float(w)) for w in self.box_m)
            if len(box) != 2:
                raise ConfigError("box", f"needs two lateral sizes (x, y), got {self.box_m!r}")
            object.__setattr__(self, "box_m", box)
        d = self.material.diameter_m
        for axis, width in zip("xy", self.box_size_m):
            if width <= d:
                raise ConfigError(
                    "box", f"{axis} width {width:.4g} m is not wider than a particle (diameter {d:.4g} m)"
                )
        if isinstance(self.dt, str):
            if self.dt not in ("paper", "auto"):
                raise ConfigError("dt", f"must be 'paper', 'auto' or a time in seconds, got {self.dt!r}")
        else:
            _positive("dt", self.dt)
        limit = MAX_DT_CONTACT_FRACTION * self.contact_time_s
        if self.dt_s > limit:
            raise ConfigError(
                "dt",
                f"{self.dt_s:.3g} s exceeds 1/10 of the Hertz contact time ({self.contact_time_s:.3g} s at "
                f"{self.impact_speed_m_s:.3g} m/s): the explicit integration would be inaccurate or unstable",
            )

    # -- construction helpers -------------------------------------------------

    def replace(self, **changes) -> "RunConfig":
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Plain JSON-ready state: every parameter, nested dataclasses as dicts."""
        out = dataclasses.asdict(self)
        if out["box_m"] is not None:
            out["box_m"] = list(out["box_m"])
        return out

    @classmethod
    def from_dict(cls, data: dict) -> "RunConfig":
        data = dict(data)
        if isinstance(data.get("material"), dict):
            data["material"] = Material(**data["material"])
        if isinstance(data.get("primary"), dict):
            data["primary"] = PrimarySystem(**data["primary"])
        if data.get("box_m") is not None:
            data["box_m"] = tuple(data["box_m"])
        return cls(**data)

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

    @cached_property
    def pair_particle(self) -> contact.PairCoefficients:
        return contact.pair_coefficients(self.material, self.spec.damping_factor, wall=False)

    @cached_property
    def pair_wall(self) -> contact.PairCoefficients:
        return contact.pair_coefficients(self.material, self.spec.damping_factor, wall=True)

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
    def drive_periods(self) -> int:
        return self.transient + self.periods

    @property
    def drive_steps(self) -> int:
        return self.drive_periods * self.steps_per_period

    @property
    def total_steps(self) -> int:
        return self.settle_steps + self.drive_steps
