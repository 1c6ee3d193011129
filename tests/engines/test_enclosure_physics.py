"""The lid against theory, in both engines (the real LIGGGHTS binary and the native kernels).

- A sphere thrown between floor and lid follows the impact law at both walls: the speed relative to
  the wall after each impact is e(v) times the speed before, e the restitution of Eq. (6).
- A lid at the bed's top clamps it: the damper is a rigid mass (m -> m_p, eta -> 0); what remains of
  m - m_p is the column's elasticity, which falls as the contacts stiffen.
- A lid at a gap is placed that far above the settled bed's highest sphere.
Each run is seconds long.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from pdsim.model import contact
from pdsim.run import simulate
from pdsim.rundir.layout import RunDir
from pdsim.rundir.timeseries import TimeSeries
from tests.conftest import HAVE_LIGGGHTS, dumped_atoms, small_config
from tests.engine_util import COLUMN, flight_fits, raw_columns
from tests.paths import ROOT

D = 0.006
ENGINES = [pytest.param("liggghts", marks=[pytest.mark.liggghts, pytest.mark.skipif(
    not HAVE_LIGGGHTS, reason="LIGGGHTS binary not installed")]), "native"]


def impacts(series: TimeSeries, config, lid_m: float):
    """(wall, relative speed in, relative speed out) of every impact between two free flights of the one
    sphere, in the box's frame: each flight's parabola (lab frame) meets the wall's plane (floor + r, or
    lid - r), which moves with the kinematic box z0 + A sin(w t)."""
    g = config.primary.gravity_m_s2
    r = config.material.radius_m
    t, z = series.column("t_s"), series.column("z_high_m")
    z0 = series.meta["z0_m"]
    w = config.omega_rad_s
    A = config.amplitude_m
    box = lambda s: z0 + A * math.sin(w * s)  # noqa: E731
    box_v = lambda s: A * w * math.cos(w * s)  # noqa: E731
    quiet = series.column("fp_floor_N") + series.column("fp_wall_N")
    fits = flight_fits(t, z, quiet, g)
    out = []
    for (a1, b1, _, end1), (a2, b2, start2, _) in zip(fits, fits[1:]):
        relative = a1 + b1 * end1 - 0.5 * g * end1**2 - box(end1)
        wall = "lid" if relative > lid_m / 2 else "floor"
        plane = lid_m - r if wall == "lid" else r
        speeds = []
        for a, b in ((a1, b1), (a2, b2)):
            def gap(s, a=a, b=b):
                return a + b * s - 0.5 * g * s**2 - box(s) - plane
            s = brentq(gap, end1, start2)
            speeds.append(abs(b - g * s - box_v(s)))
        out.append((wall, *speeds))
    return out


@pytest.mark.engine
@pytest.mark.parametrize("engine", ENGINES)
def test_a_sphere_between_floor_and_lid_follows_the_impact_law_at_both(tmp_path, engine):
    # the box shaken at 2.5 g, 5 Hz throws the sphere against the lid 4 d above the floor and back
    w = 2 * math.pi * 5.0
    config = small_config(
        confinement="3d", particles=1, box_m=(2 * D, 2 * D), drive="kinematic", accel_g=None,
        amplitude_m=2.5 * 9.8 / w**2, frequency_hz=5.0, periods=2, transient=0, blocks=2,
        samples_per_period=8000, settle_s=0.0, engine=engine, enclosure={"lid_height_m": 4 * D},
    )
    simulate(config, tmp_path)
    series = TimeSeries.load(RunDir(tmp_path).timeseries)
    seen = impacts(series, config, 4 * D)
    walls = [wall for wall, _, _ in seen]
    assert walls.count("lid") >= 2 and walls.count("floor") >= 2, walls
    pair = contact.wall_pair(config)
    for wall, v_in, v_out in seen:
        if v_in < 0.05:
            continue  # a graze: its parabolas are too short to fit well
        # the damping sees the half-step velocity: e converges as O(dt), ~1 % at dt auto
        assert v_out / v_in == pytest.approx(contact.restitution_coefficient(pair, v_in), rel=0.015), (wall, v_in)


@pytest.mark.engine
@pytest.mark.parametrize("engine", ENGINES)
def test_a_lid_at_the_columns_top_makes_the_damper_a_rigid_mass(tmp_path, engine):
    base = dict(confinement="1d", frequency_hz=160.0, accel_g=6.0, periods=20, transient=5, blocks=5,
                samples_per_period=100, settle_s=0.02, settle_check=False, engine=engine)
    clamped = simulate(small_config(**base, enclosure={"lid_height_m": (15 + 1e-4) * D}), tmp_path / "clamped")
    free = simulate(small_config(**base), tmp_path / "open")
    assert free.m_over_mp < 0.3  # the open column at 6 g is mostly in flight
    assert clamped.lid_gap_at_start_m < 2e-6
    assert clamped.m_over_mp == pytest.approx(1.0, abs=0.05)
    assert clamped.eta < 0.05 * free.eta


@pytest.mark.engine
def test_what_a_clamped_column_adds_beyond_m_p_is_its_elasticity(tmp_path):
    # stiffer contacts (E x 4, x 16) bring m/m_p closer to 1: the excess is the column's spring, not the lid
    excess = []
    for factor in (1, 4, 16):
        config = small_config(confinement="1d", frequency_hz=160.0, accel_g=6.0, periods=20, transient=5, blocks=5,
                              samples_per_period=100, settle_s=0.02, settle_check=False, engine="native",
                              enclosure={"lid_height_m": (15 + 1e-4) * D},
                              material={"youngs_modulus_pa": 2.03e11 * factor})
        excess.append(simulate(config, tmp_path / str(factor)).m_over_mp - 1.0)
    assert 0 < excess[2] < excess[1] < excess[0] < 0.05


@pytest.mark.engine
@pytest.mark.parametrize("engine", ENGINES)
def test_a_lid_at_a_gap_is_placed_that_far_above_the_settled_bed(tmp_path, engine):
    gap = 1.2 * D
    config = small_config(frequency_hz=16.0, accel_g=4.0, periods=6, transient=0, blocks=3, samples_per_period=400,
                          settle_s=0.02, settle_check=False, engine=engine, enclosure={"lid_gap_m": gap})
    result = simulate(config, tmp_path)
    series = TimeSeries.load(RunDir(tmp_path).timeseries)
    top = series.column("z_high_m") - series.column("z_m") + config.material.radius_m
    assert result.valid and result.lid_gap_at_start_m == gap
    # the column's top sphere is thrown against the lid: it reaches it, overlapping by microns at most
    assert top.max() - top[0] == pytest.approx(gap, abs=2e-5)
    assert np.abs(series.column("fp_wall_N")).max() > 0


@pytest.mark.engine
@pytest.mark.parametrize("wall", ["cylinder", "lid"])
def test_the_native_walls_push_a_resting_overlap_back_with_the_hertz_force(wall):
    # one sphere at rest, pressed 1 micron into the cylinder's wall (at 30 degrees) or into the lid
    from pdsim import model
    from pdsim.engines.native import kernels, params

    R, overlap = 0.0205, 1e-6
    enclosure = {"shape": "cylinder", "radius_m": R, "lid_height_m": 10 * D}
    config = small_config(confinement="3d", particles=1, enclosure=enclosure, settle_s=0.0)
    problem = params.build(model.setup(config))
    z_box = problem.drive.z0
    r = config.material.radius_m
    if wall == "cylinder":
        rho, angle = R - r + overlap, math.radians(30.0)
        x = np.array([[R + rho * math.cos(angle), R + rho * math.sin(angle), z_box + 5 * D]])
    else:
        x = np.array([[R, R, z_box + 10 * D - r + overlap]])
    f, tq, v, w = np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3)), np.zeros((1, 3))
    fp_floor, fp_wall, _ = kernels.compute_forces(x, v, w, f, tq, np.zeros_like(f), np.ones(1, dtype=np.bool_), np.zeros((1, 2), np.int64),
                                               0, z_box, 0.0, 0.0, problem.spheres, problem.kinds, problem.pair, problem.wall,
                                               problem.walls, problem.mesh)
    push = contact.wall_pair(config).k_n_N_m32 * overlap**1.5
    weight = config.material.particle_mass_kg * config.primary.gravity_m_s2
    if wall == "cylinder":
        np.testing.assert_allclose(f[0], [-push * math.cos(angle), -push * math.sin(angle), -weight], rtol=1e-9)
        assert fp_wall == 0.0
    else:
        np.testing.assert_allclose(f[0], [0.0, 0.0, -push - weight], rtol=1e-9)
        assert fp_wall == pytest.approx(push, rel=1e-9)  # the lid is pushed up as hard
    assert fp_floor == 0.0 and not tq.any()


def _dumped_positions(run_dir) -> np.ndarray:
    """Every sphere centre of every frame of ``run_dir``'s particle output (``particles.dump``)."""
    return np.array([[float(v) for v in row[2:5]] for row in dumped_atoms(run_dir)])


@pytest.mark.engine
@pytest.mark.parametrize("engine", ENGINES)
def test_a_bed_in_a_cylinder_rests_on_the_structure_inside_it(tmp_path, engine):
    # the structure carries the bed's weight on average, and no sphere leaves the wall (m itself is not
    # m_p below 1 g for so small a bed: the model has no static friction, and its spheres slide). The
    # lattice cut to a circle leaves holes its spheres fall into: after the default 0.1 s of settling
    # F_p was still 5 % above the weight, after 0.4 s 0.2 %
    R = 0.012
    config = small_config(confinement="3d", particles=40, accel_g=0.3, periods=12, transient=2, blocks=4,
                          settle_s=0.4, engine=engine, enclosure={"shape": "cylinder", "radius_m": R})
    result = simulate(config, tmp_path, dump_every=25)
    assert result.valid
    assert result.mean_fp_N == pytest.approx(result.weight_N, rel=0.02)
    assert result.mean_z_m == pytest.approx(result.static_z_m, rel=0.01)
    x = _dumped_positions(tmp_path)
    rho = np.hypot(x[:, 0] - R, x[:, 1] - R)
    assert len(x) >= 40 * 12 and rho.max() <= R - config.material.radius_m + 1e-6


HEX = ROOT / "campaigns" / "cavities" / "hexagonal_prism_mm.stl"


@pytest.mark.engine
@pytest.mark.parametrize("engine", ENGINES)
def test_a_bed_in_a_mesh_cavity_rests_on_the_structure_inside_it(tmp_path, engine):
    # a hexagonal pocket from an STL file in millimetres; like the cylinder's, its lattice cut to the
    # cavity leaves holes, so the bed is given 0.4 s to settle
    from pdsim.model import cavity

    enclosure = {"shape": "mesh", "mesh_file": str(HEX), "mesh_scale": 0.001}
    config = small_config(confinement="3d", particles=40, accel_g=0.3, periods=12, transient=2, blocks=4,
                          settle_s=0.4, engine=engine, enclosure=enclosure)
    result = simulate(config, tmp_path, dump_every=25)
    assert result.valid
    assert result.mean_fp_N == pytest.approx(result.weight_N, rel=0.02)
    assert result.mean_z_m == pytest.approx(result.static_z_m, rel=0.01)
    series = TimeSeries.load(RunDir(tmp_path).timeseries)
    x = _dumped_positions(tmp_path)
    # in the box frame (the structure is at rest within microns at 0.3 g), every centre inside the cavity
    # and at most a micron closer to its surface than a radius (a contact's overlap)
    x[:, 2] -= series.meta["z0_m"]
    clear = cavity.clearance_m(config.enclosure.cavity(), x)
    assert len(x) >= 40 * 12 and clear.min() >= config.material.radius_m - 2e-6


@pytest.mark.engine
def test_the_open_box_as_triangles_moves_the_spheres_as_its_analytic_walls_to_rounding():
    # the settled 3d bed, then one period of the drive with the analytic floor and walls, and with the
    # same faces as the triangles LIGGGHTS meets (native_mesh_walls): the same trajectories to rounding
    # (the bed's chaos makes 1e-16 grow a thousandfold a period, so later periods part, and m and eta
    # are compared with seeds in docs/crossval.md)
    import copy

    from pdsim import model
    from pdsim.engines.native import engine as native, params

    analytic = small_config(confinement="3d", accel_g=4.0, settle_s=0.05, settle_check=False)
    meshed = small_config(confinement="3d", accel_g=4.0, settle_s=0.05, settle_check=False, enclosure={"native_mesh_walls": True})
    pa, pb = params.build(model.setup(analytic)), params.build(model.setup(meshed))
    assert len(pb.mesh.triangles) == 10 and not len(pa.mesh.triangles)
    grid = model.setup(analytic).time
    a = native.State.at_rest(pa)
    a.advance(pa, 0, grid.settle_steps, False, np.zeros((1, 10)), 0)
    b = copy.deepcopy(a)
    a.start_drive(pa)
    b.start_drive(pb)
    steps = grid.steps_per_period
    sa, sb = (np.zeros((steps // grid.steps_per_sample + 1, 10)) for _ in range(2))
    a.advance(pa, grid.settle_steps, steps, True, sa, 0)
    b.advance(pb, grid.settle_steps, steps, True, sb, 0)
    assert np.abs(sa[:, 5]).max() > 0.01, "the bed should press on the lateral walls"
    assert np.abs(a.x - b.x).max() < 1e-11 and np.abs(a.v - b.v).max() < 1e-8
    np.testing.assert_allclose(sa[:, 4] + sa[:, 5], sb[:, 4] + sb[:, 5], rtol=1e-9, atol=1e-9)


@pytest.mark.liggghts
@pytest.mark.skipif(not HAVE_LIGGGHTS, reason="LIGGGHTS binary not installed")
@pytest.mark.parametrize("enclosure", [
    {"shape": "cylinder", "radius_m": 0.012, "native_mesh_walls": True},
    {"shape": "mesh", "mesh_file": str(HEX), "mesh_scale": 0.001},
], ids=["cylinder polygon", "hexagonal pocket"])
def test_the_native_triangle_contact_follows_liggghts_step_for_step(tmp_path, enclosure):
    # 40 spheres thrown about a 384-sided polygon of strips (which LIGGGHTS meets, and the native engine
    # with native_mesh_walls) or the hexagonal pocket from its STL file: the same triangles, their faces,
    # shared edges and corners, in both engines, to a millionth of a radius until the bed's chaos parts them
    config = small_config(confinement="3d", particles=40, accel_g=3.4, periods=6, transient=0, blocks=2,
                          samples_per_period=100, settle_s=0.002, settle_check=False, enclosure=enclosure)
    native = raw_columns(config.replace(engine="native"), tmp_path / "native")
    reference = raw_columns(config, tmp_path / "liggghts")
    early = slice(0, 500)  # five of the six periods
    for name, tol in (("z_m", 1e-10), ("z_low_m", 1e-9), ("z_high_m", 1e-9)):
        k = COLUMN[name]
        assert np.abs(native[early, k] - reference[early, k]).max() <= tol, name
    total = lambda r: r[early, COLUMN["fp_floor_N"]] + r[early, COLUMN["fp_wall_N"]]  # noqa: E731
    # window means of F_p (peaks of 4 N): the parting shows first in the forces of the last windows
    assert np.abs(total(native) - total(reference)).max() <= 1e-3
    if enclosure["shape"] == "cylinder":
        assert np.abs(reference[early, COLUMN["fp_wall_N"]]).max() > 1e-3, "the polygon should be touched"
