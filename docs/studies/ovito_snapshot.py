"""The last frame of a run's particles.dump as OVITO shows it, for docs/particles.md: OVITO's own
reader and renderer, so the picture shows that OVITO opens the file as pdsim writes it.

OVITO is not a dependency of pdsim; give it its own environment (its renderer needs a Vulkan
driver; without a GPU, Mesa's software one):

    apt-get install -y --no-install-recommends mesa-vulkan-drivers libvulkan1
    python3 -m venv /tmp/viewers && /tmp/viewers/bin/pip install ovito
    /tmp/viewers/bin/python docs/studies/ovito_snapshot.py RUNDIR OUT.png
"""

from __future__ import annotations

import sys

from ovito.io import import_file
from ovito.modifiers import ColorCodingModifier
from ovito.vis import TachyonRenderer, Viewport


def main(run_dir: str, out: str) -> None:
    pipeline = import_file(f"{run_dir}/dump/particles.dump")
    last = pipeline.source.num_frames - 1
    pipeline.modifiers.append(ColorCodingModifier(property="Velocity Magnitude", gradient=ColorCodingModifier.Magma()))
    data = pipeline.compute(last)
    print(f"{pipeline.source.num_frames} frames; the last has {data.particles.count} particles with "
          f"{', '.join(data.particles.keys())}")
    pipeline.add_to_scene()
    viewport = Viewport(type=Viewport.Type.Perspective, camera_dir=(-1, -2, -0.9))
    viewport.zoom_all()
    viewport.render_image(size=(640, 480), filename=out, renderer=TachyonRenderer(), frame=last)
    print(out)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
