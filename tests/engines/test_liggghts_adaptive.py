"""A LIGGGHTS run with a target error stops when it knows: the deck runs its drive in chunks of whole
periods fed on its standard input, and an adaptive run of N periods is, sample for sample, the fixed
run of N periods (the real binary)."""

from __future__ import annotations

import pytest

from pdsim import engines
from pdsim.analysis import stopping
from pdsim.engines.liggghts import engine as liggghts
from pdsim.model import build
from pdsim.run import simulate
from pdsim.rundir import frames
from pdsim.rundir.layout import RunDir
from tests.conftest import needs_liggghts, small_config

pytestmark = [needs_liggghts, pytest.mark.liggghts]


def _samples(path) -> str:
    return (path / "samples.txt").read_text()


def test_a_run_to_its_cap_in_chunks_is_the_fixed_run_sample_for_sample(tmp_path):
    engine = engines.get("liggghts")
    adaptive = simulate(small_config(periods=4, target_error=1e-9, max_periods=24), tmp_path / "a", engine=engine)
    assert adaptive.stop_reason == stopping.CAP_REACHED and adaptive.n_periods == 24
    screen = (tmp_path / "a" / "stdout.txt").read_text()
    # 5 drive periods, then +10 per check (at least MIN_CHECK_PERIODS), up to the cap of 25
    assert [l for l in screen.splitlines() if l.startswith("pdsim: ")] == [
        "pdsim: 5 drive periods: on to 15", "pdsim: 15 drive periods: on to 25", "pdsim: 25 drive periods: stop"]
    fixed = simulate(small_config(periods=24), tmp_path / "f", engine=engine)
    assert _samples(tmp_path / "a") == _samples(tmp_path / "f")
    for name in ("m_over_mp", "m_over_mp_err", "eta_over_mass_ratio", "measured_accel_g", "steps"):
        assert getattr(adaptive, name) == getattr(fixed, name), name


def test_a_run_that_reaches_its_target_stops_early_and_is_the_fixed_run_of_its_length(tmp_path):
    engine = engines.get("liggghts")
    config = small_config(confinement="1d", particles=5, periods=40, transient=2, target_error=0.5, max_periods=400)
    adaptive = simulate(config, tmp_path / "a", engine=engine, dump_every=100)
    assert adaptive.stop_reason == stopping.TARGET_REACHED and adaptive.n_periods < 400
    assert adaptive.m_over_mp_err <= 0.5 and adaptive.n_eff_m >= 20
    # particle frames up to where the drive stopped, none of the planned ones it never reached
    grid = build.setup(config).time
    last = grid.settle_steps + (config.transient + adaptive.n_periods) * grid.steps_per_period
    reached = frames.schedule(grid, 100).steps
    assert len(list((tmp_path / "a" / "dump").glob("box_*.vtu"))) == (reached <= last).sum() > 0
    fixed = simulate(config.replace(target_error=None, max_periods=None, periods=adaptive.n_periods), tmp_path / "f",
                     engine=engine)
    assert _samples(tmp_path / "a") == _samples(tmp_path / "f")
    assert (adaptive.m_over_mp, adaptive.eta_over_mass_ratio) == (fixed.m_over_mp, fixed.eta_over_mass_ratio)


def test_a_stop_rule_that_fails_stops_liggghts_and_keeps_the_run_directory(tmp_path):
    def failing(series):
        raise KeyboardInterrupt

    class Rule:
        first_periods = 2
        __call__ = staticmethod(failing)

    setup = build.setup(small_config(periods=10))
    run_dir = RunDir(tmp_path / "r")
    run_dir.path.mkdir()
    with pytest.raises(KeyboardInterrupt):
        engines.get("liggghts").run(setup, run_dir, stop=Rule())
    assert not liggghts._live  # no LIGGGHTS left waiting for its next chunk
    screen = run_dir.stdout.read_text()
    assert liggghts.deck.CHUNK_MARKER in screen and "pdsim: LIGGGHTS was stopped" in screen
