"""Adaptive run length: ``target_error`` and ``max_periods`` (native engine)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from campaign_util import cli, output_dir
from pdsim.analysis import stopping
from pdsim import engines
from pdsim.errors import ConfigError
from pdsim.rundir.layout import RunDir
from pdsim.run import reanalyse, simulate
from pdsim.rundir.timeseries import TimeSeries
from pdsim.model import timestep
from tests.conftest import small_config


def _config(**changes):
    return small_config(**{**dict(engine="native", periods=20, transient=5, accel_g=6.0), **changes})


@pytest.mark.engine
def test_a_loose_target_stops_at_the_first_check_with_enough_independent_periods(tmp_path):
    result = simulate(_config(target_error=1.0, max_periods=200), tmp_path / "r")
    assert result.stop_reason == stopping.TARGET_REACHED
    assert result.m_over_mp_err <= 1.0 and result.n_eff_m >= 20  # the error itself must be trustworthy
    log = (tmp_path / "r" / "native.log").read_text()
    checks = [line for line in log.splitlines() if "drive periods:" in line]
    assert checks[-1] == f"{5 + result.n_periods} drive periods: stop"
    assert len(checks) == 1 or result.n_periods <= 60  # 20, then at least 10 more per check


@pytest.mark.engine
def test_an_unreachable_target_runs_to_the_cap_and_says_so(tmp_path):
    config = _config(target_error=1e-9, max_periods=60)
    result = simulate(config, tmp_path / "r")
    assert result.stop_reason == stopping.CAP_REACHED and result.n_periods == 60
    series = TimeSeries.load(RunDir(tmp_path / "r").timeseries)
    assert len(series) == (5 + 60) * config.samples_per_period
    assert result.steps == timestep.total_steps_for(config, 60) == timestep.time_grid(config).total_steps


@pytest.mark.engine
def test_a_run_stopped_early_equals_a_fixed_run_of_that_length(tmp_path):
    """The drive goes on in pieces, so an adaptive run is the fixed-length run it stopped at."""
    adaptive_run = simulate(_config(target_error=0.02, max_periods=400), tmp_path / "a")
    assert adaptive_run.stop_reason == stopping.TARGET_REACHED and 20 < adaptive_run.n_periods < 400
    assert adaptive_run.m_over_mp_err <= 0.02
    fixed = simulate(_config(periods=adaptive_run.n_periods), tmp_path / "f")
    assert fixed.stop_reason == "" and fixed.n_periods == adaptive_run.n_periods
    for name in ("m_over_mp", "m_over_mp_err", "eta_over_mass_ratio", "n_eff_m", "steps"):
        assert getattr(adaptive_run, name) == getattr(fixed, name), name
    log = (tmp_path / "a" / "native.log").read_text()
    assert "drive periods: on to" in log and "drive periods: stop" in log
    # a reanalysis of the record says the same, stop reason included
    before = json.loads((tmp_path / "a" / "result.json").read_text())
    assert reanalyse(tmp_path / "a").to_dict() == before


@pytest.mark.parametrize("changes, field", [
    (dict(max_periods=100), "max_periods"),
    (dict(target_error=0.01, max_periods=10), "max_periods"),
    (dict(target_error=-1.0), "target_error"),
])
def test_bad_adaptive_settings_are_refused_by_name(changes, field):
    base = dict(engine="native", periods=20)
    base.update(changes)
    with pytest.raises(ConfigError) as err:
        engines.check_supported(small_config(**base))  # the schema, then what the engine can do
    assert err.value.parameter == field


def test_the_default_cap_is_the_papers_run_length():
    config = small_config(engine="native", frequency_hz=160.0, periods=20, transient=20, target_error=0.01)
    assert config.planned_periods == 2099 - 20  # floor(13.12 s x 160 Hz) drive periods in all


@pytest.mark.engine
def test_campaigns_take_target_error_and_max_periods(tmp_path):
    path = tmp_path / "a.toml"
    path.write_text("""
[base]
engine = "native"
confinement = "q1d"
frequency_hz = 160
periods = 20
transient = 5
samples_per_period = 50
settle_s = 0.002
settle_check = false
max_periods = 60
[sweep]
accel_g = [3.0, 6.0]
target_error = [1.0, 1e-9]
""")
    assert cli("campaign", "run", str(path), "--workers", "2").returncode == 0
    assert cli("campaign", "collect", str(path)).returncode == 0
    frame = pd.read_csv(output_dir(path) / "a.csv")
    assert len(frame) == 4 and (frame["status"] == "complete").all()
    loose, tight = frame[frame["target_error"] == 1.0], frame[frame["target_error"] == 1e-9]
    assert (loose["n_periods"] < 60).all() and (loose["stop_reason"] == stopping.TARGET_REACHED).all()
    assert (tight["n_periods"] == 60).all() and (tight["stop_reason"] == stopping.CAP_REACHED).all()
    status = cli("campaign", "status", str(path))
    assert "4 complete" in status.stdout, status.stdout
    assert cli("campaign", "verify", str(path)).returncode == 0
