"""The engines on a real structure: driven sideways, by a force, through several modes; each against its
theory (docs/model.md: the sideways sphere; docs/design.md: the modal form). The native engine for every
check, LIGGGHTS for the horizontal rigid limit and the modes' rigid load (its own checks against theory and
against the native engine step for step: test_liggghts_structure.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pdsim import run
from pdsim.analysis import rolling
from pdsim.model import contact, modes
from pdsim.model.config import RunConfig
from pdsim.model.primary import PrimarySystem

pytestmark = pytest.mark.engine

EMPTY = dict(confinement="3d", frequency_hz=20.0, periods=10, transient=30, settle_s=0.0, particles=0,
             engine="native", samples_per_period=50)
PRIMARY_MODE = modes.of_primary(PrimarySystem()).to_dict()
"""The paper's primary as one mode: phi = 1/sqrt(M), Gamma = sqrt(M)."""
TWO_MODES = [{"frequency_hz": 15.0, "damping_ratio": 0.02, "shape": 0.6, "participation": 1.2},
             {"frequency_hz": 55.0, "damping_ratio": 0.01, "shape": -0.45, "participation": 0.5}]


def _series(path):
    return np.load(path / "timeseries.npz")


def test_a_force_on_the_empty_primary_gives_its_receptance(tmp_path):
    config = RunConfig(**EMPTY, primary={"excitation": "force", "force_amplitude_N": 5.0})
    result = run.simulate(config, tmp_path / "force")
    p, w = config.primary, config.omega_rad_s
    receptance = 1.0 / complex(p.stiffness_N_m - p.mass_kg * w * w, w * p.damping_N_s_m)
    assert result.valid
    assert result.force_amplitude_N == 5.0
    assert result.receptance_m_N == pytest.approx(abs(receptance), rel=1e-4)
    assert result.receptance_phase_rad == pytest.approx(np.angle(receptance), abs=1e-4)
    assert result.measured_accel_g == pytest.approx(5.0 * w * w * abs(receptance) / 9.8, rel=1e-4)
    assert abs(result.m_kg) < 1e-4 * p.mass_kg  # an empty box adds nothing


def test_accel_g_on_a_force_driven_primary_is_the_force_of_the_rigid_load(tmp_path):
    """--accel maps onto a force through the rigidly loaded primary: the run moves with that A_gamma."""
    config = RunConfig(**EMPTY, accel_g=0.5, primary={"excitation": "force"})
    result = run.simulate(config, tmp_path / "force")
    assert result.measured_accel_g == pytest.approx(0.5, rel=1e-4)


@pytest.mark.parametrize("particles", [0, 20])
def test_one_mode_of_the_primary_is_the_primary_to_rounding(tmp_path, particles):
    """phi = 1/sqrt(M), Gamma = sqrt(M): the engine integrates sqrt(M) z with the primary's own equation, so
    the box's path is the primary's to rounding; with spheres, over the first period, before the bed's
    collisions amplify the rounding (by ~1e4 a period here)."""
    given = dict(EMPTY, periods=2, transient=1, particles=particles, settle_s=0.02 if particles else 0.0,
                 settle_check=False, accel_g=2.0)
    run.simulate(RunConfig(**given), tmp_path / "primary")
    run.simulate(RunConfig(**given, primary={"modes": [PRIMARY_MODE]}), tmp_path / "mode")
    a, b = _series(tmp_path / "primary"), _series(tmp_path / "mode")
    first = slice(0, EMPTY["samples_per_period"])
    for name in ("z_m", "zdot_m_s", "fp_floor_N"):
        scale = max(np.abs(a[name]).max(), 1e-30)
        assert np.abs(a[name] - b[name])[first].max() <= 1e-11 * scale, name
    if not particles:
        assert np.abs(a["z_m"] - b["z_m"]).max() <= 1e-12 * np.abs(a["z_m"]).max()


def _sphere_on_the_floor(axis: str, frequency_hz: float) -> RunConfig:
    return RunConfig(confinement="3d", frequency_hz=frequency_hz, accel_g=0.3, periods=20, transient=40,
                     settle_s="auto", particles=1, engine="native", samples_per_period=100, drive_axis=axis,
                     primary={"modes": [PRIMARY_MODE]})


@pytest.mark.parametrize("axis, frequency_hz", [("x", 20.0), ("y", 600.0)])
def test_a_sphere_on_the_floor_driven_sideways_is_the_closed_form(tmp_path, axis, frequency_hz):
    """Eq. (7)'s viscous regime: m~ = m_r / (1 + i w tau), m_r = 2m/7 (docs/model.md), read on the primary
    as one mode (whose F = M gamma - F_p holds no sampling bias); w tau = 0.03 and 0.86."""
    config = _sphere_on_the_floor(axis, frequency_hz)
    result = run.simulate(config, tmp_path / axis)
    wall = contact.wall_pair(config)
    mass, radius = config.material.particle_mass_kg, config.material.radius_m
    overlap = rolling.static_overlap_m(wall.k_n_N_m32, mass, config.primary.gravity_m_s2)
    load = rolling.apparent_mass_kg(config.omega_rad_s, mass, radius, wall.gamma_s, overlap)
    m, eta = rolling.apparent_mass_and_loss(config.primary.mass_kg, load)
    assert result.valid, result.invalid_reason
    assert result.m_kg == pytest.approx(m, rel=0.01)
    assert result.eta == pytest.approx(eta, rel=0.01)
    # the sphere rolls: 2/7 of its mass at w tau << 1, not all of it
    assert result.m_over_mp < 0.3


@pytest.mark.parametrize("engine", ["native", "liggghts"])
def test_a_row_that_cannot_move_in_its_box_moves_with_it(tmp_path, engine):
    """The horizontal rigid limit: five spheres in a row along x between the box's x walls, 30 nm of play in
    all, cannot move against the box, so m -> m_p and eta -> 0."""
    d, n, play = 0.006, 5, 1.000001
    rows = tmp_path / "row.txt"
    rows.write_text("".join(f"{(0.5 + i) * d * play!r} {0.525 * d!r} {0.5 * d!r}\n" for i in range(n)))
    config = RunConfig(confinement="q2d", frequency_hz=20.0, accel_g=2.0, periods=20, transient=20,
                       settle_s="auto", particles=n, engine=engine, samples_per_period=100, drive_axis="x",
                       box_m=(n * d * play, 1.05 * d), grains={"packing": "file", "positions_file": str(rows)},
                       primary={"modes": [PRIMARY_MODE]})
    result = run.simulate(config, tmp_path / "row")
    assert result.valid, result.invalid_reason
    assert result.m_over_mp == pytest.approx(1.0, abs=1e-3)
    assert abs(result.eta_over_mass_ratio) < 1e-3


@pytest.mark.parametrize("excitation, engine", [("base", "native"), ("force", "native"), ("base", "liggghts")])
def test_two_modes_carry_a_rigid_load_as_their_frf(tmp_path, excitation, engine):
    """A sphere resting on the floor at A_gamma = 0.5 g is a rigid load m: the point's motion is the modal
    FRF's with that load at the point (modes.point_response, Sherman-Morrison over the modes)."""
    level = {"base": {"amplitude_m": 2e-4}, "force": {}}[excitation]
    primary = {"modes": TWO_MODES, "excitation": excitation}
    if excitation == "force":
        primary["force_amplitude_N"] = 0.5
    config = RunConfig(confinement="3d", frequency_hz=25.0, periods=10, transient=60, settle_s="auto", particles=1,
                       engine=engine, samples_per_period=50, primary=primary, **level)
    result = run.simulate(config, tmp_path / excitation)
    table = [modes.Mode(**m) for m in TWO_MODES]
    w, load = config.omega_rad_s, config.particles_mass_kg
    if excitation == "base":
        point = modes.point_response(table, w, load, base_amplitude_m=2e-4)
    else:
        point = modes.point_response(table, w, load, force_N=0.5, force_shapes=[m.participation for m in table])
    assert result.valid, result.invalid_reason
    assert result.measured_accel_g < 1.0  # the sphere stays on the floor
    assert result.measured_accel_g == pytest.approx(w * w * abs(point) / 9.8, rel=2e-4)
    assert result.m_over_mp == pytest.approx(1.0, abs=2e-3)


def test_a_force_on_the_primary_with_a_rigid_load(tmp_path):
    """1 / (K - (M + m) w^2 + i w C): a resting sphere moves with the force-driven primary."""
    config = RunConfig(confinement="3d", frequency_hz=20.0, periods=10, transient=40, settle_s="auto", particles=1,
                       engine="native", samples_per_period=50,
                       primary={"excitation": "force", "force_amplitude_N": 10.0})
    result = run.simulate(config, tmp_path / "force")
    p, w, m = config.primary, config.omega_rad_s, config.particles_mass_kg
    receptance = 1.0 / complex(p.stiffness_N_m - (p.mass_kg + m) * w * w, w * p.damping_N_s_m)
    assert result.valid, result.invalid_reason
    assert result.receptance_m_N == pytest.approx(abs(receptance), rel=1e-4)
    assert result.measured_accel_g == pytest.approx(10.0 * w * w * abs(receptance) / 9.8, rel=1e-4)
    assert math.isfinite(result.eta)
