"""The shipped design surfaces refitted by this code's rule, and their checks redone.

A surface file holds its points and their errors, so a refit needs no run: each shipped surface is read,
fitted anew (eta on a log scale: never negative, pdsim.design.surrogate) and written back; each shipped
check is redone from its own check.csv's measured columns (the direct runs' pooled numbers), as
`pdsim design check` does after reading its campaign; and the shipped predictions are drawn again.

    .venv/bin/python docs/studies/surfaces_refit.py      # about 4 minutes on 2 cores
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[2]
DESIGN = ROOT / "docs" / "results" / "design"
SURFACES = {"paper3d": DESIGN / "paper3d_surface.json", "glass": DESIGN / "glass_surface.json"}
CHECKS = {"paper3d_check": "paper3d", "glass_check": "glass", "glass_check_long": "glass"}
MEASURED = ["amplitude_m", "frequency_hz", "measured_accel_g", "measured_accel_g_err", "harmonics_share",
            "steady_note"]


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def main() -> int:
    from pdsim.design import check, response, surrogate

    surfaces = {}
    for name, path in SURFACES.items():
        old = surrogate.load(path)
        surfaces[name] = surrogate.refit(old)
        surfaces[name].save(path)
        say(f"{name}: refitted {len(old.accel_g)} points -> {path.relative_to(ROOT)}")
    for folder, name in CHECKS.items():
        table = pd.read_csv(DESIGN / folder / "check.csv", keep_default_na=False, na_values=[""])
        measured = table[[c for c in MEASURED if c in table.columns]].copy()
        if "steady_note" in measured:
            measured["steady_note"] = measured["steady_note"].fillna("")
        say(f"{folder}:")
        check.write(surfaces[name], measured, DESIGN / folder, say)
    # eta over the paper's 3d band at U = 0.2 mm, where the linear fit went to -0.089
    surface = surfaces["paper3d"]
    primary = response.primary_of(surface.damper["primary"])
    curve = response.predict(surface, primary, np.linspace(10.6, 19.0, 85), 2e-4, "base")
    say(f"paper3d, U = 0.2 mm, 10.6-19 Hz: eta/(m_p/M) from {np.nanmin(curve['eta_over_mass_ratio']):.3g} "
        f"to {np.nanmax(curve['eta_over_mass_ratio']):.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
