"""Rendered decks against golden files, and what the deck must contain.

Regenerate the golden files after an intended template change with
``PDSIM_REGEN_GOLDEN=1 ./run test tests/engines/test_deck.py`` and review the diff.
"""

import os
import re

import numpy as np
import pytest

from pdsim.engines.liggghts import deck
from pdsim.model import geometry, placement
from pdsim import model
from pdsim.model.config import RunConfig
from pdsim.model import contact
from tests.paths import GOLDEN

CASES = {
    "q1d_coupled": RunConfig("q1d", 160.0, accel_g=3.0, periods=4, transient=1, blocks=2, settle_s=0.1, particles=3),
    "3d_kinematic": RunConfig("3d", 8.0, accel_g=4.6, periods=4, transient=1, blocks=2, settle_s=0.1, particles=5, drive="kinematic"),
    "1d_coupled_paper_dt": RunConfig("1d", 8.0, amplitude_m=0.02, periods=2, transient=0, blocks=2, settle_s=0.1, particles=2, dt="paper"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_rendered_files_match_golden(name):
    files = deck.render(model.setup(CASES[name]))
    for fname, text in files.items():
        path = GOLDEN / name / fname
        if os.environ.get("PDSIM_REGEN_GOLDEN"):
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
        assert path.exists(), f"no golden file {path}; regenerate with PDSIM_REGEN_GOLDEN=1"
        assert text == path.read_text(), f"{fname} differs from {path}"


def test_deck_uses_the_contact_conversion_and_no_stray_dollar_names():
    c = CASES["q1d_coupled"]
    text = deck.render(model.setup(c))[deck.DECK_NAME]
    table = contact.wall_pair(c).liggghts_table()
    line = next(l for l in text.splitlines() if "property/global gamman" in l)
    values = [float(v) for v in line.split()[7:]]
    assert values[1] == pytest.approx(table["gamman"]) and values[2] == pytest.approx(table["gamman"])
    assert values[0] == pytest.approx(contact.particle_pair(c).liggghts_table()["gamman"])
    # every ${name} LIGGGHTS will substitute is a variable the deck defines
    defined = set(re.findall(r"^variable\s+(\w+)", text, flags=re.M))
    assert set(re.findall(r"\$\{(\w+)\}", text)) <= defined
    assert "hertz/stiffness tangential no_history" in text and "model hertz " not in text
    assert text.rstrip().endswith(f'print           "{deck.SENTINEL}"')


def test_strict_1d_has_no_lateral_walls_and_no_rotation():
    files = deck.render(model.setup(CASES["1d_coupled_paper_dt"]))
    assert "walls.stl" not in files
    text = files[deck.DECK_NAME]
    assert "nve/sphere" not in text and "setforce 0 0 NULL" in text


def test_lattice_fits_the_box_without_overlaps():
    for name in ("q1d", "q2d", "3d"):
        c = RunConfig(name, 160.0, accel_g=3.0)
        p = placement.initial_positions(c)
        assert len(p) == c.n_particles
        r = c.material.radius_m
        wx, wy = c.box_size_m
        assert (p[:, 0] > r).all() and (p[:, 0] < wx - r).all() and (p[:, 1] > r).all() and (p[:, 1] < wy - r).all()
        assert (p[:, 2] > r).all()
        d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1) + np.eye(len(p))
        assert d.min() > 2 * r
        assert geometry.wall_height_m(c, p) > p[:, 2].max() + r


@pytest.mark.parametrize("name", sorted(CASES))
def test_output_and_decomposition_lines_leave_the_digest_alone(name):
    """Runs keep their keys: neither the MPI decomposition nor particle output is part of the model."""
    from pdsim.rundir import frames
    from pdsim.engines.liggghts import engine as liggghts

    setup = model.setup(CASES[name])
    plain = deck.render(setup)
    without_cut = {k: "\n".join(l for l in v.splitlines() if not l.startswith("processors")) for k, v in plain.items()}
    assert without_cut[deck.DECK_NAME] != plain[deck.DECK_NAME]
    assert liggghts.inputs_digest(without_cut) == liggghts.inputs_digest(plain)
    dumped = deck.render(setup, frames.schedule(setup.time, 3))[deck.DECK_NAME]
    extra = [l for l in dumped.splitlines() if l not in plain[deck.DECK_NAME].splitlines()]
    assert [l.split()[0] for l in extra if not l.startswith("#")] == ["variable", "dump", "dump_modify"]
    assert liggghts.LiggghtsEngine().inputs_digest(setup) == liggghts.inputs_digest(plain)
