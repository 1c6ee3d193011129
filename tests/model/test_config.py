"""Validation before anything is launched, and the derived values."""

import math

import pytest

from pdsim.model import primary
from pdsim.model.config import RunConfig
from pdsim.model.timestep import PAPER_DT_S
from pdsim import engines
from pdsim.errors import ConfigError
from pdsim.model import contact, drive, timestep
from tests.conftest import small_config


@pytest.mark.parametrize(
    "changes, parameter, words",
    [
        ({"confinement": "2d"}, "confinement", "unknown"),
        ({"frequency_hz": 0.0}, "frequency_hz", "> 0"),
        ({"frequency_hz": -5.0}, "frequency_hz", "> 0"),
        ({"frequency_hz": "160"}, "frequency_hz", "must be a number"),
        ({"frequency_hz": 1e308}, "frequency_hz", "non-finite"),
        ({"frequency_hz": 1e-30}, "dt", "time steps"),
        ({"accel_g": -1.0}, "accel_g", "> 0"),
        ({"accel_g": None, "amplitude_m": 0.0}, "amplitude_m", "> 0"),
        ({"amplitude_m": 1e-4}, "accel_g/amplitude_m", "exactly one"),
        ({"periods": 0}, "periods", ">= 1"),
        ({"periods": 2.5}, "periods", "whole"),
        ({"periods": True}, "periods", "whole"),
        ({"transient": -1}, "transient", ">= 0"),
        ({"particles": -3}, "particles", ">= 0"),
        ({"box_m": (0.005, 0.02)}, "box_m", "not wider than a particle"),
        ({"box_m": (0.02,)}, "box_m", "two numbers"),
        ({"dt": 5e-6}, "dt", "contact time"),
        ({"dt": 1e-300}, "dt", "time steps"),
        ({"dt": "fast"}, "dt", "paper"),
        ({"dt": -1e-7}, "dt", "positive"),
        ({"drive": "shaker"}, "drive", "unknown"),
        ({"engine": "lammps"}, "engine", "liggghts"),
        ({"blocks": 9}, "blocks", "periods"),
        ({"damping_factor": -1.0}, "damping_factor", ">= 0"),
        ({"settle_s": float("nan")}, "settle_s", "finite"),
        ({"colour": "red"}, "colour", "not a known field"),
        ({"primary": {"mass_kg": -1.0}}, "primary.mass_kg", "> 0"),
        ({"primary": {"mass_kg": 0.0}}, "primary.mass_kg", "> 0"),
        ({"primary": {"stiffness_N_m": 0.0}}, "primary.stiffness_N_m", "> 0"),
        ({"primary": {"gravity_m_s2": -9.8}}, "primary.gravity_m_s2", "> 0"),
        ({"material": {"poisson_ratio": 0.7}}, "material.poisson_ratio", "< 0.5"),
        ({"material": {"poisson_ratio": -1.0}}, "material.poisson_ratio", "> -1"),
        ({"material": {"friction": -0.1}}, "material.friction", ">= 0"),
        ({"material": {"friction": float("inf")}}, "material.friction", "finite"),
        ({"material": {"radius_m": 0.0}}, "material.radius_m", "> 0"),
        ({"material": {"density_kg_m3": -8030.0}}, "material.density_kg_m3", "> 0"),
        ({"material": {"youngs_modulus_pa": 0.0}}, "material.youngs_modulus_pa", "> 0"),
        ({"material": {"colour": "red"}}, "material.colour", "not a known field"),
    ],
)
def test_bad_input_names_the_parameter_and_the_reason(changes, parameter, words):
    with pytest.raises(ConfigError) as err:
        engines.check_supported(small_config(**changes))  # the schema, then the engine registry
    assert err.value.parameter == parameter
    assert words in str(err.value)


def test_period_holds_whole_steps_and_samples_and_dt_never_grows():
    for dt in ("paper", "auto", 1e-7):
        c = small_config(dt=dt, samples_per_period=200)
        assert timestep.time_grid(c).steps_per_period == timestep.time_grid(c).steps_per_sample * 200
        assert timestep.time_grid(c).dt_s * timestep.time_grid(c).steps_per_period == pytest.approx(c.period_s, rel=1e-15)
        assert timestep.time_grid(c).dt_s <= timestep.requested_dt_s(c)
        assert timestep.time_grid(c).settle_steps % timestep.time_grid(c).steps_per_sample == 0
    assert timestep.requested_dt_s(small_config(dt="paper")) == PAPER_DT_S


def test_auto_dt_resolves_the_contact():
    c = small_config(dt="auto")
    assert timestep.contact_time_s(c) / timestep.time_grid(c).dt_s >= 20  # AUTO_DT_CONTACT_FRACTION, docs/timestep.md


def test_paper_particle_mass_and_confinement_defaults():
    c3 = RunConfig("3d", 160.0, accel_g=3.0)
    assert c3.n_particles == 250
    assert c3.particles_mass_kg == pytest.approx(0.227, abs=5e-4)  # Table 1
    assert c3.box_size_m == pytest.approx((6.1 * 0.006, 6.1 * 0.006))
    q1 = RunConfig("q1d", 160.0, accel_g=3.0)
    assert q1.n_particles == 15 and contact.wall_pair(q1).gamma_n == pytest.approx(10 * 3.66e3)
    assert RunConfig("q2d", 8.0, accel_g=3.0).box_size_m[1] == pytest.approx(16.1 * 0.006)


def test_amplitude_for_accel_follows_the_rigid_linear_response():
    c = RunConfig("3d", 160.0, accel_g=3.4)
    accel = primary.accel_for_base_amplitude(c.primary, c.particles_mass_kg, c.omega_rad_s, drive.amplitude_m(c))
    assert accel == pytest.approx(3.4 * 9.8, rel=1e-12)
    kin = RunConfig("3d", 160.0, accel_g=3.4, drive="kinematic")
    assert drive.amplitude_m(kin) * kin.omega_rad_s**2 == pytest.approx(3.4 * 9.8)


def test_low_accel_warns_about_static_friction():
    assert any("static friction" in w for w in small_config(accel_g=0.5).warnings())
    assert small_config(accel_g=3.0).warnings() == []


def test_round_trip_through_a_dict():
    c = small_config(box_m=(0.0068, 0.0071), dt=2e-7)
    assert RunConfig.from_dict(c.to_dict()) == c


def test_natural_frequency_of_the_paper():
    assert small_config().primary.natural_frequency_hz == pytest.approx(15.16, abs=0.01)
    assert math.isclose(primary.static_position_m(small_config().primary, 0.0), -2.37 * 9.8 / 21500)


def test_blocks_default_to_at_most_ten_and_short_runs_are_allowed():
    assert small_config(periods=5, blocks=None).n_blocks == 5
    assert small_config(periods=50, blocks=None).n_blocks == 10
    assert small_config(periods=50, blocks=4).n_blocks == 4


def test_damping_factor_defaults_to_the_confinement_and_can_be_set():
    q1d = RunConfig(confinement="q1d", frequency_hz=160.0, accel_g=3.0)
    assert q1d.damping == 10.0 and contact.particle_pair(q1d).gamma_n == pytest.approx(10 * 3.66e3)
    one = q1d.replace(damping_factor=1.0)
    assert contact.particle_pair(one).gamma_n == pytest.approx(3.66e3) and contact.wall_pair(one).gamma_s == pytest.approx(1.098e4)
    assert RunConfig(confinement="3d", frequency_hz=160.0, accel_g=3.0).damping == 1.0


def test_a_config_is_frozen_and_replace_validates():
    c = small_config()
    with pytest.raises(Exception):
        c.periods = 3
    with pytest.raises(ConfigError, match="periods"):
        c.replace(periods=0)


def test_a_time_step_as_a_fraction_of_the_contact_time():
    base = dict(confinement="q1d", frequency_hz=160.0, accel_g=3.4)
    auto = RunConfig(**base)
    assert timestep.time_grid(RunConfig(**base, dt="contact/20")).dt_s == timestep.time_grid(auto).dt_s  # auto's fraction
    fiftieth = RunConfig(**base, dt="contact/50")
    assert timestep.requested_dt_s(fiftieth) == pytest.approx(timestep.contact_time_s(auto) / 50)
    assert timestep.time_grid(fiftieth).dt_s <= timestep.requested_dt_s(fiftieth)  # rounded down to whole steps per sample
    for bad in ("contact/0", "contact/x", "contact/inf", "contacts/20"):
        with pytest.raises(ConfigError, match="contact/N"):
            RunConfig(**base, dt=bad)
    with pytest.raises(ConfigError, match="1/10 of the Hertz contact time"):
        RunConfig(**base, dt="contact/5")
