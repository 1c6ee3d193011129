"""One mode of a structure at the damper's point, in the standard modal form (:mod:`pdsim.model.modes`):
what ``[[primary.modes]]`` and a modal table (:mod:`pdsim.model.modal_table`) hold."""

from __future__ import annotations

import math

from pydantic import Field, field_validator

from pdsim.errors import ConfigError
from pdsim.model.schema import Schema


class Mode(Schema):
    """One mode of the structure, as an FE modal analysis gives it, at the damper's point."""

    frequency_hz: float = Field(gt=0, description="natural frequency f_i of the undamped mode, Hz")
    damping_ratio: float = Field(ge=0, lt=1, description="modal damping ratio zeta_i (0 <= zeta < 1)")
    shape: float = Field(description="mass-normalised shape phi_i at the damper's point along the drive axis, "
                                     "1/sqrt(kg); not 0 (a mode that does not move the damper)")
    participation: float = Field(0.0, description="participation factor Gamma_i = phi_i^T M 1 for base "
                                                  "excitation along the drive axis, sqrt(kg); for a force, the "
                                                  "shape psi_i at the force's point, 1/sqrt(kg)")

    @field_validator("shape")
    @classmethod
    def _moves_the_damper(cls, value: float) -> float:
        if value == 0.0:
            raise ConfigError("shape", "must not be 0: a mode that does not move the damper's point cannot carry it")
        return value

    @property
    def omega_rad_s(self) -> float:
        return 2.0 * math.pi * self.frequency_hz
