"""The worked example's beam: a steel cantilever, 30 x 30 mm, 1 m long (7.07 kg), its first two bending modes with
the damper and a harmonic force at its tip, written as the modal table an FE modal analysis would export.

The damper is 60 of the paper's steel spheres (54.5 g) in a 4.1 d box: 3.1 % of the first mode's modal mass at
the tip, m_b / 4 = 1.77 kg. A few per cent is where particle dampers are used: enough to take most of a lightly
damped peak off, little enough that the beam's modes, which the design path keeps, are the beam's (the damper
shifts the first frequency by about 1.5 %).

    python campaigns/cantilever/beam.py        # writes campaigns/cantilever/tip_modes.csv (instant)

Euler-Bernoulli (pdsim.model.cantilever, docs/design.md): f_n = (beta_n L)^2 sqrt(EI / (rho A L^4)) / 2 pi,
phi_n(L) = 2 (-1)^(n+1) / sqrt(m_b). The force acts where the damper is, so its shapes psi_n are the tip's
phi_n: the table's force_shape column holds them (for the clamp shaken, a participation column would hold Gamma_n).
"""

from __future__ import annotations

import csv
from pathlib import Path

from pdsim.model import cantilever

YOUNGS_PA = 200e9
DENSITY_KG_M3 = 7850.0
SIDE_M = 0.03
LENGTH_M = 1.0
DAMPING_RATIO = 0.01
"""1 % in both modes: a welded or bolted steel frame's structural damping, before any damper."""

AREA_M2 = SIDE_M**2
SECOND_MOMENT_M4 = SIDE_M**4 / 12.0
MASS_PER_LENGTH_KG_M = DENSITY_KG_M3 * AREA_M2


def tip_modes():
    """The first two modes at the tip, with a tip force's shapes as their participations."""
    found = cantilever.modes(2, YOUNGS_PA, SECOND_MOMENT_M4, MASS_PER_LENGTH_KG_M, LENGTH_M, DAMPING_RATIO)
    return [m.replace(participation=m.shape) for m in found]


def main() -> None:
    out = Path(__file__).with_name("tip_modes.csv")
    with out.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["frequency_hz", "damping_ratio", "shape_per_sqrt_kg", "force_shape_per_sqrt_kg"])
        for m in tip_modes():
            writer.writerow([repr(m.frequency_hz), repr(m.damping_ratio), repr(m.shape), repr(m.participation)])
    beam_kg = MASS_PER_LENGTH_KG_M * LENGTH_M
    print(f"{out}: beam {beam_kg:.3g} kg, first mode's modal mass at the tip {beam_kg / 4:.3g} kg; "
          + ", ".join(f"{m.frequency_hz:.4g} Hz" for m in tip_modes()))


if __name__ == "__main__":
    main()
