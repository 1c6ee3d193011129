"""The LIGGGHTS deck for a damper on a real structure: a box driven sideways, a force on the primary, a
structure of several modes (``Setup.drive.axis``, ``force_N``, ``modes``).

The rendering tests read the deck's numbers back and check them against the model; the ``engine`` tests run
the real binary, each for a second or so, against theory, against the primary's own deck, and against the
native engine (which integrates the same equations step for step).
"""

import math
import re

import numpy as np
import pytest

from pdsim import model
from pdsim.analysis import rolling
from pdsim.engines.liggghts import deck
from pdsim.model import contact, modes, primary
from pdsim.rundir.layout import RunDir
from pdsim.rundir.timeseries import TimeSeries
from pdsim.run import simulate
from tests.conftest import needs_liggghts, small_config

SECOND_MODE = dict(frequency_hz=60.0, damping_ratio=0.02, shape=0.3, participation=0.5)
"""A second mode beside the primary's own: stiffer, lighter at the damper (phi^2 = 0.09 /kg)."""
FORCE = dict(excitation="force", force_amplitude_N=5.0)
"""5 N at 30 Hz, twice the primary's natural frequency (15.16 Hz): 0.29 g on M alone."""
SHORT = dict(periods=4, transient=1, blocks=2, samples_per_period=50)


def deck_of(config) -> str:
    return deck.render(model.setup(config))[deck.DECK_NAME]


def command(text: str, *words: str) -> list[list[str]]:
    """The lines of ``text`` whose first words are ``words``, split."""
    return [line.split() for line in text.splitlines() if line.split()[:len(words)] == list(words)]


def variable(text: str, name: str) -> str:
    """The expression of the deck's ``variable name equal ...``, unquoted."""
    (line,) = [l for l in text.splitlines() if l.split()[:3] == ["variable", name, "equal"]]
    return line.split(None, 3)[3].strip('"')


def along(axis: int, value: str, other: str = "0") -> list[str]:
    fields = [other] * 3
    fields[axis] = value
    return fields


def two_modes(primary=None, **changes):
    """The primary's own mode and :data:`SECOND_MODE`, ``primary`` the rest of the primary's table."""
    p = small_config().primary
    table = {"modes": [modes.of_primary(p).model_dump(), SECOND_MODE], **(primary or {})}
    return small_config(primary=table, **{**SHORT, **changes})


def force_config(**changes):
    base = dict(primary=FORCE, accel_g=None, frequency_hz=30.0, **SHORT)
    base.update(changes)
    return small_config(**base)


# --- the rendered decks ------------------------------------------------------------------------------


@pytest.mark.parametrize("axis_name", ["x", "y"])
def test_a_box_driven_sideways_moves_every_mesh_along_its_axis_and_reads_their_force_along_it(axis_name):
    config = small_config(confinement="q2d", particles=3, drive_axis=axis_name, enclosure={"lid_height_m": 0.03})
    setup = model.setup(config)
    axis, z0, v0 = setup.drive.axis, setup.drive.z0_m, setup.drive.v0_m_s
    text = deck.render(setup)[deck.DECK_NAME]
    loaded = command(text, "fix")
    loaded = [words for words in loaded if words[3] == "mesh/surface/stress"]
    assert [words[1] for words in loaded] == ["floor", "walls", "lid"]
    for words in loaded:  # each mesh starts at the box's offset along the axis, the floor at z = 0
        assert words[words.index("move") + 1:][:3] == along(axis, repr(z0))
    moves = [words for words in command(text, "fix") if words[3] == "move/mesh"]
    assert [words[5] for words in moves] == ["floor", "walls", "lid"]
    assert all(words[6:] == ["linear/variable", *along(axis, "v_vbox", "v_zero")] for words in moves)
    # every force the deck reads of a mesh is along the axis, [1] or [2]; its reference point's travel [7] or [8]
    read = set(re.findall(r"f_(?:floor|walls|lid)\[(\d)\]", text))
    assert read == {str(axis + 1), str(axis + 7)}
    assert variable(text, "push").endswith(f"+f_floor[{axis + 1}]+f_walls[{axis + 1}]+f_lid[{axis + 1}]")
    assert variable(text, "zfloor") == f"f_floor[{axis + 7}]"
    # the primary: its atom's coordinate along the axis is z, the spring rests at 0 (no weight along it)
    proxy = setup.spheres.count + 1
    (tether,) = [w for w in command(text, "fix", "spring_mass")]
    assert tether[5:] == [repr(setup.primary.stiffness_N_m), *along(axis, "0.0", "NULL"), "0.0"]
    assert command(text, "fix", "drive")[0][3:] == ["addforce", *along(axis, "v_push")]
    name = "xyz"[axis]
    assert variable(text, "vbox") == variable(text, "zdot") == f"v{name}[{proxy}]"
    assert variable(text, "zbox") == f"{name}[{proxy}]"
    assert f"-{name}[{proxy}])" in variable(text, "spring")
    created = command(text, "create_atoms")[-1]
    assert float(created[3 + axis]) == z0
    # gravity stays on the spheres along -z; they start the drive with the box's velocity along the axis
    assert command(text, "fix", "gravity")[0][3:] == ["gravity", repr(config.primary.gravity_m_s2), "vector", "0", "0",
                                                       "-1"]
    assert command(text, "velocity", "grains")[0][3:6] == along(axis, repr(v0), "NULL")
    # the energy audit's power, -F_p v_box, along the axis (a run's deck measures: render(measure=True))
    audited = deck.render(setup, measure=True)[deck.DECK_NAME]
    assert variable(audited, "audit_power") == \
        f"-(f_floor[{axis + 1}]+f_walls[{axis + 1}]+f_lid[{axis + 1}])*v_zdot"


def test_the_kinematic_drive_sideways_wiggles_every_mesh_along_its_axis():
    config = small_config(confinement="3d", particles=3, drive="kinematic", drive_axis="y")
    setup = model.setup(config)
    text = deck_of(config)
    wiggles = [words for words in command(text, "fix") if words[3] == "move/mesh"]
    assert [words[5] for words in wiggles] == ["floor", "walls"]
    for words in wiggles:
        assert words[6:] == ["wiggle", "amplitude", *along(1, repr(setup.drive.amplitude_m)), "period",
                             repr(setup.drive.period_s)]
    assert variable(text, "zbox") == f"{setup.drive.z0_m!r}+f_floor[8]"
    assert set(re.findall(r"f_(?:floor|walls)\[(\d)\]", text)) == {"2", "8"}


def test_a_force_on_the_primary_renders_F_at_phase_0_and_the_weight_in_the_tether():
    config = force_config(particles=3)
    setup = model.setup(config)
    p, time = config.primary, setup.time
    text = deck_of(config)
    step = 2.0 * math.pi / time.steps_per_period
    phase0 = math.fmod(step * time.settle_steps, 2.0 * math.pi)
    F, K, C = p.force_amplitude_N, p.stiffness_N_m, p.damping_N_s_m
    proxy = setup.spheres.count + 1
    # Eq. (1): M z'' = F cos(w t) - K (z - z_t) - C z' + F_p, z_t = -M g / K; no base term
    assert variable(text, "push") == f"{F:.15g}*cos({step:.15g}*step-{phase0 % (2 * math.pi):.15g})+f_floor[3]+f_walls[3]"
    assert command(text, "fix", "spring_mass")[0][5:] == [repr(K), "NULL", "NULL", repr(-p.mass_kg * p.gravity_m_s2 / K),
                                                          "0.0"]
    assert command(text, "fix", "damper_mass")[0][4:] == [repr(C)]
    # the sampled F: F cos(w t) - K z - C z'
    assert variable(text, "spring") == f"{F!r}*cos({step!r}*step-{phase0!r})-{K!r}*z[{proxy}]-{C!r}*vz[{proxy}]"
    assert setup.drive.amplitude_m == 0.0


def _numbers(expression: str) -> list[float]:
    return [float(v) for v in re.findall(r"-?\d+\.?\d*(?:e-?\d+)?", expression)]


def test_two_modes_render_two_atoms_of_1_kg_with_their_tether_damper_and_drive():
    config = two_modes()
    setup = model.setup(config)
    drive, time = setup.drive, setup.time
    text = deck_of(config)
    n = setup.spheres.count
    ids = [n + 1, n + 2]
    assert command(text, "group", "proxy") == [["group", "proxy", "id", str(ids[0]), str(ids[1])]]
    assert ["neigh_modify", "delay", "0", "exclude", "group", "proxy", "all"] in command(text, "neigh_modify")
    created = command(text, "create_atoms")[-2:]
    step = 2.0 * math.pi / time.steps_per_period
    phase0 = math.fmod(step * time.settle_steps, 2.0 * math.pi)
    w = drive.omega_rad_s
    U = drive.amplitude_m
    dom = setup.domain
    for k, (mode, atom) in enumerate(zip(drive.modes, created), start=1):
        assert command(text, "set", "group", f"mode{k}")[0][3:] == ["diameter", repr(setup.spheres.diameter_m), "mass",
                                                                    "1.0"]
        x, y, z = (float(v) for v in atom[3:6])
        assert dom.xlo < x < dom.xhi and dom.ylo < y < dom.yhi and dom.zlo < z < dom.zhi
        w2, damp = mode.omega_rad_s**2, 2.0 * mode.damping_ratio * mode.omega_rad_s
        (spring,) = command(text, "fix", f"spring_mode{k}")
        assert spring[2:6] == [f"mode{k}", "spring", "tether", repr(w2)] and spring[6:8] == ["NULL", "NULL"]
        # the atom starts at ref + p0 and is tethered at ref + G / w^2
        assert float(spring[8]) - z == pytest.approx(mode.gravity_load / w2 - mode.q0, rel=1e-9)
        assert command(text, "fix", f"damper_mode{k}")[0][3:] == ["viscous", repr(damp)]
        assert command(text, "velocity", f"mode{k}")[0][3:6] == ["0", "0", repr(mode.v0)]
        assert command(text, "fix", f"drive_mode{k}")[0][3:] == ["addforce", "0", "0", f"v_push{k}"]
        push = variable(text, f"push{k}")
        assert push.endswith(f"+{mode.shape:.15g}*(f_floor[3]+f_walls[3])")
        amplitude, per_step, shift = _numbers(push.split("+")[0].replace("*step-", " "))
        assert per_step == pytest.approx(step, rel=1e-14)
        # B cos(w t + beta) is w^2 Gamma u_b + 2 zeta w Gamma u_b' at every phase
        for theta in np.linspace(0.0, 2.0 * math.pi, 7):
            expected = mode.excitation * U * (w2 * math.cos(theta) - damp * w * math.sin(theta))
            assert amplitude * math.cos(theta + phase0 - shift) == pytest.approx(expected, rel=1e-12, abs=1e-12 * amplitude)
    # the box moves with phi_1 p_1' + phi_2 p_2' + (1 - phi Gamma) u_b', u_b's part its displacement over the step
    share = 1.0 - sum(m.shape * m.excitation for m in drive.modes)
    speeds = "+".join(f"{m.shape:.15g}*vz[{i}]" for m, i in zip(drive.modes, ids))
    vbox, zdot = variable(text, "vbox"), variable(text, "zdot")
    assert vbox.startswith(speeds + "+") and zdot.startswith(speeds + "+")
    coefficient, _, shift = _numbers(vbox[len(speeds):].replace("*sin(", " ").replace("*step-", " "))
    for n_step in (time.settle_steps + 1, time.settle_steps + 17, time.settle_steps + 5 * time.steps_per_period + 3):
        t1, t0 = (n_step - time.settle_steps) * time.dt_s, (n_step - 1 - time.settle_steps) * time.dt_s
        moved = share * U * (math.cos(w * t1) - math.cos(w * t0)) / time.dt_s
        assert coefficient * math.sin(step * n_step - shift) == pytest.approx(moved, rel=1e-9)
    coefficient, _, shift = _numbers(zdot[len(speeds):].replace("*sin(", " ").replace("*step-", " "))
    assert coefficient == pytest.approx(-share * U * w, rel=1e-14) and shift == pytest.approx(phase0, rel=1e-14)
    assert variable(text, "zbox") == f"{drive.z0_m!r}+f_floor[9]"
    assert variable(text, "spring") == "0"
    assert not command(text, "fix", "spring_mass") and not command(text, "fix", "damper_mass")


def test_modes_driven_by_a_force_have_no_base_term_and_drive_each_mode_with_psi_F():
    p = small_config().primary
    config = two_modes(FORCE, accel_g=None, frequency_hz=30.0)
    setup = model.setup(config)
    text = deck_of(config)
    step = 2.0 * math.pi / setup.time.steps_per_period
    phase0 = math.fmod(step * setup.time.settle_steps, 2.0 * math.pi)
    for k, mode in enumerate(setup.drive.modes, start=1):
        assert mode.gravity_load == 0.0
        assert variable(text, f"push{k}") == (f"{mode.excitation * 5.0:.15g}*cos({step:.15g}*step-{phase0:.15g})"
                                              f"+{mode.shape:.15g}*(f_floor[3]+f_walls[3])")
    assert "sin(" not in variable(text, "vbox") and "sin(" not in variable(text, "zdot")


def test_a_mode_that_would_leave_the_domain_at_1_kg_is_scaled_by_a_power_of_2(monkeypatch):
    monkeypatch.setattr(deck, "MODE_TRAVEL_AMPLITUDES", 3.0e4)
    setup = model.setup(two_modes(particles=0))
    atoms = deck.modal_atoms(setup)
    assert [a["scale"] for a in atoms] == [0.25, 0.03125]
    for atom, mode in zip(atoms, setup.drive.modes):
        scale = atom["scale"]
        # every number scaled exactly: the atom's z less its reference is scale p, its mass 1/scale^2
        assert atom["mass"] * scale**2 == 1.0 and atom["stiffness"] * scale**2 == mode.omega_rad_s**2
        assert atom["share"] * scale == mode.shape and atom["v0"] == scale * mode.v0
        travel = 3.0e4 * scale * math.hypot(mode.q0 - mode.gravity_load / mode.omega_rad_s**2,
                                            mode.v0 / setup.drive.omega_rad_s)
        assert travel <= 0.5 * (setup.domain.zhi - setup.domain.zlo) - setup.spheres.diameter_m < 2.0 * travel
    text = deck.render(setup)[deck.DECK_NAME]
    assert command(text, "set", "group", "mode2")[0][-2:] == ["mass", "1024.0"]


# --- the real binary ---------------------------------------------------------------------------------


def real_binary(test):
    """Marks a test that runs the real LIGGGHTS binary (for a second or so)."""
    for mark in (needs_liggghts, pytest.mark.engine, pytest.mark.liggghts):
        test = mark(test)
    return test


def _series(config, path):
    result = simulate(config, path)
    assert result.valid
    return result, TimeSeries.load(RunDir(path).timeseries)


@real_binary
def test_a_force_on_the_empty_primary_gives_its_receptance(tmp_path):
    config = force_config(particles=0, periods=6, transient=2, engine="liggghts")
    result, series = _series(config, tmp_path)
    p, w = config.primary, config.omega_rad_s
    receptance = 1.0 / complex(p.stiffness_N_m - p.mass_kg * w * w, w * p.damping_N_s_m)
    expected = p.force_amplitude_N * w * w * abs(receptance) / p.gravity_m_s2
    # measured: 3.2e-6 relative (a 1e-3 tolerance was asked for)
    assert result.measured_accel_g == pytest.approx(expected, rel=1e-5)
    assert abs(result.m_kg) < 1e-4 and abs(result.eta) < 1e-8
    # the mass swings about its static deflection under its weight, -M g / K
    assert result.mean_z_m == pytest.approx(primary.static_position_m(p, 0.0), rel=1e-6)
    assert np.ptp(series.column("z_m")) / 2 == pytest.approx(p.force_amplitude_N * abs(receptance), rel=1e-3)


def _one_mode(make, **primary):
    """``make(primary=...)`` of the primary, and of the primary replaced by its one mode (for a force, psi = phi
    at the mass)."""
    mode = modes.of_primary(small_config().primary)
    if primary.get("excitation") == "force":
        mode = mode.model_copy(update={"participation": mode.shape})
    return make(primary=primary), make(primary={**primary, "modes": [mode.model_dump()]})


@pytest.mark.parametrize("particles", [0, 3])
@real_binary
def test_one_mode_equal_to_the_primary_moves_the_box_as_the_primary_does(tmp_path, particles):
    config, one = _one_mode(lambda **kw: small_config(particles=particles, engine="liggghts", **SHORT, **kw))
    _, plain = _series(config, tmp_path / "primary")
    _, modal = _series(one, tmp_path / "mode")
    z, other = plain.column("z_m"), modal.column("z_m")
    amplitude = np.ptp(z) / 2
    # empty: 2e-12 of the amplitude over all 5 periods (rounding: B/sqrt(M) against B, the mesh's travel
    # summed from 0 against the mass's position); with spheres the contacts amplify that rounding about a
    # hundredfold a period (3e-13, 7e-13, 4e-11, 5e-9, 3e-7 measured), so only the first two periods compare
    compared = len(z) if particles == 0 else 2 * config.samples_per_period
    assert np.max(np.abs(other - z)[:compared]) < 1e-9 * amplitude
    assert np.max(np.abs(modal.column("zdot_m_s") - plain.column("zdot_m_s"))[:compared]) < \
        1e-9 * np.ptp(plain.column("zdot_m_s")) / 2


@real_binary
def test_one_mode_equal_to_a_force_driven_primary_moves_as_it_does_about_its_own_rest(tmp_path):
    config, one = _one_mode(lambda **kw: force_config(particles=0, engine="liggghts", **kw), **FORCE)
    _, plain = _series(config, tmp_path / "primary")
    _, modal = _series(one, tmp_path / "mode")
    p = config.primary
    # a force-driven structure's modes leave out its own weight: the same motion, M g / K higher
    weight = p.mass_kg * p.gravity_m_s2 / p.stiffness_N_m
    z = plain.column("z_m")
    amplitude = np.ptp(z) / 2
    assert np.max(np.abs(modal.column("z_m") - z - weight)) < 1e-9 * amplitude
    assert np.max(np.abs(modal.column("floor_ref_m") - plain.column("floor_ref_m"))) < 1e-9 * amplitude


@real_binary
def test_a_box_driven_along_x_carries_its_spheres_on_the_floor_and_follows_the_primary(tmp_path):
    config = small_config(confinement="q2d", particles=3, drive_axis="x", settle_s=0.01, engine="liggghts", **SHORT)
    setup = model.setup(config)
    result, series = _series(config, tmp_path)
    assert len(series) == setup.time.drive_samples and series.meta["drive_axis"] == "x"
    t, z = series.column("t_s"), series.column("z_m")
    # the rigidly loaded primary's steady state, sideways: no static deflection
    Z = primary.transfer(config.primary, config.particles_mass_kg, config.omega_rad_s) * setup.drive.amplitude_m
    steady = (Z * np.exp(1j * config.omega_rad_s * t)).real
    amplitude = abs(Z)
    assert np.max(np.abs(z - steady)) < 0.01 * amplitude
    assert series.column("floor_ref_m") == pytest.approx(z - setup.drive.z0_m, abs=1e-12 * amplitude)
    # the spheres stay in the bottom layer on the floor at z = 0, none lost; the floor's friction drives them
    r = config.material.radius_m
    assert np.all(series.column("z_low_m") > 0.99 * r) and np.all(series.column("z_high_m") < 2.0 * r)
    assert np.all(series.column("n_grains") == 3)
    assert np.max(np.abs(series.column("fp_floor_N"))) > 0.0
    # the box loses energy to them (a wrong sign of the force along x would feed it)
    assert result.eta > 0.0


@pytest.mark.parametrize("axis_name", ["x", "y"])
@real_binary
def test_a_sphere_rolling_on_a_floor_driven_sideways_weighs_the_closed_form(tmp_path, axis_name):
    """One sphere at rest on the floor, the box driven along x (or y) at 0.3 g, 160 Hz: Eq. (7)'s viscous
    shear makes it roll, and the force it puts on the box per unit of the box's acceleration is
    m_r / (1 + i w tau), m_r = 2m/7 (docs/model.md, pdsim.analysis.rolling)."""
    config = small_config(confinement="3d", particles=1, drive_axis=axis_name, accel_g=0.3, settle_s=0.2,
                          periods=10, transient=2, blocks=2, samples_per_period=50, engine="liggghts")
    result, series = _series(config, tmp_path)
    m, r = config.material.particle_mass_kg, config.material.radius_m
    wall = contact.wall_pair(config)
    a0 = rolling.static_overlap_m(wall.k_n_N_m32, m, config.primary.gravity_m_s2)
    expected = rolling.apparent_mass_kg(config.omega_rad_s, m, r, config.material.gamma_s, a0)
    # the fundamentals over the analysed periods of F_p along the axis and of the box's acceleration
    kept = slice(config.transient * config.samples_per_period, None)
    phase = np.exp(-1j * config.omega_rad_s * series.column("t_s")[kept])
    load = -np.mean(series.fp_N[kept] * phase) / np.mean(series.column("gamma_m_s2")[kept] * phase)
    # measured: 0.27150 - 0.06216i of m against 0.27140 - 0.06234i (7e-4 of |m~|); settled 0.05 s instead of
    # 0.2 the sphere still bounces by more than its 11 nm overlap and weighs half that
    assert abs(load - expected) < 5e-3 * abs(expected)
    # the sphere rests on the floor at z = 0, overlapping it by a0 (11 nm), and never leaves it. Along x it drifts
    # (it starts the drive without the spin of its rolling) towards the floor's diagonal, the edge between its two
    # triangles: within the contact's radius (6 um) of that edge LIGGGHTS's mesh contact moves it by up to 3 nm
    low = series.column("z_low_m")
    assert low[0] == pytest.approx(r - a0, abs=0.01 * a0) and np.max(np.abs(low - low[0])) < 0.5 * a0
    # pdsim's own analysis reads m and eta of Eqs. (11) and (8) to within its time step's bias (5e-6 kg,
    # that of the empty box)
    m_expected, eta_expected = rolling.apparent_mass_and_loss(config.primary.mass_kg, expected)
    assert result.m_kg == pytest.approx(m_expected, abs=1e-5)
    assert result.eta == pytest.approx(eta_expected, rel=0.02)


CROSS = {
    "two modes, base": lambda engine: two_modes(particles=0, engine=engine),
    "two modes, a force": lambda engine: two_modes(FORCE, particles=0, accel_g=None, frequency_hz=30.0, engine=engine),
    "along x, 3 spheres": lambda engine: small_config(confinement="q2d", particles=3, drive_axis="x", engine=engine,
                                                      **SHORT),
}


@pytest.mark.parametrize("case", sorted(CROSS))
@real_binary
def test_liggghts_and_the_native_engine_integrate_the_same_structure(tmp_path, case):
    runs = {}
    for name in ("liggghts", "native"):
        config = CROSS[case](name)
        _, runs[name] = _series(config, tmp_path / name)
    first = 2 * config.samples_per_period  # the spheres' contacts amplify rounding after that
    for column in ("z_m", "zdot_m_s", "floor_ref_m", "fp_floor_N", "fp_wall_N"):
        a, b = runs["liggghts"].column(column)[:first], runs["native"].column(column)[:first]
        scale = max(np.ptp(a) / 2, 1e-12)
        # measured: below 1e-12 of the amplitude in each case (7e-13 at most)
        assert np.max(np.abs(a - b)) < 1e-9 * scale, column


@real_binary
def test_a_mode_scaled_into_the_domain_follows_the_same_equation(tmp_path, monkeypatch):
    config = two_modes(particles=0, engine="liggghts")
    _, plain = _series(config, tmp_path / "plain")
    monkeypatch.setattr(deck, "MODE_TRAVEL_AMPLITUDES", 3.0e4)  # scales 1/4 and 1/32
    _, scaled = _series(config, tmp_path / "scaled")
    z = plain.column("z_m")
    # measured 5.7e-11: the atom's z = ref + scale p carries p to the rounding of ref, 32 times coarser
    assert np.max(np.abs(scaled.column("z_m") - z)) < 1e-9 * np.ptp(z) / 2
