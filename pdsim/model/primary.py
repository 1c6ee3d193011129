"""The primary system of Eqs. (1)-(4) in its linear, rigid-load limit.

With the particles moving as one rigid load (A_gamma < g), Eqs. (1)-(4) are a
damped oscillator of mass M + m_p. Its steady state gives a first estimate of
the base amplitude U for a target acceleration, and the initial state that
starts a run close to its periodic regime, so the transient is short.
"""

from __future__ import annotations

import math
from typing import ClassVar

from pydantic import Field, field_validator, model_validator

from pdsim.errors import ConfigError
from pdsim.model.mode import Mode
from pdsim.model.schema import Schema, added_later

EXCITATIONS = ("base", "force")

GRAVITY_M_S2 = 9.8
"""g, m/s^2: the paper's ("The gravitational acceleration is set to g = 9.8 m s^-2", section 2), which
every shipped run used. Not the standard 9.80665: a run's key holds its configuration, g among it, so
another default would re-key every run and orphan every shipped result."""


class PrimarySystem(Schema):
    """Mass M, spring K and damper C of Eqs. (1)-(2); gravity g acts along -z. The structure the design
    layer carries a damper on (:mod:`pdsim.design.response`) is one too.

    Driven through its base (Eq. 4, the paper's) or by a harmonic force F cos(w t) on the mass
    (``excitation = "force"``). With ``modes`` the damper sits on a structure of several modes
    (:mod:`pdsim.model.modes`) in place of M, K and C; M is then only the reference mass that m and eta are
    reported on (Eqs. 8 and 11 with F = M gamma - F_p), K and C are not used.
    """

    mass_kg: float = Field(2.37, gt=0, description="primary mass M, kg")
    stiffness_N_m: float = Field(21500.0, gt=0, description="spring stiffness K, N/m")
    damping_N_s_m: float = Field(7.6, ge=0, description="dashpot C, N s/m")
    gravity_m_s2: float = Field(GRAVITY_M_S2, gt=0, description="gravity g (along -z), m/s^2")
    excitation: str = Field("base", description="what drives the primary: 'base' (u = U cos w t, Eq. 4) or "
                            "'force' (force_amplitude_N cos w t on the mass)", json_schema_extra=added_later())
    force_amplitude_N: float | None = Field(None, gt=0, description="amplitude of the harmonic force on the "
                                            "primary (excitation = 'force'; or give accel_g), N",
                                            json_schema_extra=added_later())
    modes: tuple[Mode, ...] = Field((), description="a structure of several modes in place of M, K, C (table "
                                    "[[primary.modes]]: frequency_hz, damping_ratio, shape, participation); M "
                                    "is then the reference mass of m and eta", json_schema_extra=added_later())

    @field_validator("excitation")
    @classmethod
    def _excitation(cls, value: str) -> str:
        if value not in EXCITATIONS:
            raise ConfigError("excitation", f"unknown {value!r}; choose one of {', '.join(EXCITATIONS)}")
        return value

    READ_INTO: ClassVar[dict] = {"modes_file": "modes"}
    """Names read into a field (:func:`_modes_from_file`): given in a file, kept as the field."""

    @model_validator(mode="before")
    @classmethod
    def _modes_from_file(cls, data):
        # modes_file is read into the modes here: a run holds (and is keyed by) the modes, not a path
        if isinstance(data, dict) and "modes_file" in data:
            data = dict(data)
            name = data.pop("modes_file")
            if "modes" in data:
                raise ConfigError("modes_file", "and modes both give the structure's modes: give one of them")
            if not isinstance(name, str) or not name.strip():
                raise ConfigError("modes_file", f"must name a modal table (CSV or TOML), got {name!r}")
            from pathlib import Path

            from pdsim.model import modal_table

            try:
                data["modes"] = modal_table.read(Path(name).expanduser())
            except ConfigError as err:
                raise ConfigError("modes_file", f"{err.parameter}: {err.reason}") from None
        return data

    @field_validator("modes", mode="before")
    @classmethod
    def _modes(cls, value):
        # a TOML array of tables arrives as a list of dicts
        if isinstance(value, list):
            value = tuple(value)
        if isinstance(value, tuple):
            return tuple(Mode(**m) if isinstance(m, dict) else m for m in value)
        return value

    @property
    def force_driven(self) -> bool:
        return self.excitation == "force"

    @property
    def natural_frequency_hz(self) -> float:
        """f0 = sqrt(K/M)/2pi (15.16 Hz for the paper's values)."""
        return math.sqrt(self.stiffness_N_m / self.mass_kg) / (2.0 * math.pi)


def transfer(primary: PrimarySystem, load_kg: float, omega_rad_s: float) -> complex:
    """Z/U: complex amplitude of z per unit base amplitude, for a rigid load.

    (M + m) z'' = K(u - z) + C(u' - z')  =>  Z/U = (K + i w C) / (K - (M + m) w^2 + i w C).
    """
    k, c = primary.stiffness_N_m, primary.damping_N_s_m
    w = omega_rad_s
    total = primary.mass_kg + load_kg
    return complex(k, w * c) / complex(k - total * w * w, w * c)


def base_amplitude_for_accel(
    primary: PrimarySystem, load_kg: float, omega_rad_s: float, accel_m_s2: float
) -> float:
    """U that gives an acceleration amplitude ``accel_m_s2`` of the rigidly loaded mass."""
    return accel_m_s2 / (omega_rad_s**2 * abs(transfer(primary, load_kg, omega_rad_s)))


def accel_for_base_amplitude(
    primary: PrimarySystem, load_kg: float, omega_rad_s: float, amplitude_m: float
) -> float:
    """Acceleration amplitude of the rigidly loaded mass for base amplitude U."""
    return amplitude_m * omega_rad_s**2 * abs(transfer(primary, load_kg, omega_rad_s))


def static_position_m(primary: PrimarySystem, load_kg: float) -> float:
    """z at rest: -(M + m) g / K (z = 0 is the unloaded spring with u = 0)."""
    return -(primary.mass_kg + load_kg) * primary.gravity_m_s2 / primary.stiffness_N_m


def steady_state(
    primary: PrimarySystem, load_kg: float, omega_rad_s: float, amplitude_m: float, t_s: float
) -> tuple[float, float]:
    """(z, z') of the linear steady state under u = U cos(w t), at time t."""
    z_hat = transfer(primary, load_kg, omega_rad_s) * amplitude_m
    phase = complex(math.cos(omega_rad_s * t_s), math.sin(omega_rad_s * t_s))
    z = static_position_m(primary, load_kg) + (z_hat * phase).real
    zdot = (1j * omega_rad_s * z_hat * phase).real
    return z, zdot
