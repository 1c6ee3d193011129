"""Validation before anything is launched, and the derived values."""

import math

import pytest

from pdsim import primary
from pdsim.config import PAPER_DT_S, RunConfig
from pdsim.errors import ConfigError
from tests.conftest import small_config


@pytest.mark.parametrize(
    "changes, parameter, words",
    [
        ({"confinement": "2d"}, "confinement", "unknown"),
        ({"frequency_hz": 0.0}, "frequency", "positive"),
        ({"frequency_hz": -5.0}, "frequency", "positive"),
        ({"accel_g": -1.0}, "accel", "positive"),
        ({"accel_g": None, "amplitude_m": 0.0}, "amplitude", "positive"),
        ({"amplitude_m": 1e-4}, "accel/amplitude", "exactly one"),
        ({"periods": 0}, "periods", "positive"),
        ({"periods": 2.5}, "periods", "whole"),
        ({"transient": -1}, "transient", "non-negative"),
        ({"particles": -3}, "particles", "non-negative"),
        ({"box_m": (0.005, 0.02)}, "box", "not wider than a particle"),
        ({"dt": 5e-6}, "dt", "contact time"),
        ({"dt": "fast"}, "dt", "paper"),
        ({"drive": "shaker"}, "drive", "unknown"),
        ({"blocks": 9}, "blocks", "periods"),
    ],
)
def test_bad_input_names_the_parameter_and_the_reason(changes, parameter, words):
    with pytest.raises(ConfigError) as err:
        small_config(**changes)
    assert err.value.parameter == parameter
    assert words in str(err.value)


def test_period_holds_whole_steps_and_samples_and_dt_never_grows():
    for dt in ("paper", "auto", 1e-7):
        c = small_config(dt=dt, samples_per_period=200)
        assert c.steps_per_period == c.steps_per_sample * 200
        assert c.dt_s * c.steps_per_period == pytest.approx(c.period_s, rel=1e-15)
        assert c.dt_s <= c.requested_dt_s
        assert c.settle_steps % c.steps_per_sample == 0
    assert small_config(dt="paper").requested_dt_s == PAPER_DT_S


def test_auto_dt_resolves_the_contact():
    c = small_config(dt="auto")
    assert c.contact_time_s / c.dt_s >= 50


def test_paper_particle_mass_and_confinement_defaults():
    c3 = RunConfig("3d", 160.0, accel_g=3.0)
    assert c3.n_particles == 250
    assert c3.particles_mass_kg == pytest.approx(0.227, abs=5e-4)  # Table 1
    assert c3.box_size_m == pytest.approx((6.1 * 0.006, 6.1 * 0.006))
    q1 = RunConfig("q1d", 160.0, accel_g=3.0)
    assert q1.n_particles == 15 and q1.pair_wall.gamma_n == pytest.approx(10 * 3.66e3)
    assert RunConfig("q2d", 8.0, accel_g=3.0).box_size_m[1] == pytest.approx(16.1 * 0.006)


def test_amplitude_for_accel_follows_the_rigid_linear_response():
    c = RunConfig("3d", 160.0, accel_g=3.4)
    accel = primary.accel_for_base_amplitude(c.primary, c.particles_mass_kg, c.omega_rad_s, c.drive_amplitude_m)
    assert accel == pytest.approx(3.4 * 9.8, rel=1e-12)
    kin = RunConfig("3d", 160.0, accel_g=3.4, drive="kinematic")
    assert kin.drive_amplitude_m * kin.omega_rad_s**2 == pytest.approx(3.4 * 9.8)


def test_low_accel_warns_about_static_friction():
    assert any("static friction" in w for w in small_config(accel_g=0.5).warnings())
    assert small_config(accel_g=3.0).warnings() == []


def test_round_trip_through_a_dict():
    c = small_config(box_m=(0.0068, 0.0071), dt=2e-7)
    assert RunConfig.from_dict(c.to_dict()) == c


def test_natural_frequency_of_the_paper():
    assert small_config().primary.natural_frequency_hz == pytest.approx(15.16, abs=0.01)
    assert math.isclose(primary.static_position_m(small_config().primary, 0.0), -2.37 * 9.8 / 21500)
