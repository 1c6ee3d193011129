"""Particle output for ParaView and OVITO, written the same way for every engine.

From the frames a run recorded (:mod:`pdsim.rundir.frames`), into ``<run>/dump/``:

    particles.dump          every frame in LAMMPS's text dump format (OVITO opens it as one series;
                            LIGGGHTS writes this format itself, which is how its frames are read);
                            its cell is the damper's box at that frame
    particles_<step>.vtu    one VTK file per frame: the centres as vertices, with radius and velocity
    box_<step>.vtu          the box's floor and walls (triangles) where the box is at that frame
    bed.pvd                 the series file: ParaView opens it and gets every frame, spheres and box

In ParaView, open ``bed.pvd`` and apply *Glyph* (sphere, scale by ``radius``, scale factor 2) to
part 0. The VTK files are written by meshio (the usual library for them), binary and compressed.
"""

from __future__ import annotations

import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from pdsim.model import geometry
from pdsim import files
from pdsim.errors import DumpFileError, ReadError, shorten
from pdsim.rundir import frames
from pdsim.rundir.frames import Frame
from pdsim.rundir.layout import atomic_write_text

TEXT_NAME = "particles.dump"
SERIES_NAME = "bed.pvd"
_ATOMS = "ITEM: ATOMS id type x y z vx vy vz radius"


def box_triangles(setup, series=None) -> np.ndarray:
    """(n, 3, 3) corners of the box's triangles in the box's frame (floor at z = 0); no walls in strict 1D.

    A lid placed at a gap above the settled bed is drawn where it was placed: the gap above the bed's
    top at the drive's first sample (``series``), rather than at the walls' top where it waited."""
    meshes = geometry.meshes(setup.box, setup.spheres.strict_1d)
    out = {name: np.array([corners for _, corners in facets], dtype=float) for name, facets in meshes.items()}
    if setup.box.lid_gap_m is not None and series is not None and len(series.column("z_m")):
        top = series.column("z_high_m")[0] - np.atleast_1d(series.floor_height_m())[0] + setup.spheres.radius_m
        out["lid"][:, :, 2] = top + setup.box.lid_gap_m
    return np.concatenate(list(out.values()))


def box_heights_m(shots: list[Frame], series, grid) -> np.ndarray:
    """The box's z (its floor) at each frame: the series' ``z_m`` at the frame's sample."""
    rows = np.array([(f.step - grid.settle_steps) // grid.steps_per_sample - 1 for f in shots], dtype=np.int64)
    z = series.column("z_m")
    if len(rows) and (rows.min() < 0 or rows.max() >= len(z)):
        raise ReadError(Path("timeseries"), "a frame lies outside the run's samples")
    return z[rows]


def write(run_dir, setup, series, shots: list[Frame], progress=None) -> Path:
    """Write the particle output of the frames ``shots`` into ``run_dir``'s dump directory; return it.

    The files go into a fresh directory that replaces the old one only when all are written, so a
    killed run never leaves a partial series under the final name. ``progress``: called with
    (frames written, frames in all).
    """
    import meshio

    final, work = run_dir.dump, run_dir.dump_work
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    try:
        return _write_into(work, final, setup, series, shots, progress, meshio)
    except OSError as err:
        # a full disk: name what could not be written, and leave no partial output filling it
        shutil.rmtree(work, ignore_errors=True)
        if err.filename is None:
            err.filename = str(work)
        raise


def _write_into(work: Path, final: Path, setup, series, shots, progress, meshio) -> Path:
    radius_of = setup.spheres.radii_m  # each sphere's, by id - 1
    tri = box_triangles(setup, series)
    corners = tri.reshape(-1, 3)
    cells = np.arange(len(corners), dtype=np.int64).reshape(-1, 3)
    heights = box_heights_m(shots, series, setup.time)
    datasets = []
    with open(work / TEXT_NAME, "w") as text:
        for frame, z_box in zip(shots, heights):
            n = len(frame.ids)
            radii = radius_of[frame.ids.astype(np.int64) - 1]
            text.write(_text_frame(frame, radii, _bounds(setup.box, z_box)))
            part = f"particles_{frame.step:012d}.vtu"
            meshio.write(work / part, meshio.Mesh(
                frame.x_m, [("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))],
                point_data={"radius": radii, "velocity": frame.v_m_s, "id": frame.ids.astype(np.int64)}),
                binary=True)
            box = f"box_{frame.step:012d}.vtu"
            meshio.write(work / box, meshio.Mesh(corners + [0.0, 0.0, z_box], [("triangle", cells)]), binary=True)
            datasets.append((frame.time_s, part, box))
            if progress is not None:
                progress(len(datasets), len(shots))
    atomic_write_text(work / SERIES_NAME, _pvd(datasets))
    shutil.rmtree(final, ignore_errors=True)
    work.rename(final)
    return final


def _bounds(box, z_box_m: float) -> tuple:
    """The text dump's cell: the damper's box where it is at the frame (viewers draw the cell), not
    the engine's simulation domain."""
    return ((0.0, box.width_x_m), (0.0, box.width_y_m), (z_box_m, z_box_m + box.height_m))


def _text_frame(frame: Frame, radii: np.ndarray, bounds) -> str:
    head = [f"ITEM: TIMESTEP\n{frame.step}\n", f"ITEM: NUMBER OF ATOMS\n{len(frame.ids)}\n",
            "ITEM: BOX BOUNDS ff ff ff\n", *(f"{float(lo)!r} {float(hi)!r}\n" for lo, hi in bounds), _ATOMS + "\n"]
    table = np.column_stack([frame.x_m, frame.v_m_s, radii])
    rows = [f"{i} 1 " + " ".join(repr(float(v)) for v in row) + "\n" for i, row in zip(frame.ids, table)]
    return "".join(head + rows)


def _pvd(datasets) -> str:
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    collection = ET.SubElement(root, "Collection")
    for time_s, part, box in datasets:
        ET.SubElement(collection, "DataSet", timestep=repr(time_s), group="", part="0", file=part)
        ET.SubElement(collection, "DataSet", timestep=repr(time_s), group="", part="1", file=box)
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


RAW_LIMIT = 2**62
"""No size limit: the raw dump LIGGGHTS wrote for a run pdsim launched (forced output may be large)."""


def read_text(path: Path, error=DumpFileError, limit: int = frames.MAX_BYTES) -> list[tuple[int, list, np.ndarray]]:
    """(step, column names, table) of every frame of a LAMMPS text dump, the table's columns as its ATOMS
    line names them, the frames in the order of their steps.

    Reads pdsim's ``particles.dump`` and the raw dump LIGGGHTS writes; a file that is not a complete text
    dump is ``error(path, reason)``: a dump given back to pdsim is bad input (:class:`DumpFileError`), the
    one LIGGGHTS wrote in a run is the run's output (``ReadError``).
    """
    path = Path(path)
    lines = files.read_text(path, error, limit).splitlines()
    found, i = [], 0
    try:
        while i < len(lines):
            if lines[i] != "ITEM: TIMESTEP":
                raise ValueError(f"line {i + 1}: expected 'ITEM: TIMESTEP', got {shorten(repr(lines[i]))}")
            step = int(lines[i + 1])
            n = int(lines[i + 3])
            if n < 1:
                raise ValueError(f"line {i + 4}: a frame of {n} atoms")
            header = lines[i + 8]
            if not header.startswith("ITEM: ATOMS"):
                raise ValueError(f"line {i + 9}: expected the ATOMS line, got {shorten(repr(header))}")
            names = header.split()[2:]
            body = lines[i + 9:i + 9 + n]
            if len(body) != n:
                raise ValueError(f"frame at step {step} has {len(body)} of {n} atoms (truncated?)")
            table = np.array([row.split() for row in body], dtype=float).reshape(n, -1)
            if table.shape[1] != len(names):
                raise ValueError(f"frame at step {step} has {table.shape[1]} columns, its ATOMS line names "
                                 f"{len(names)}")
            if found and step <= found[-1][0]:
                raise ValueError(f"frame at step {step} comes after step {found[-1][0]}")
            found.append((step, names, table))
            i += 9 + n
    except (IndexError, ValueError) as err:
        raise error(path, f"is not a complete LAMMPS text dump ({shorten(str(err))})") from None
    return found


def read(run_dir, dt_s: float, first_step: int, spheres: int | None = None) -> list[Frame]:
    """The frames of a run's ``dump/particles.dump`` (time from the drive's start), checked as particle
    output of ``spheres`` spheres: at least one frame, each sphere's id one of theirs, every position and
    velocity finite; a :class:`DumpFileError` otherwise."""
    path = run_dir.dump / TEXT_NAME
    shots = frames_from_text(path, dt_s, first_step)
    if not shots:
        raise DumpFileError(path, "holds no frames")
    for shot in shots:
        if spheres is not None and shot.ids.max() > spheres:
            raise DumpFileError(path, f"the frame at step {shot.step} has a sphere {int(shot.ids.max())}; the run "
                                f"has {spheres}")
        if not (np.isfinite(shot.x_m).all() and np.isfinite(shot.v_m_s).all()):
            raise DumpFileError(path, f"the frame at step {shot.step} has a position or velocity that is not finite")
    return shots


def frames_from_text(path: Path, dt_s: float, first_step: int, error=DumpFileError,
                     limit: int = frames.MAX_BYTES) -> list[Frame]:
    """The frames of a text dump (:func:`read_text`), each sphere once by its id (a whole number from 1)."""
    out = []
    for step, names, table in read_text(path, error, limit):
        col = {name: table[:, k] for k, name in enumerate(names)}
        missing = [name for name in ("id", "x", "y", "z", "vx", "vy", "vz") if name not in col]
        if missing:
            raise error(Path(path), f"the dump lacks the column {missing[0]!r}")
        ids = col["id"]
        if not (np.isfinite(ids).all() and (ids == np.round(ids)).all() and ids.min() >= 1 and ids.max() < 2**53):
            raise error(Path(path), f"the frame at step {step} has an id that is not a whole number from 1")
        ids = ids.astype(np.int64)
        if len(np.unique(ids)) != len(ids):
            raise error(Path(path), f"the frame at step {step} has a sphere twice")
        x = np.column_stack([col["x"], col["y"], col["z"]])
        v = np.column_stack([col["vx"], col["vy"], col["vz"]])
        out.append(frames.frame(step, first_step, dt_s, ids, x, v))
    return out
