"""The native engine computes, bit for bit, what the code of the digests it claims to equal computed.

:mod:`pdsim.engines.native.identity` lets a changed engine keep the run keys of an earlier one. The hashes
below are of series the earlier code (digest 2e44640612d10c8e) computed; the current code must give
the same, with and without particle frames, or the alias is false and must go. The closed boxes' and
the cylinder's are of the first code that had them (digest c354154e6313c5ea, 2026-12-17). The mesh
cavities' (the hexagonal pocket from its STL file, the box and the 384-sided cylinder as triangles) and
the beds of several sizes are of the code before each sphere kept its reach of a mesh (digest
e13d9f567db08bb8, 2026-12-24).
"""

import hashlib
from pathlib import Path

import numpy as np
import pytest

from pdsim.analysis import adaptive
from pdsim.rundir import frames
from pdsim import model
from pdsim.model.config import RunConfig
from pdsim.engines.native import engine, identity
from pdsim.rundir.layout import RunDir
from tests.paths import ROOT

POCKET = {"shape": "mesh", "mesh_file": str(ROOT / "campaigns" / "cavities" /
                                            "hexagonal_prism_mm.stl"), "mesh_scale": 0.001}
MIXED = {"law": "uniform", "min_radius_m": 0.0025, "max_radius_m": 0.0035}

CASES = {
    "q1d_160": (dict(confinement="q1d", frequency_hz=160.0, accel_g=4.0, periods=3, transient=1, settle_s=0.01, settle_check=False),
                800, "2f950361af0ea395"),
    "3d_160": (dict(confinement="3d", frequency_hz=160.0, accel_g=3.4, periods=2, transient=1, settle_s=0.005, settle_check=False,
                    particles=40), 600, "552e3eeddd6edb71"),
    "1d_kinematic": (dict(confinement="1d", frequency_hz=160.0, accel_g=8.0, periods=3, transient=1,
                          settle_s=0.01, settle_check=False, drive="kinematic"), 800, "d2130f244bdc282b"),
    "q2d_adaptive": (dict(confinement="q2d", frequency_hz=160.0, accel_g=3.4, periods=3, transient=1,
                          settle_s=0.005, settle_check=False, particles=30, target_error=0.001, max_periods=6), 1400, "9e91b97019f840d6"),
    "3d_lid_gap_8": (dict(confinement="3d", frequency_hz=8.0, accel_g=4.0, periods=1, transient=0, settle_s=0.01, settle_check=False,
                          particles=40, samples_per_period=60, enclosure={"lid_gap_m": 0.012}), 60, "4a0467b92656c77c"),
    "1d_lid_height": (dict(confinement="1d", frequency_hz=160.0, accel_g=6.0, periods=3, transient=1, settle_s=0.01, settle_check=False,
                           enclosure={"lid_height_m": 0.09001}), 800, "8e5a0fc7a13b40f2"),
    "cylinder_160": (dict(confinement="3d", frequency_hz=160.0, accel_g=3.4, periods=2, transient=1, settle_s=0.005, settle_check=False,
                          particles=40, enclosure={"shape": "cylinder", "radius_m": 0.012, "lid_height_m": 0.05}),
                     600, "403b5114a2468632"),
    "pocket_40": (dict(confinement="3d", particles=36, frequency_hz=40.0, accel_g=4.0, periods=1, transient=0,
                       settle_s=0.02, settle_check=False, samples_per_period=100, enclosure=POCKET),
                  100, "b8641746b0807800"),
    "pocket_mixed_40": (dict(confinement="3d", particles=36, frequency_hz=40.0, accel_g=4.0, periods=1, transient=0,
                             settle_s=0.02, settle_check=False, samples_per_period=100, enclosure=POCKET, grains=MIXED),
                        100, "da3d4436fbf6e789"),
    "cylinder_mesh_160": (dict(confinement="3d", frequency_hz=160.0, accel_g=3.4, periods=2, transient=1,
                               settle_s=0.005, settle_check=False, particles=40,
                               enclosure={"shape": "cylinder", "radius_m": 0.012, "native_mesh_walls": True}),
                          600, "2e79381a1d025cc0"),
    "box_mesh_160": (dict(confinement="3d", frequency_hz=160.0, accel_g=3.4, periods=2, transient=1, settle_s=0.005,
                          settle_check=False, particles=40, enclosure={"native_mesh_walls": True}),
                     600, "dbc8b26032b6259c"),
    "box_mixed_160": (dict(confinement="3d", frequency_hz=160.0, accel_g=3.4, periods=2, transient=1, settle_s=0.005,
                           settle_check=False, particles=40, grains=MIXED),
                      600, "4eea1de28fc97ed7"),
}


def series_hash(series) -> str:
    h = hashlib.sha256()
    for name in sorted(series.frame.columns):
        h.update(name.encode())
        h.update(np.ascontiguousarray(series.frame[name].to_numpy(dtype=float)).tobytes())
    h.update(repr(series.meta["settle_ke_J"]).encode())
    return h.hexdigest()[:16]


@pytest.mark.engine
@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("dump_every", [None, 7])
def test_series_are_those_of_the_earlier_code(tmp_path, name, dump_every):
    changes, rows, expected = CASES[name]
    config = RunConfig(engine="native", **changes)
    setup = model.setup(config)
    recorder = None if dump_every is None else frames.Recorder(frames.schedule(setup.time, dump_every),
                                                               setup.time.dt_s)
    stop = adaptive.StopRule(config) if config.adaptive else None
    out = engine.run(setup, RunDir(tmp_path), None, stop, recorder)
    assert len(out.series) == rows
    assert series_hash(out.series) == expected
    if recorder is not None:
        assert len(recorder.frames) == rows // dump_every


def test_the_current_digest_keeps_the_earlier_key():
    version = engine.NativeEngine().version()
    assert version.startswith("pdsim-native 2e44640612d10c8e;")
    assert identity.canonical("unknown") == "unknown"
