"""The Jinja2 templates of the LIGGGHTS deck (damper.in.j2), of its STL meshes (mesh.stl.j2) and of the
Slurm executor's batch script (slurm.sbatch.j2).

Installed as the package ``pdsim.templates`` so that a wheel can render decks.
"""


def environment():
    """A Jinja2 environment of these templates: an undefined name is an error, block tags take their line
    with them, and nothing is escaped (decks and shell scripts, not HTML)."""
    import jinja2

    return jinja2.Environment(
        loader=jinja2.PackageLoader("pdsim.templates", "."),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )
