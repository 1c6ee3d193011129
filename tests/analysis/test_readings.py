"""The readings the paper leaves open (pdsim.analysis.readings), on real native runs: Eq. (11)'s m is the
run's own; the walls' in-phase reading is the same apparent mass to order eta^2; an empty box gives
nothing from its walls; a bed that rides with its box is its whole mass every way."""

from __future__ import annotations

import pytest

from pdsim.analysis import readings
from pdsim.rundir.layout import RunDir
from pdsim.rundir.timeseries import TimeSeries
from pdsim.run import simulate
from tests.conftest import small_config

pytestmark = pytest.mark.engine


def _read(config, path):
    result = simulate(config.replace(engine="native"), path)
    return result, readings.of_series(TimeSeries.load(RunDir(path).timeseries), config.replace(engine="native"))


def test_eq11_is_the_runs_own_m_and_the_walls_give_the_same_mass_to_order_eta_squared(tmp_path):
    config = small_config(accel_g=6.0, periods=20, transient=4, blocks=4)
    result, read = _read(config, tmp_path)
    assert read.m_spring_kg == pytest.approx(result.m_kg, rel=1e-9, abs=1e-12)
    assert read.m_spring_err_kg == pytest.approx(result.m_err_kg, rel=1e-6)
    mp = config.particles_mass_kg
    # P_1 = M gamma_1 - F_1, to the sampling's difference between window means and point samples
    assert abs(read.m_walls_kg - read.m_spring_kg) <= 0.02 * mp + 3 * read.m_walls_err_kg
    assert read.m_walls_magnitude_kg >= abs(read.m_walls_kg)
    assert read.accel_measured_g == pytest.approx(result.measured_accel_g, rel=1e-9)
    assert read.accel_drive_g == 6.0


def test_an_empty_box_has_nothing_on_its_walls(tmp_path):
    _, read = _read(small_config(particles=0, periods=4, transient=0), tmp_path)
    assert read.m_walls_kg == 0.0 and read.m_walls_magnitude_kg == 0.0 and abs(read.m_spring_kg) < 1e-5


def test_a_bed_riding_with_its_box_is_its_whole_mass_every_way(tmp_path):
    config = small_config(accel_g=0.3, periods=8, transient=2, blocks=4, settle_s=0.1)
    _, read = _read(config, tmp_path)
    fractions = readings.as_fractions(read, config.particles_mass_kg)
    for name in ("m_spring_over_mp", "m_walls_over_mp", "m_walls_magnitude_over_mp"):
        assert fractions[name] == pytest.approx(1.0, abs=0.05), name
