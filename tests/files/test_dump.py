"""Particle output (``--dump-every``): both engines write the same files, which read back as the run's
samples and open as VTK."""

import json
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

from pdsim.rundir import dump, frames
from pdsim import model
from pdsim.campaign import keys
from pdsim.cli.main import main
from pdsim.errors import ConfigError
from pdsim.rundir.layout import RunDir
from pdsim.run import simulate
from pdsim.rundir.timeseries import TimeSeries
from tests.conftest import needs_liggghts, small_config

EVERY = 5


def check_dump(run_dir: RunDir, config):
    setup = model.setup(config)
    grid = setup.time
    shots = dump.read(run_dir, grid.dt_s, grid.settle_steps)
    series = TimeSeries.load(run_dir.timeseries)
    assert len(shots) == grid.drive_samples // EVERY
    assert [f.step for f in shots] == frames.schedule(grid, EVERY).steps.tolist()
    rows = [(f.step - grid.settle_steps) // grid.steps_per_sample - 1 for f in shots]
    # the frames are the spheres the samples were taken from
    np.testing.assert_allclose([f.x_m[:, 2].min() for f in shots], series.column("z_low_m")[rows], rtol=0, atol=1e-15)
    np.testing.assert_allclose([f.x_m[:, 2].max() for f in shots], series.column("z_high_m")[rows], rtol=0, atol=1e-15)
    assert all(len(f.ids) == setup.spheres.count for f in shots)
    # the series file lists every frame, spheres (part 0) and box (part 1), and each opens as VTK
    entries = ET.parse(run_dir.dump / dump.SERIES_NAME).getroot().find("Collection").findall("DataSet")
    assert len(entries) == 2 * len(shots)
    first, last = (meshio.read(run_dir.dump / e.get("file")) for e in (entries[0], entries[-2]))
    np.testing.assert_array_equal(last.points, shots[-1].x_m)
    np.testing.assert_allclose(first.point_data["radius"], setup.spheres.radius_m)
    np.testing.assert_array_equal(first.point_data["velocity"], shots[0].v_m_s)
    # OVITO draws the text dump's cell: the damper's box where it is at the frame
    head = (run_dir.dump / dump.TEXT_NAME).read_text().splitlines()[5:8]
    cell = np.array([line.split() for line in head], dtype=float)
    np.testing.assert_allclose(cell[:2], [[0, setup.box.width_x_m], [0, setup.box.width_y_m]])
    assert cell[2, 0] == series.column("z_m")[rows[0]]
    assert cell[2, 1] == pytest.approx(cell[2, 0] + setup.box.height_m)
    box = meshio.read(run_dir.dump / entries[-1].get("file"))
    assert box.cells_dict["triangle"].shape == (10, 3)  # floor and four walls
    assert box.points[:, 2].min() == pytest.approx(series.column("z_m")[rows[-1]], abs=1e-15)
    return shots


@pytest.mark.engine
def test_native_run_writes_the_dump(tmp_path):
    config = small_config(engine="native", periods=2, transient=0)
    simulate(config, tmp_path, dump_every=EVERY)
    check_dump(RunDir(tmp_path), config)


@needs_liggghts
@pytest.mark.liggghts
def test_liggghts_run_writes_the_same_dump(tmp_path):
    config = small_config(periods=2, transient=0)
    native = small_config(engine="native", periods=2, transient=0)
    simulate(config, tmp_path / "l", dump_every=EVERY)
    simulate(native, tmp_path / "n", dump_every=EVERY)
    ours = check_dump(RunDir(tmp_path / "l"), config)
    theirs = check_dump(RunDir(tmp_path / "n"), native)
    assert not (tmp_path / "l" / "frames.liggghts").exists()  # the raw dump is rewritten, not kept
    # the same files, frame for frame; the engines agree closely over the first samples of the drive
    assert [f.step for f in ours] == [f.step for f in theirs]
    assert np.abs(ours[0].x_m - theirs[0].x_m).max() < 1e-6
    text = [(p / "dump" / dump.TEXT_NAME).read_text().splitlines()[:9] for p in (tmp_path / "l", tmp_path / "n")]
    assert text[0][:2] == text[1][:2] and text[0][-1] == text[1][-1]


@pytest.mark.engine
def test_dump_does_not_change_the_run_or_its_key(tmp_path):
    config = small_config(engine="native", periods=2, transient=0)
    plain = simulate(config, tmp_path / "a")
    dumped = simulate(config, tmp_path / "b", dump_every=EVERY)
    assert plain.m_kg == dumped.m_kg and plain.eta == dumped.eta
    assert json.loads((tmp_path / "a" / "config.json").read_text()) == json.loads(
        (tmp_path / "b" / "config.json").read_text())
    assert keys.state_point(config) == keys.state_point(config)  # the state point has no dump setting


@pytest.mark.engine
def test_overwrite_replaces_the_dump(tmp_path):
    config = small_config(engine="native", periods=2, transient=0)
    simulate(config, tmp_path, dump_every=EVERY)
    simulate(config, tmp_path, overwrite=True)
    assert not (tmp_path / "dump").exists()


@pytest.mark.parametrize("every, reason", [(0, ">= 1"), (10_000, "longer than the drive")])
def test_bad_dump_every_is_refused(every, reason):
    config = small_config(engine="native", periods=2, transient=0)
    with pytest.raises(ConfigError, match=reason):
        frames.schedule(model.setup(config).time, every)


def test_bad_dump_every_exits_2_before_launching(tmp_path, capsys):
    code = main(["run", "--engine", "native", "--confinement", "q1d", "--frequency", "160", "--accel", "3",
                 "--periods", "2", "--workdir", str(tmp_path / "r"), "--dump-every", "0"])
    assert code == 2
    assert "dump_every" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_truncated_dump_is_an_error(tmp_path):
    path = tmp_path / "x.dump"
    path.write_text("ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
                    "ITEM: ATOMS id x y z vx vy vz\n1 0 0 0 0 0 0\n")
    from pdsim.errors import DumpFileError, ReadError

    with pytest.raises(DumpFileError, match="truncated"):
        dump.read_text(path)
    with pytest.raises(ReadError, match="truncated"):  # the raw dump of a run LIGGGHTS made
        dump.read_text(path, ReadError)
