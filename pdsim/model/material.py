"""The spheres' material (Table 1), a section of the configuration: ``--set material.radius_m=...``."""

from __future__ import annotations

import math

from pydantic import Field

from pdsim.model.schema import Schema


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
