"""The last frame of a run's bed.pvd drawn as ParaView draws it (Glyph: spheres scaled by
``radius``, coloured by speed; the box half transparent), for docs/particles.md. It uses VTK, the
library ParaView is built on, with VTK's own XML reader, so the picture shows that the files open
as pdsim writes them.

VTK is not a dependency of pdsim; give it its own environment (off-screen drawing needs Mesa):

    apt-get install -y --no-install-recommends libgl1-mesa-glx
    python3 -m venv /tmp/viewers && /tmp/viewers/bin/pip install vtk
    /tmp/viewers/bin/python docs/studies/vtk_snapshot.py RUNDIR OUT.png
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import vtk


def read(path: Path) -> vtk.vtkXMLUnstructuredGridReader:
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(path))
    reader.Update()
    return reader


def main(run_dir: Path, out: Path) -> None:
    series = run_dir / "dump" / "bed.pvd"
    entries = ET.parse(series).getroot().find("Collection").findall("DataSet")
    last = {e.get("part"): e for e in entries if e.get("timestep") == entries[-1].get("timestep")}
    spheres, box = read(series.parent / last["0"].get("file")), read(series.parent / last["1"].get("file"))
    grid = spheres.GetOutput()
    speed = vtk.vtkArrayCalculator()
    speed.SetInputData(grid)
    speed.AddVectorArrayName("velocity")
    speed.SetFunction("mag(velocity)")
    speed.SetResultArrayName("speed")
    speed.Update()
    grid.GetPointData().AddArray(speed.GetOutput().GetPointData().GetArray("speed"))
    ball = vtk.vtkSphereSource()
    ball.SetThetaResolution(20)
    ball.SetPhiResolution(14)
    glyphs = vtk.vtkGlyph3D()
    glyphs.SetInputData(grid)
    glyphs.SetSourceConnection(ball.GetOutputPort())
    # a glyph's size is a diameter: scale the unit-diameter sphere by 2 x radius, as in ParaView
    glyphs.SetInputArrayToProcess(0, 0, 0, vtk.vtkDataObject.FIELD_ASSOCIATION_POINTS, "radius")
    glyphs.SetInputArrayToProcess(3, 0, 0, vtk.vtkDataObject.FIELD_ASSOCIATION_POINTS, "speed")
    glyphs.SetScaleModeToScaleByScalar()
    glyphs.SetScaleFactor(2.0)
    glyphs.SetColorModeToColorByScalar()
    glyphs.Update()
    low, high = grid.GetPointData().GetArray("speed").GetRange()
    mapper = vtk.vtkPolyDataMapper()
    mapper.SetInputConnection(glyphs.GetOutputPort())
    mapper.SetScalarRange(low, high)
    lut = vtk.vtkLookupTable()
    lut.SetHueRange(0.67, 0.0)
    lut.Build()
    mapper.SetLookupTable(lut)
    beads = vtk.vtkActor()
    beads.SetMapper(mapper)
    walls = vtk.vtkActor()
    walls.SetMapper(vtk.vtkDataSetMapper())
    walls.GetMapper().SetInputConnection(box.GetOutputPort())
    walls.GetProperty().SetOpacity(0.15)
    edges = vtk.vtkActor()
    edges.SetMapper(vtk.vtkDataSetMapper())
    outline = vtk.vtkOutlineFilter()
    outline.SetInputConnection(box.GetOutputPort())
    edges.GetMapper().SetInputConnection(outline.GetOutputPort())
    edges.GetProperty().SetColor(0.2, 0.2, 0.2)
    bar = vtk.vtkScalarBarActor()
    bar.SetLookupTable(lut)
    bar.SetTitle("speed (m/s)")
    bar.SetNumberOfLabels(4)
    bar.GetTitleTextProperty().SetColor(0, 0, 0)
    bar.GetLabelTextProperty().SetColor(0, 0, 0)
    bar.SetWidth(0.08)
    renderer = vtk.vtkRenderer()
    for actor in (beads, walls, edges, bar):
        renderer.AddActor(actor)
    renderer.SetBackground(1, 1, 1)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.AddRenderer(renderer)
    window.SetSize(640, 520)
    camera = renderer.GetActiveCamera()
    camera.SetViewUp(0, 0, 1)
    camera.SetPosition(-1.0, -2.2, 1.2)
    camera.SetFocalPoint(0, 0, 0)
    renderer.ResetCamera()
    camera.Zoom(0.9)
    window.Render()
    image = vtk.vtkWindowToImageFilter()
    image.SetInput(window)
    image.Update()
    png = vtk.vtkPNGWriter()
    png.SetFileName(str(out))
    png.SetInputConnection(image.GetOutputPort())
    png.Write()
    print(f"{last['0'].get('file')}: {grid.GetNumberOfPoints()} spheres -> {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
