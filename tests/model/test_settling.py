"""Run health, settling: a bed is measured settled at the drive's start, in both engines, or the
run is invalid; ``settle_s = "auto"`` settles until it is (pdsim.model.settling)."""

from __future__ import annotations

import json
import math

import pytest

from pdsim.errors import ConfigError
from pdsim.model import settling
from pdsim.model.config import RunConfig
from pdsim.run import simulate
from tests.paths import ROOT

POLY = {"law": "uniform", "min_radius_m": 0.002, "max_radius_m": 0.003}


def _poly(**changes) -> RunConfig:
    """A polydisperse q2d bed of 2-3 mm spheres, cut to 60 spheres so that a test runs in seconds."""
    base = dict(confinement="q2d", particles=60, frequency_hz=160.0, accel_g=4.0, periods=4, transient=2,
                samples_per_period=50, grains=POLY)
    return RunConfig(**{**base, **changes})


def test_the_measure_and_its_verdicts():
    resting = settling.Measure(0.2, 1e-8, 1.0, 0.99)
    falling = settling.Measure(0.1, 1e-2, 1.0, 0.53)
    assert resting.meets() and not falling.meets()
    assert settling.verdict(resting, auto=False, cap_s=0.1) == ""
    reason = settling.verdict(falling, auto=False, cap_s=0.1)
    assert "settle_s = 0.1 s" in reason and "53.0 %" in reason
    assert "settle_max_s" in settling.verdict(falling, auto=True, cap_s=1.0)
    # the window: five measures over 10 ms, all of them settled
    watch = settling.Watch(0.0025)
    assert [watch.add(resting) for _ in range(5)] == [False] * 4 + [True]
    watch = settling.Watch(0.0025)
    assert not any(watch.add(m) for m in [resting] * 4 + [falling] + [resting] * 4)


def test_the_carried_share_is_the_window_mean_of_the_momentum_balance():
    # a bed at rest: carried 1; a bed in free fall (dP/dt = -m g): carried 0
    weight, g = 9.8, 9.8
    rest = settling.measure(settling.Sums(0.0, 0.0, 0.0, 1.0, 1.0), settling.Sums(0.01, 0.0, 0.0, 1.0, 1.0),
                            weight, g, 0.0, 0.0)
    fall = settling.measure(settling.Sums(0.0, 0.0, 0.0, 1.0, 1.0), settling.Sums(0.01, 0.0, -0.098, 1.0, 1.0),
                            weight, g, 0.0, 0.0)
    assert rest.carried == pytest.approx(1.0) and fall.carried == pytest.approx(0.0, abs=1e-12)


def test_bad_settling_is_refused():
    with pytest.raises(ConfigError, match="settle_s"):
        _poly(settle_s="soon")
    with pytest.raises(ConfigError, match="settle_s"):
        _poly(settle_s=-1.0)
    with pytest.raises(ConfigError, match="settle_max_s"):
        _poly(settle_max_s=0.0)


@pytest.mark.liggghts
@pytest.mark.parametrize("engine", ["native", "liggghts"])
def test_a_polydisperse_bed_settles_by_itself_or_is_invalid(tmp_path, engine):
    auto = simulate(_poly(engine=engine), tmp_path / "auto")
    assert auto.valid, auto.invalid_reason
    assert auto.settle_weight_carried >= 0.95 and auto.settle_ke_over_pe <= settling.KE_PE_MAX
    assert 0.1 < auto.settle_time_s < 1.0
    short = simulate(_poly(engine=engine, settle_s=0.02), tmp_path / "short")
    assert not short.valid and "settle_s" in short.invalid_reason
    assert short.settle_weight_carried < 0.95
    capped = simulate(_poly(engine=engine, settle_max_s=0.02), tmp_path / "capped")
    assert not capped.valid and "settle_max_s" in capped.invalid_reason


@pytest.mark.liggghts
def test_both_engines_measure_the_same_bed(tmp_path):
    """The engines settle the same spheres step for step at first: the same settling time to a window."""
    config = _poly(particles=30)
    a = simulate(config.replace(engine="native"), tmp_path / "n")
    b = simulate(config.replace(engine="liggghts"), tmp_path / "l")
    assert a.valid and b.valid
    assert abs(a.settle_time_s - b.settle_time_s) <= 0.1
    assert a.settle_weight_carried >= 0.95 and b.settle_weight_carried >= 0.95


@pytest.mark.liggghts
@pytest.mark.parametrize("engine", ["native", "liggghts"])
def test_the_stl_pocket_and_a_mixture_are_checked(tmp_path, engine):
    root = ROOT
    pocket = RunConfig(confinement="3d", particles=20, frequency_hz=40.0, accel_g=4.0, periods=3, transient=1,
                       samples_per_period=50, engine=engine,
                       enclosure={"shape": "mesh", "mesh_file": str(root / "campaigns/cavities/hexagonal_prism_mm.stl"),
                                  "mesh_scale": 0.001})
    r = simulate(pocket, tmp_path / "pocket")
    assert r.valid and r.settle_weight_carried >= 0.95, r.invalid_reason
    mixture = RunConfig.from_toml(root / "campaigns/crossval_mixture_40hz.toml").replace(
        particles=20, periods=3, transient=1, samples_per_period=50, engine=engine, settle_s="auto")
    r = simulate(mixture, tmp_path / "mixture")
    assert r.valid and r.settle_weight_carried >= 0.95, r.invalid_reason


@pytest.mark.engine
def test_run_json_carries_the_health_fields(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    out = subprocess.run([str(Path(sys.executable).parent / "pdsim"), "run", "--confinement", "q1d", "--frequency", "160",
                          "--accel", "3", "--periods", "6", "--engine", "native", "--json", "--workdir",
                          str(tmp_path / "r")], capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    for name in ("settle_time_s", "settle_ke_over_pe", "settle_weight_carried", "envelope_drift_g",
                 "envelope_drift_err_g", "equilibration_period"):
        assert name in data and data[name] is not None and math.isfinite(data[name])
    assert data["valid"] and data["settle_weight_carried"] >= 0.95


def test_transient_auto_counts_the_primary_time_constant():
    c = RunConfig(confinement="q1d", frequency_hz=160.0, accel_g=3.0, transient="auto")
    tau_s = 2 * (c.primary.mass_kg + c.particles_mass_kg) / c.primary.damping_N_s_m
    assert c.transient == math.ceil(3 * tau_s * 160.0)
    assert RunConfig(confinement="q1d", frequency_hz=8.0, accel_g=3.0, transient="auto").transient == 20
    assert c.to_dict()["transient"] == c.transient  # the key holds the periods discarded
    with pytest.raises(ConfigError, match="transient"):
        RunConfig(confinement="q1d", frequency_hz=160.0, accel_g=3.0, transient="auto",
                  primary={"damping_N_s_m": 0.0})


@pytest.mark.engine
def test_energy_closes_on_the_paper_3d_box_and_eta_from_energy_matches_eq8():
    """The paper's 3d box at 160 Hz, 4 g, dt auto: the audit's residual below 2 %, eta from the dissipated
    energy within 10 % of Eq. (8)'s (docs/validation.md, Run health: 0.09 %, 3 %)."""
    import tempfile

    config = RunConfig(confinement="3d", frequency_hz=160.0, accel_g=4.0, periods=40, engine="native")
    with tempfile.TemporaryDirectory() as tmp:
        r = simulate(config, tmp, overwrite=True)
    assert r.valid and r.energy_in_J > 0 and r.energy_dissipated_J > 0
    assert abs(r.energy_residual) < 0.005
    assert r.eta_from_energy == pytest.approx(r.eta, rel=0.10)


@pytest.mark.engine
def test_the_energy_residual_is_the_integrations_error_second_order_in_the_time_step(tmp_path):
    """The audit counts each force's work as velocity Verlet does (F . v_{n+1} dt): what is left open is the
    contacts' elastic energy integrated with a finite step, which falls as dt^2 (docs/model.md)."""
    from pdsim.model.material import Material

    material = Material(gamma_n=3.660e4, gamma_s=1.098e5)  # a hundred times Table 1's damping
    base = dict(confinement="1d", frequency_hz=8.0, accel_g=3.0, particles=1, drive="kinematic", periods=10,
                transient=5, samples_per_period=400, settle_s=0.01, settle_check=False, material=material,
                engine="native")
    coarse = simulate(RunConfig(**base, dt="contact/10"), tmp_path / "coarse")
    fine = simulate(RunConfig(**base, dt="contact/40"), tmp_path / "fine")
    assert coarse.valid and fine.valid
    assert abs(coarse.energy_residual) < 0.02 and abs(fine.energy_residual) < abs(coarse.energy_residual) / 8


def test_the_energy_audit_and_its_eta():
    from pdsim.analysis import energy

    # a cycle of a system whose F = -(M + m) e^{-i theta} Gamma: D per cycle = pi (M + m) A^2 sin(theta) / w^2
    total, accel, omega, theta = 2.5, 40.0, 1000.0, 0.3
    per_cycle = math.pi * total * accel**2 * math.sin(theta) / omega**2
    meta = {"audit_start": [1.0, 2.0, 0.0, 0.0], "audit_end": [1.0, 2.0, 10 * per_cycle, 10 * per_cycle]}
    out = energy.audit(meta, 10, omega, total, accel, 0.2)
    assert out["energy_residual"] == pytest.approx(0.0, abs=1e-12)
    assert out["eta_from_energy"] == pytest.approx(math.tan(theta))
    assert energy.audit({}, 10, omega, total, accel, 0.2) == {}  # LIGGGHTS: no audit
    assert energy.verdict({"energy_residual": 0.2}, 3.0) and not energy.verdict({"energy_residual": 0.2}, 0.5)
    assert not energy.verdict({"energy_residual": 0.5 * energy.RESIDUAL_MAX}, 3.0)


def test_an_envelope_still_moving_is_not_converged():
    import numpy as np

    from pdsim.analysis import statistics

    rng = np.random.default_rng(1)
    flat = 1.0 + 0.01 * rng.standard_normal(200)
    change, error = statistics.drift(flat)
    assert abs(change) < 3 * error
    change, error = statistics.drift(flat + np.linspace(0.0, 0.05, 200))
    assert change == pytest.approx(0.05, abs=0.01) and change > 3 * error


@pytest.mark.liggghts
@pytest.mark.parametrize("engine", ["native", "liggghts"])
def test_an_automatic_settling_places_a_lid_above_the_settled_bed(tmp_path, engine):
    """settle_s = auto with a lid at a gap: the deck's tail (LIGGGHTS) or the engine (native) places the lid
    once the bed is measured settled, one sample's steps later, as a fixed settling does in its last step."""
    config = RunConfig(confinement="3d", particles=40, frequency_hz=20.0, accel_g=4.0, periods=3, transient=1,
                       samples_per_period=50, engine=engine, enclosure={"lid_gap_m": 0.012})
    r = simulate(config, tmp_path / "r")
    assert r.valid, r.invalid_reason
    assert r.settle_weight_carried >= 0.95 and 0.1 < r.settle_time_s < 0.5
    assert r.lid_gap_at_start_m == pytest.approx(0.012, abs=1e-6)


def test_a_settling_too_long_to_run_is_refused_naming_its_field():
    with pytest.raises(ConfigError, match="settle_max_s"):
        _poly(settle_max_s=1e9)
    with pytest.raises(ConfigError, match="settle_s"):
        _poly(settle_s=1e9)
