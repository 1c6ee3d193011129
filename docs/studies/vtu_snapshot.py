"""A picture of one frame of a run's particle output, read back from its VTK files (what ParaView
opens), for docs/particles.md. The files are read with meshio, so the picture shows what they hold.

    .venv/bin/python docs/studies/vtu_snapshot.py RUNDIR OUT.png
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402


def main(run_dir: Path, out: Path) -> None:
    series = run_dir / "dump" / "bed.pvd"
    entries = ET.parse(series).getroot().find("Collection").findall("DataSet")
    last = [e for e in entries if e.get("timestep") == entries[-1].get("timestep")]
    parts = {e.get("part"): meshio.read(series.parent / e.get("file")) for e in last}
    spheres, box = parts["0"], parts["1"]
    x = spheres.points * 1e3
    r = spheres.point_data["radius"] * 1e3
    speed = np.linalg.norm(spheres.point_data["velocity"], axis=1)
    fig = plt.figure(figsize=(5.5, 5))
    ax = fig.add_subplot(projection="3d")
    tri = box.points[box.cells_dict["triangle"]] * 1e3
    # marker diameter in points: the sphere's share of the box's largest extent, of about 250 points
    extent = np.ptp(tri.reshape(-1, 3), axis=0).max()
    dots = ax.scatter(x[:, 0], x[:, 1], x[:, 2], c=speed, cmap="plasma", s=(2 * r.mean() / extent * 250) ** 2,
                      edgecolors="k", linewidths=0.2, depthshade=True)
    ax.add_collection3d(Poly3DCollection(tri, facecolors=(0.5, 0.5, 0.5, 0.08), edgecolors=(0.2, 0.2, 0.2, 0.3)))
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.set_box_aspect(np.ptp(tri.reshape(-1, 3), axis=0))
    fig.colorbar(dots, ax=ax, shrink=0.6, pad=0.12, label="speed (m/s)")
    ax.set_title(f"{run_dir.name}/dump/{last[0].get('file')} (t = {1e3 * float(last[0].get('timestep')):.1f} ms)",
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
