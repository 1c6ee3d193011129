"""The paper's four enclosures (section 2): box, number of spheres, damping factor, strict 1D."""

from __future__ import annotations

from dataclasses import dataclass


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
