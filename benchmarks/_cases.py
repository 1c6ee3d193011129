"""The beds the mesh benchmarks and the native profile measure, by name: RunConfig fields."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
POCKET_STL = ROOT / "campaigns" / "cavities" / "hexagonal_prism_mm.stl"
MIXED = {"law": "uniform", "min_radius_m": 0.0025, "max_radius_m": 0.0035}
"""Radii uniform over 2.5-3.5 mm (four classes), against the paper's 3 mm."""


def pocket(scale: float = 0.001) -> dict:
    """The shipped hexagonal pocket (30 mm across its corners, 40 mm deep at ``scale`` 0.001)."""
    return {"shape": "mesh", "mesh_file": str(POCKET_STL), "mesh_scale": scale}


CYLINDER = {"shape": "cylinder", "radius_m": 0.0205}
"""The open cylinder of crossval_cylinder_160hz.toml, analytic; with ``native_mesh_walls`` its 770 triangles."""
BED = dict(confinement="3d", frequency_hz=160.0, accel_g=4.0, settle_s=0.1, transient=5)
"""The 250-sphere bed of the paper's 3d damper, 160 Hz, 4 g, the paper's 0.1 s of settling."""
SETTLED = {k: v for k, v in BED.items() if k != "settle_s"}
"""The bed settled until measured settled (the default): a bed of several sizes starts from a looser
lattice and is still falling after 0.1 s."""

CASES = {
    # the shipped STL pocket, as crossval_cavity_hex_40hz.toml runs it (36 spheres here)
    "pocket": dict(confinement="3d", particles=36, frequency_hz=40.0, accel_g=4.0, settle_s=0.4, transient=20,
                   enclosure=pocket()),
    "box": dict(SETTLED),
    "box mixed": dict(SETTLED, grains=MIXED),
    # the one-size bed through the code for several classes (one class of 3 mm): the same bed, so the
    # difference per step is that code's cost alone
    "box as classes": dict(SETTLED, grains={"sizes": [[0.003, 1.0]]}),
    "cylinder": dict(BED, enclosure=CYLINDER),
    "cylinder mesh": dict(BED, enclosure={**CYLINDER, "native_mesh_walls": True}),
    # a mesh cavity that holds the 250 spheres: the pocket at twice its size (60 mm across, 80 mm deep)
    "pocket x2": dict(SETTLED, enclosure=pocket(0.002)),
    "pocket x2 mixed": dict(SETTLED, grains=MIXED, enclosure=pocket(0.002)),
    "pocket x2 as classes": dict(SETTLED, grains={"sizes": [[0.003, 1.0]]}, enclosure=pocket(0.002)),
}
