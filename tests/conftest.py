"""Shared test helpers: small configurations and the real-binary marker."""

from __future__ import annotations

import shutil

import pytest
from hypothesis import settings

from pdsim.model.config import RunConfig
from tests.paths import ROOT

# the fuzz tests draw the same examples on every machine, keep no example database in the clone, and
# are never failed for a slow example (the machines are shared)
settings.register_profile("pdsim", database=None, derandomize=True, deadline=None, print_blob=True)
settings.load_profile("pdsim")

HAVE_LIGGGHTS = shutil.which("liggghts") is not None

needs_liggghts = pytest.mark.skipif(not HAVE_LIGGGHTS, reason="LIGGGHTS binary not installed")


def small_config(**changes) -> RunConfig:
    """A q1d run short enough for a unit or parser test."""
    base = dict(
        confinement="q1d",
        frequency_hz=160.0,
        accel_g=3.0,
        periods=4,
        transient=1,
        blocks=2,
        samples_per_period=50,
        settle_s=0.002,
        settle_check=False,  # 2 ms: the bed has not settled, on purpose (short)
    )
    base.update(changes)
    return RunConfig(**base)


@pytest.fixture(scope="session")
def regenerated_report(tmp_path_factory):
    """The report regenerated from the shipped results bundle, once per session: (its directory, seconds)."""
    import time

    from pdsim.cli.main import main

    bundle = ROOT / "docs" / "results" / "bundle"
    out = tmp_path_factory.mktemp("report")
    start = time.monotonic()
    assert main(["report", "--from", str(bundle), "--out", str(out), "--overwrite"]) == 0
    return out, time.monotonic() - start


def dumped_atoms(run_dir) -> list[list[str]]:
    """Every atom row (its fields as text: id type x y z vx vy vz radius) of every frame of ``run_dir``'s
    particle output (``dump/particles.dump``)."""
    rows, atoms = [], False
    for line in (run_dir / "dump" / "particles.dump").read_text().splitlines():
        if line.startswith("ITEM:"):
            atoms = line.startswith("ITEM: ATOMS")
            continue
        if atoms:
            rows.append(line.split())
    return rows
