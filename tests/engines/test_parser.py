"""The sample parser on a small real LIGGGHTS run committed as a fixture."""

import gzip
import json
import shutil

import numpy as np
import pytest

from pdsim import analysis, model
from pdsim.engines.liggghts import output
from pdsim.model.config import RunConfig
from pdsim.errors import ReadError
from pdsim.rundir.layout import RunDir
from pdsim.rundir.timeseries import TimeSeries
from pdsim.model import timestep
from tests.paths import FIXTURES

FIXTURE = FIXTURES / "q1d_160hz_short"


@pytest.fixture()
def run_dir(tmp_path):
    for name in ("samples.txt", "stdout.txt"):
        with gzip.open(FIXTURE / (name + ".gz"), "rb") as src, open(tmp_path / name, "wb") as dst:
            shutil.copyfileobj(src, dst)
    return RunDir(tmp_path)


@pytest.fixture()
def config():
    return RunConfig.from_dict(json.loads((FIXTURE / "config.json").read_text()))


def test_parses_the_real_run(run_dir, config):
    series = output.read_series(run_dir, model.setup(config))
    s = config.samples_per_period
    assert len(series) == (config.transient + config.periods) * s
    t = series.column("t_s")
    assert np.allclose(np.diff(t), timestep.time_grid(config).sample_interval_s)
    assert t[0] == pytest.approx(timestep.time_grid(config).sample_interval_s)
    assert (series.column("n_grains") == config.n_particles).all()
    # the window mean of gamma is the change of z' over the window
    zdot = series.column("zdot_m_s")
    gamma = series.column("gamma_m_s2")
    assert np.allclose(gamma[1:], np.diff(zdot) / timestep.time_grid(config).sample_interval_s)
    result = analysis.analyse(series, config)
    assert result.valid and 2.5 < result.measured_accel_g < 3.5


def test_round_trip_through_npz(run_dir, config, tmp_path):
    series = output.read_series(run_dir, model.setup(config))
    series.save(tmp_path / "ts.npz")
    back = TimeSeries.load(tmp_path / "ts.npz")
    assert back.frame.equals(series.frame) and back.window_columns == series.window_columns


def test_a_truncated_last_line_is_an_error_naming_the_file(run_dir, config):
    text = run_dir.samples.read_text()
    run_dir.samples.write_text(text[: len(text) - 40])  # cut the last line in the middle
    with pytest.raises(ReadError, match="samples.txt") as err:
        output.read_series(run_dir, model.setup(config))
    assert "truncated" in str(err.value)


def test_missing_rows_are_an_error(run_dir, config):
    lines = run_dir.samples.read_text().splitlines(keepends=True)
    run_dir.samples.write_text("".join(lines[:-5]))
    with pytest.raises(ReadError, match="expected"):
        output.read_series(run_dir, model.setup(config))


def test_garbage_is_an_error(run_dir, config):
    lines = run_dir.samples.read_text().splitlines(keepends=True)
    lines[10] = " ".join(["x"] * 10) + "\n"
    run_dir.samples.write_text("".join(lines))
    with pytest.raises(ReadError, match="line 11 is not numeric"):
        output.read_series(run_dir, model.setup(config))


def test_a_run_that_never_started_the_drive_is_an_error(run_dir, config):
    run_dir.stdout.write_text("LIGGGHTS (Version ...)\n")
    with pytest.raises(ReadError, match="PDSIM_DRIVE_START"):
        output.read_series(run_dir, model.setup(config))


def test_a_missing_file_is_an_error(tmp_path, config):
    with pytest.raises(ReadError, match="does not exist"):
        output.read_series(RunDir(tmp_path), model.setup(config))


def test_loop_times_are_settling_then_drive(run_dir, config):
    (settle_s, settle_steps), (drive_s, drive_steps) = output.loop_times(run_dir)
    assert settle_steps == timestep.time_grid(config).settle_steps and drive_steps == timestep.time_grid(config).drive_steps
    assert 0 < settle_s < drive_s
