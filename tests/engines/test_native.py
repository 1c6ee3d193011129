"""The native engine: against LIGGGHTS step for step, and against theory on its own.

Deterministic runs (one sphere, or a few dozen over a few periods before the
chaos of many contacts has amplified rounding) must follow LIGGGHTS's
trajectories to a tight tolerance: both engines integrate the same discrete
equations, so they differ only by the order of floating-point operations.
"""

import math

import numpy as np
import pytest

from pdsim.model import contact, primary
from pdsim.analysis import ibbm
from pdsim.model.config import RunConfig
from pdsim.model.material import Material
from pdsim.errors import ConfigError
from pdsim.rundir.layout import RunDir
from pdsim.run import simulate
from pdsim.rundir.timeseries import TimeSeries
from pdsim.model import timestep
from tests.conftest import needs_liggghts, small_config
from tests.engine_util import COLUMN, raw_columns

BOX_TOL_M = 1e-10
"""Box position: the mass integration is the same to rounding."""
SPHERE_TOL_M = 1e-9
"""Lowest and highest sphere centre (R = 3 mm): a millionth of a radius after several impacts."""
FORCE_TOL_N = 1e-4
"""Window means of F_p (peaks of 1-15 N at these sizes)."""


def _impacts(raw: np.ndarray) -> np.ndarray:
    """Samples whose window is the first to see a floor force after a window without one."""
    pressed = raw[:, COLUMN["fp_floor_N"]] < 0.0
    return np.flatnonzero(pressed[1:] & ~pressed[:-1]) + 1


@needs_liggghts
@pytest.mark.liggghts
@pytest.mark.parametrize(
    "confinement, particles, drive, limit_force",
    [("1d", 1, "coupled", False), ("q1d", 1, "kinematic", False), ("q1d", 1, "coupled", True),
     ("q2d", 40, "kinematic", False), ("3d", 40, "coupled", False)],
)
def test_trajectories_follow_liggghts_step_for_step(tmp_path, confinement, particles, drive, limit_force):
    # 3d with 40 spheres: sphere-sphere and lateral-wall contacts, friction and rotation all enter;
    # limitForce (no attraction at the end of a contact) moves one sphere by ~1e-4 m in these periods
    config = small_config(
        confinement=confinement, particles=particles, drive=drive, accel_g=3.4, periods=6, transient=0,
        blocks=2, samples_per_period=100, settle_s=0.002, settle_check=False, limit_force=limit_force,
    )
    native = raw_columns(config.replace(engine="native"), tmp_path / "native")
    reference = raw_columns(config, tmp_path / "liggghts")
    impacts = _impacts(reference)
    assert len(impacts) >= 3, "the comparison must span several impacts"
    np.testing.assert_array_equal(_impacts(native), impacts)
    np.testing.assert_array_equal(native[:, COLUMN["t_s"]], reference[:, COLUMN["t_s"]])
    for name, tol in (("z_m", BOX_TOL_M), ("floor_ref_m", BOX_TOL_M), ("z_low_m", SPHERE_TOL_M),
                      ("z_high_m", SPHERE_TOL_M), ("fp_floor_N", FORCE_TOL_N), ("fp_wall_N", FORCE_TOL_N)):
        k = COLUMN[name]
        assert np.abs(native[:, k] - reference[:, k]).max() <= tol, name
    if confinement == "3d":
        assert np.abs(reference[:, COLUMN["fp_wall_N"]]).max() > 1e-3, "the lateral walls should be touched"


def _rebound_ratio(config: RunConfig, path) -> tuple[float, float]:
    """(measured e, Eq. 6 e) of the first bounce of a sphere dropped on a floor at rest.

    e from the heights: the apex after the bounce over the drop height, both
    above the contact height; Eq. 6's e from the contact ODE at the impact speed.
    """
    simulate(config, path)
    series = TimeSeries.load(RunDir(path).timeseries)
    g = config.primary.gravity_m_s2
    touch = series.meta["z0_m"] + config.material.radius_m
    z = series.column("z_low_m")
    first = int(np.flatnonzero(series.column("fp_floor_N") < 0.0)[0])
    drop = z[0] - touch + 0.5 * g * series.column("t_s")[0] ** 2  # the sample is one interval into the fall
    rise = z[first:].max() - touch
    return math.sqrt(rise / drop), contact.restitution_coefficient(contact.wall_pair(config), math.sqrt(2 * g * drop))


@pytest.mark.engine
@pytest.mark.parametrize("confinement", ["1d", "3d"])
def test_bounce_on_a_resting_floor_has_the_restitution_of_eq6(tmp_path, confinement):
    # two dampings in one process: the compiled kernels take the coefficients as arguments,
    # so a second material must not run with the first one's values
    for k, scale in enumerate((1.0, 0.3)):
        material = Material(gamma_n=3.660e3 * scale, gamma_s=1.098e4 * scale)
        config = small_config(
            confinement=confinement, particles=1, drive="kinematic", accel_g=None, amplitude_m=1e-9,
            frequency_hz=20.0, periods=4, transient=0, blocks=2, samples_per_period=1000, settle_s=0.0,
            drop_height_m=0.02, material=material, engine="native", dt="contact/50",
        )
        measured, expected = _rebound_ratio(config, tmp_path / str(k))
        # the damping sees the half-step velocity: O(dt) in e, under 1 % at t_c/50, and under 2.5 %
        # at auto's t_c/20 (docs/timestep.md: no shift of m or eta is seen at the study's resolution)
        assert measured == pytest.approx(expected, rel=1e-2), scale
        coarse, _ = _rebound_ratio(config.replace(dt="auto"), tmp_path / f"auto{k}")
        assert coarse == pytest.approx(expected, rel=2.5e-2), scale


@pytest.mark.engine
@pytest.mark.parametrize("frequency, accel", [(160.0, 3.0), (8.0, 4.6)])
def test_native_empty_box_adds_no_mass_and_no_loss(tmp_path, frequency, accel):
    config = small_config(frequency_hz=frequency, accel_g=accel, particles=0, periods=2, transient=0,
                          engine="native")
    result = simulate(config, tmp_path)
    assert abs(result.m_kg) < 1e-5 and abs(result.eta) < 1e-5
    assert result.measured_accel_g == pytest.approx(accel, rel=1e-4)
    assert result.mean_z_m == pytest.approx(primary.static_position_m(config.primary, 0.0), rel=1e-6)


@pytest.mark.engine
@pytest.mark.parametrize("confinement", ["q1d", "3d"])
def test_native_static_deflection_carries_the_weight_of_the_spheres(tmp_path, confinement):
    config = small_config(confinement=confinement, accel_g=0.3, periods=4, transient=1, blocks=4, settle_s=0.1,
                          engine="native")
    result = simulate(config, tmp_path)
    shift = config.particles_mass_kg * config.primary.gravity_m_s2 / config.primary.stiffness_N_m
    assert abs(result.mean_z_m - result.static_z_m) < 0.02 * shift
    assert result.mean_fp_N == pytest.approx(result.weight_N, rel=0.01)
    assert result.m_over_mp == pytest.approx(1.0, abs=0.05)
    assert abs(result.eta_over_mass_ratio) < 0.05


def _inelastic_ball(accel_g: float) -> RunConfig:
    # the 1d column's x10 damping times 10 more: e < 0.01 from 0.05 to 1 m/s
    material = Material(gamma_n=3.660e4, gamma_s=1.098e5)
    return RunConfig("1d", 8.0, accel_g=accel_g, particles=1, drive="kinematic", periods=10, transient=5,
                     blocks=5, samples_per_period=400, settle_s=0.01, settle_check=False, material=material, engine="native")


def test_inelastic_ball_has_zero_restitution():
    pair = contact.wall_pair(_inelastic_ball(3.0))
    assert all(contact.restitution_coefficient(pair, v) < 0.01 for v in (0.05, 0.3, 1.0))


@pytest.mark.engine
def test_inelastic_ball_reproduces_eq12_where_its_motion_is_period_one(tmp_path):
    # Gamma = 3: one landing per period, the IBBM's periodic orbit
    result = simulate(_inelastic_ball(3.0), tmp_path)
    assert result.measured_accel_g == pytest.approx(3.0, rel=1e-6)
    assert result.eta_over_mass_ratio == pytest.approx(ibbm.loss_factor_over_mass_ratio(3.0), rel=5e-3)
    assert result.eta_over_mass_ratio_err < 1e-3  # periodic: every block the same


@pytest.mark.engine
def test_inelastic_ball_at_the_first_zero_of_eq12_dissipates_almost_nothing(tmp_path):
    # Gamma = 4.6: it lands every second period with (almost) the floor's velocity
    result = simulate(_inelastic_ball(4.6), tmp_path)
    assert abs(ibbm.loss_factor_over_mass_ratio(result.measured_accel_g)) < 1e-3
    assert abs(result.eta_over_mass_ratio) < 0.01 * ibbm.loss_factor_bound_over_mass_ratio(4.6)


@pytest.mark.engine
def test_native_run_directory_has_the_common_layout_and_no_liggghts_text(tmp_path):
    config = small_config(periods=2, transient=0, blocks=2, engine="native")
    result = simulate(config, tmp_path)
    run_dir = RunDir(tmp_path)
    for path in (run_dir.config, run_dir.native_log, run_dir.timeseries, run_dir.result):
        assert path.exists(), path
    assert sorted(p.name for p in tmp_path.iterdir()) == [".lock", ".pdsim-run", "config.json", "native.log", "periods.npz",
                                                          "result.json", "timeseries.npz"]
    series = TimeSeries.load(run_dir.timeseries)
    assert len(series) == timestep.time_grid(config).drive_steps // timestep.time_grid(config).steps_per_sample
    assert series.meta["engine"] == result.engine == "native"
    assert series.meta["loop_s"][0] > 0 and series.meta["settle_ke_J"] >= 0
    assert "neighbour-list builds" in run_dir.native_log.read_text()


@pytest.mark.engine
def test_a_native_run_into_an_old_liggghts_directory_leaves_no_stale_deck(tmp_path):
    # an unfinished LIGGGHTS run of pdsim's (marked, no result): the native run may take it over
    for name in (".pdsim-run", "in.pdsim", "floor.stl", "walls.stl", "samples.txt", "stdout.txt", "log.liggghts"):
        (tmp_path / name).write_text("from an earlier LIGGGHTS run\n")
    simulate(small_config(periods=2, transient=0, engine="native"), tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [".lock", ".pdsim-run", "config.json", "native.log", "periods.npz",
                                                          "result.json", "timeseries.npz"]


def test_native_time_step_above_a_tenth_of_the_contact_time_is_refused():
    with pytest.raises(ConfigError, match="contact time"):
        small_config(dt=5e-6, engine="native")


def test_unknown_engine_is_refused():
    from pdsim import engines

    with pytest.raises(ConfigError, match="engine"):
        engines.check_supported(small_config(engine="numba"))


@pytest.mark.engine
def test_cli_runs_the_native_engine(tmp_path, capsys):
    from pdsim.cli.main import main

    code = main(["run", "--confinement", "q1d", "--frequency", "160", "--accel", "3", "--periods", "2",
                 "--transient", "0", "--blocks", "2", "--samples-per-period", "50", "--settle", "0.002", "--set", "settle_check=false",
                 "--engine", "native", "--workdir", str(tmp_path), "--json"])
    assert code == 0
    assert '"engine": "native"' in capsys.readouterr().out


def test_strict_1d_seeds_are_independent_replicas():
    """The 1D column has no lateral jitter: seeds start it from other heights (upward, no overlap)."""
    from pdsim.model import placement

    a, b = (placement.initial_positions(small_config(confinement="1d", seed=s)) for s in (1, 2))
    assert not np.array_equal(a[:, 2], b[:, 2]) and np.array_equal(a[:, :2], b[:, :2])
    gaps = np.diff(np.sort(a[:, 2]))
    assert gaps.min() > 2 * small_config(confinement="1d").material.radius_m


@pytest.mark.engine
def test_strict_1d_seeds_give_different_runs(tmp_path):
    m = [simulate(small_config(confinement="1d", engine="native", periods=40, transient=10, seed=s),
                  tmp_path / str(s)).m_over_mp for s in (1, 2)]
    assert m[0] != m[1]


@pytest.mark.engine
def test_a_sphere_that_leaves_the_domain_is_deleted_and_parked():
    """A sphere shot out of the domain is deleted (as LIGGGHTS deletes it) and parked at rest where
    the last neighbour-list build saw it, so the bed's extent stays inside the domain and the step
    does not fall back to the per-sphere domain test, nor rebuild the list, at every later step."""
    from pdsim import model
    from pdsim.engines.native import kernels, params
    from pdsim.engines.native.engine import State
    from pdsim.rundir.timeseries import SAMPLE_FIELDS

    config = small_config(engine="native", confinement="3d", particles=20, periods=2)
    setup = model.setup(config)
    problem = params.build(setup)
    grid = setup.time
    state = State.at_rest(problem)
    samples = np.zeros((grid.drive_samples, len(SAMPLE_FIELDS)))
    state.advance(problem, 0, grid.settle_steps, False, samples, 0)
    state.start_drive(problem)
    top = int(np.argmax(state.x[:, 2]))
    state.v[top, 2] = 200.0  # out of the domain within the drive
    row = state.advance(problem, grid.settle_steps, grid.drive_steps, True, samples, 0)
    assert row == grid.drive_samples
    assert not state.active[top] and state.active.sum() == config.particles - 1
    assert samples[-1, SAMPLE_FIELDS.index("n_grains")] == config.particles - 1
    d = problem.domain
    assert d.zlo <= state.x[top, 2] <= d.zhi and not state.v[top].any() and not state.w[top].any()
    assert state.box[kernels.REBUILDS] < grid.drive_steps // 10  # not once per step after the loss


def test_a_mesh_cavity_meets_the_kernels_compiled_for_every_bed():
    # the cavity's triangles are shared read-only; a read-only array is another numba type, so another
    # compilation of every kernel: the kernels' mesh holds a writable copy, of the type of the empty mesh's
    import numba

    from pdsim import model
    from pdsim.engines.native import mesh, params
    from tests.paths import ROOT

    pocket = {"shape": "mesh", "mesh_file": str(ROOT / "campaigns" / "cavities" / "hexagonal_prism_mm.stl"),
              "mesh_scale": 0.001}
    setup = model.setup(RunConfig(engine="native", confinement="3d", particles=20, frequency_hz=40.0,
                                  accel_g=4.0, enclosure=pocket))
    assert not setup.box.cavity.triangles.flags.writeable
    built = params.build(setup).mesh
    assert len(built.triangles) and built.triangles.flags.writeable
    assert numba.typeof(built) == numba.typeof(mesh.empty())
