"""One sphere at the walls of the q2d slot, in both engines: where do wall contacts differ?

The q2d disagreement of the cross-validation (native's m/m_p higher by 0.033 at 6 g, 12 seeds) is not in the bulk
contact law (the full slot agrees to 1e-15 m for two periods). This runs a single sphere, placed
by hand, through LIGGGHTS and the native engine with the same Setup and compares the lowest and
highest sphere centre and the floor and wall forces sample by sample. Placements: the floor away
from the floor mesh's diagonal, on that diagonal, pressed against a side wall on its triangles'
diagonal, and in a corner (floor, end wall and side wall at once). A model difference at a mesh
edge shows as a jump well above rounding.

    .venv/bin/python docs/studies/wall_contacts.py [--periods 3] [--accel 6]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
from pathlib import Path

import numpy as np

from pdsim import engines, model
from pdsim.model.config import RunConfig
from pdsim.rundir.layout import RunDir

HERE = Path(__file__).parent
COLUMNS = ("z_low_m", "z_high_m", "fp_floor_N", "fp_wall_N")
PRESS_M = 2e-5
"""How far a sphere placed against a wall starts inside it: the wall pushes it off, and it rattles."""


def placements(setup) -> dict[str, tuple[float, float, float]]:
    r = setup.spheres.radius_m
    wx, wy, h = setup.box.width_x_m, setup.box.width_y_m, setup.box.height_m
    z = setup.drive.z0_m + r + 1e-4  # just above the floor: it lands within the first steps
    # the floor's two triangles meet on the diagonal (0, 0) -> (wx, wy), which crosses y = wy/2 at x = wx/2
    return {
        "floor, off the mesh diagonal": (3 * 2 * r, wy / 2, z),
        "floor, on the mesh diagonal": (wx / 2, wy / 2, z),
        "side wall y=0, on its diagonal": (wx * r / h, r - PRESS_M, z),
        "corner: floor, end wall x=0, side wall y=0": (r - PRESS_M, r - PRESS_M, z),
    }


def run(engine: str, setup, path: Path):
    run_dir = RunDir(path)
    run_dir.claim(True)
    out = engines.get(engine).run(setup, run_dir)
    return {c: out.series.column(c) for c in COLUMNS}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=int, default=3)
    ap.add_argument("--accel", type=float, default=6.0)
    args = ap.parse_args(argv)
    config = RunConfig(confinement="q2d", particles=1, frequency_hz=160.0, accel_g=args.accel, drive="kinematic",
                       periods=args.periods, transient=0, blocks=1, samples_per_period=1000, settle_s=0.0)
    base = model.setup(config)
    report = {}
    with tempfile.TemporaryDirectory(prefix="wall-contacts-") as tmp:
        for k, (label, xyz) in enumerate(placements(base).items()):
            setup = dataclasses.replace(base, positions_m=np.array([xyz], dtype=float))
            a = run("liggghts", setup, Path(tmp) / f"l{k}")
            b = run("native", setup, Path(tmp) / f"n{k}")
            diff = {c: float(np.nanmax(np.abs(a[c] - b[c]))) for c in COLUMNS}
            peak = {c: float(np.nanmax(np.abs(a[c]))) for c in COLUMNS}
            first = {c: int(np.argmax(np.abs(a[c] - b[c]) > (1e-9 if c.startswith("z") else 1e-6)))
                     for c in COLUMNS}
            spp = config.samples_per_period
            per_tenth = {c: [float(np.nanmax(np.abs(a[c][i:i + spp // 10] - b[c][i:i + spp // 10])))
                             for i in range(0, len(a[c]), spp // 10)] for c in COLUMNS}
            report[label] = {"position_m": list(xyz), "max_difference": diff, "liggghts_peak": peak,
                             "first_sample_over_tolerance": first, "max_difference_per_tenth_period": per_tenth}
            print(f"{label}:")
            for c in COLUMNS:
                print(f"  {c:<11} max |LIGGGHTS - native| {diff[c]:.3g}  (LIGGGHTS peak {peak[c]:.3g}); "
                      "log10 per tenth period: " + " ".join(f"{np.log10(v):.0f}" if v > 0 else "-"
                                                          for v in per_tenth[c]))
    (HERE / "wall_contacts.json").write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
