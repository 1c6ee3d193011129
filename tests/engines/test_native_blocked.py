"""The native engine's blocked path (big beds on several threads) computes the serial path's numbers.

The blocked path cuts the spheres into parts, one per thread, and sums each sphere's forces in the
serial loop's order, so a run is the same bit for bit whichever path and however many threads ran it;
that is why a run's key does not hold its thread count. Here the path is forced onto small beds.
"""

import numpy as np
import pytest

from pdsim import model
from pdsim.campaign import local, spec
from pdsim.campaign.errors import CampaignError
from pdsim.engines.native import engine, params
from pdsim.errors import ConfigError
from pdsim.model.config import RunConfig
from pdsim.rundir.layout import RunDir
from pdsim.rundir.timeseries import SAMPLE_FIELDS

# the first of these tests compiles the blocked path's kernels (./run compiles only the serial path's): under
# pytest-xdist one worker runs them all, so that two workers do not each compile the same kernels at once
pytestmark = pytest.mark.xdist_group("native-blocked")

CASES = {
    "3d coupled": dict(confinement="3d", frequency_hz=160.0, accel_g=3.4, periods=2, transient=1, settle_s=0.005, settle_check=False,
                       particles=120),
    "q2d kinematic": dict(confinement="q2d", frequency_hz=160.0, accel_g=6.0, periods=2, transient=1,
                          settle_s=0.005, settle_check=False, particles=60, drive="kinematic"),
    "closed cylinder": dict(confinement="3d", frequency_hz=20.0, accel_g=6.0, periods=1, transient=0, settle_s=0.05, settle_check=False,
                            particles=80, enclosure={"shape": "cylinder", "radius_m": 0.012, "lid_gap_m": 0.006}),
}


def _series(tmp_path, changes, threads, monkeypatch, blocked):
    monkeypatch.setattr(engine, "BLOCKED_MIN_SPHERES", 1 if blocked else 10**9)
    run_dir = RunDir(tmp_path / f"{threads}-{blocked}")
    out = engine.run(model.setup(RunConfig(engine="native", **changes)), run_dir, threads=threads)
    log = run_dir.native_log.read_text()
    assert ("blocked path" in log) == blocked
    return out.series


@pytest.mark.engine
@pytest.mark.parametrize("name", sorted(CASES))
def test_the_blocked_path_gives_the_serial_series_bit_for_bit(tmp_path, monkeypatch, name):
    serial = _series(tmp_path, CASES[name], 1, monkeypatch, blocked=False)
    blocked = _series(tmp_path, CASES[name], 2, monkeypatch, blocked=True)
    assert len(serial) == len(blocked) > 0
    for column in serial.frame.columns:
        assert np.array_equal(serial.frame[column].to_numpy(), blocked.frame[column].to_numpy(),
                              equal_nan=True), column
    assert serial.meta["settle_ke_J"] == blocked.meta["settle_ke_J"]


@pytest.mark.engine
@pytest.mark.parametrize("parts", [1, 3, 5])
def test_any_number_of_parts_steps_the_spheres_as_the_serial_kernel(parts):
    """More parts than threads, or one: the kernel's parts, not the threads, decide the cut, and no cut
    changes a number (spheres, box and samples after settling and driving)."""
    config = RunConfig(engine="native", confinement="3d", frequency_hz=160.0, accel_g=3.4, periods=1,
                       transient=0, settle_s=0.004, settle_check=False, particles=90)
    setup = model.setup(config)
    problem = params.build(setup)
    results = []
    for blocked in (False, True):
        state = engine.State.at_rest(problem)
        if blocked:
            state.block(parts)
        samples = np.zeros((setup.time.drive_samples, len(SAMPLE_FIELDS)))
        state.advance(problem, 0, setup.time.settle_steps, False, samples, 0)
        state.start_drive(problem)
        rows = state.advance(problem, setup.time.settle_steps, setup.time.drive_steps, True, samples, 0)
        results.append((state.x.copy(), state.v.copy(), state.w.copy(), state.box.copy(), samples[:rows].copy()))
    for serial, blocked in zip(*results):
        assert np.array_equal(serial, blocked, equal_nan=True)


def test_a_small_bed_or_one_thread_takes_the_serial_path(tmp_path):
    least = engine.BLOCKED_MIN_SPHERES
    config = RunConfig(engine="native", confinement="3d", frequency_hz=160.0, accel_g=3.4, particles=least)
    assert engine.NativeEngine(threads=2).blocked_for(config)
    assert not engine.NativeEngine(threads=1).blocked_for(config)
    assert not engine.NativeEngine(threads=2).blocked_for(config.model_copy(update={"particles": least - 1}))
    assert not engine.NativeEngine(threads=2).blocked_for(
        RunConfig(engine="native", confinement="1d", frequency_hz=160.0, accel_g=3.4, particles=least))


@pytest.mark.parametrize("bad", [0, -1, "two", 1.5, True])
def test_a_thread_count_that_is_not_a_whole_number_is_refused_by_name(bad):
    with pytest.raises(ConfigError, match="invalid threads: must be a whole number"):
        engine.NativeEngine(threads=bad)


def test_a_campaign_profile_gives_the_native_engine_its_threads(tmp_path):
    base = '[base]\nconfinement = "3d"\nfrequency_hz = 160\naccel_g = 3\n'
    path = tmp_path / "c.toml"
    path.write_text(base + '[native]\nthreads = "1"\n')
    assert spec.read(path).profiles == {"native": {"threads": "1"}}
    path.write_text(base + '[native]\nthreads = "none"\n')
    with pytest.raises(CampaignError, match="native.threads"):
        spec.read(path)


def test_a_local_pool_shares_the_cores_among_its_workers(monkeypatch):
    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    monkeypatch.setattr(local.os, "sched_getaffinity", lambda pid: {0, 1, 2, 3})
    assert local.worker_environment(2)["NUMBA_NUM_THREADS"] == "2"
    assert local.worker_environment(8)["NUMBA_NUM_THREADS"] == "1"
    monkeypatch.setenv("NUMBA_NUM_THREADS", "3")
    assert local.worker_environment(2)["NUMBA_NUM_THREADS"] == "3"


@pytest.mark.parametrize("argv, words", [
    (["--threads", "0"], "--threads"),
    (["--threads", "2", "--engine", "liggghts"], "--threads: is for the native engine"),
])
def test_pdsim_run_refuses_a_bad_thread_count_before_it_starts(tmp_path, argv, words):
    from campaign_util import cli

    done = cli("run", "--confinement", "q1d", "--frequency", "160", "--accel", "3", "--periods", "1",
               "--workdir", str(tmp_path / "run"), *argv)
    assert done.returncode == 2, done.stderr
    assert words in done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "run").exists()
