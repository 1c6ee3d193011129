"""The real LIGGGHTS binary against theory: empty box, single bounce, static deflection, a short run.

Each run is kept short (seconds); long runs belong in campaigns.
"""

import numpy as np
import pytest

from pdsim.model import contact, primary
from pdsim.run import simulate
from pdsim.rundir.timeseries import TimeSeries
from pdsim.rundir.layout import RunDir
from tests.conftest import needs_liggghts, small_config
from tests.engine_util import flight_fits

pytestmark = [needs_liggghts, pytest.mark.liggghts]


@pytest.mark.parametrize("frequency, accel", [(160.0, 3.0), (8.0, 4.6)])
def test_empty_box_adds_no_mass_and_no_loss(tmp_path, frequency, accel):
    config = small_config(frequency_hz=frequency, accel_g=accel, particles=0, periods=2, transient=0)
    result = simulate(config, tmp_path)
    assert abs(result.m_kg) < 1e-3 and abs(result.eta) < 1e-3
    # the coupling is exact, so in fact far better than that
    assert abs(result.m_kg) < 1e-5 and abs(result.eta) < 1e-5
    # the rigid linear response with M alone predicts the acceleration
    assert result.measured_accel_g == pytest.approx(accel, rel=1e-4)
    assert result.mean_z_m == pytest.approx(primary.static_position_m(config.primary, 0.0), rel=1e-6)


def crossing_speed(a, b, g, height, t_near):
    """Speed of the parabola where it crosses ``height``, at the root closest to ``t_near``."""
    roots = np.roots([-0.5 * g, b, a - height])
    t = roots[np.argmin(abs(roots - t_near))].real
    return abs(b - g * t)


@pytest.mark.parametrize("confinement, dt", [("3d", "auto"), ("q1d", "auto"), ("3d", 1e-7)])
def test_single_bounce_restitution_is_kuwabara_kono(tmp_path, confinement, dt):
    # one sphere dropped 2 cm on a floor that does not move (kinematic drive, nanometre amplitude)
    config = small_config(
        confinement=confinement, particles=1, drive="kinematic", accel_g=None, amplitude_m=1e-9,
        frequency_hz=20.0, periods=4, transient=0, blocks=2, samples_per_period=1000, settle_s=0.0,
        drop_height_m=0.02, dt=dt,
    )
    simulate(config, tmp_path)
    series = TimeSeries.load(RunDir(tmp_path).timeseries)
    g = config.primary.gravity_m_s2
    floor = series.meta["z0_m"]
    height = floor + config.material.radius_m
    t, z = series.column("t_s"), series.column("z_low_m")
    fits = flight_fits(t, z, series.column("fp_floor_N"), g)
    assert len(fits) >= 2, "expected a fall and a rebound"
    (a1, b1, _, end1), (a2, b2, start2, _) = fits[:2]
    v_in = crossing_speed(a1, b1, g, height, end1)
    v_out = crossing_speed(a2, b2, g, height, start2)
    expected = contact.restitution_coefficient(contact.wall_pair(config), v_in)
    assert v_in == pytest.approx(np.sqrt(2 * g * (z[0] - height)), rel=2e-3)
    # the damping force sees the half-step velocity: e converges as O(dt), 0.5 % at dt auto for the x10 column
    tolerance = 2e-3 if dt == 1e-7 else 1e-2
    assert v_out / v_in == pytest.approx(expected, rel=tolerance)


@pytest.mark.parametrize("confinement", ["q1d", "3d"])
def test_static_deflection_carries_the_weight_of_the_spheres(tmp_path, confinement):
    # the default settling (0.1 s with drag) leaves the bed at rest when the mass is released
    config = small_config(confinement=confinement, accel_g=0.3, periods=4, transient=1, blocks=4, settle_s=0.1)
    result = simulate(config, tmp_path)
    shift = config.particles_mass_kg * config.primary.gravity_m_s2 / config.primary.stiffness_N_m
    assert result.static_z_m == pytest.approx(-(config.primary.mass_kg + config.particles_mass_kg) * 9.8 / 21500)
    assert abs(result.mean_z_m - result.static_z_m) < 0.02 * shift
    assert result.mean_fp_N == pytest.approx(result.weight_N, rel=0.01)
    # below 1 g the bed rides with the box: nearly the whole m_p, almost no loss
    assert result.m_over_mp == pytest.approx(1.0, abs=0.05)
    assert abs(result.eta_over_mass_ratio) < 0.05


def test_short_coupled_q1d_run_at_160hz(tmp_path):
    config = small_config(periods=10, transient=5, blocks=5, samples_per_period=100)
    result = simulate(config, tmp_path)
    assert result.valid
    assert 0.0 < result.m_over_mp < 1.0
    assert result.eta > 0.0
    assert 2.5 < result.measured_accel_g < 3.5
    assert (RunDir(tmp_path).result).exists()


def test_tall_narrow_walls_are_accepted_by_liggghts(tmp_path):
    """At 8 Hz and 10.78 g the q1d column's walls rise some 40 widths, with triangle angles near 0.1
    degree, below LIGGGHTS's default curvature: the deck sets a smaller one (it stopped with 'Bad
    mesh' before), and the spheres keep touching the walls."""
    from pdsim.engines.liggghts import deck
    from pdsim import model

    config = small_config(frequency_hz=8.0, accel_g=10.78, periods=1, transient=0, blocks=1, samples_per_period=8,
                          engine="liggghts")
    assert " curvature 1e-05" in deck.render(model.setup(config))["in.pdsim"]
    assert " curvature" not in deck.render(model.setup(small_config(engine="liggghts")))["in.pdsim"]
    result = simulate(config, tmp_path)
    assert result.valid and 9.0 < result.measured_accel_g < 12.5
