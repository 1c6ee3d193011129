"""The engine registry and interface: names in one place, versions asked of the engines, profiles."""

from __future__ import annotations

import stat

import pytest

from pdsim import engines, model
from pdsim.model import timestep
from pdsim.engines.liggghts import engine as liggghts
from pdsim.campaign import spec
from pdsim.campaign.errors import CampaignError
from pdsim.campaign.keys import run_key, state_point
from pdsim.errors import ConfigError, EngineNotFound
from pdsim.run import simulate
from tests.conftest import needs_liggghts, small_config


def test_the_registry_names_every_engine_and_refuses_others():
    assert engines.names() == ("liggghts", "native")
    assert engines.get("native") is engines.get("native")
    for name in engines.names():
        engine = engines.get(name)
        assert engine.name == name
        for method in ("check", "version", "provenance", "inputs_digest", "run"):
            assert callable(getattr(engine, method))
    with pytest.raises(ConfigError, match="unknown 'lammps'"):
        engines.get("lammps")


@pytest.mark.engine
@needs_liggghts
def test_the_liggghts_version_is_asked_of_the_binary():
    assert engines.get("liggghts").version().startswith("LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0")


def _fake(directory, banner: str):
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "my-liggghts"
    path.write_text(f'#!/bin/sh\necho "{banner}"\n')
    path.chmod(path.stat().st_mode | stat.S_IEXEC)
    return path


def test_another_build_of_liggghts_enters_the_run_key(tmp_path):
    banner = "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.1, cluster)"
    own = engines.get("liggghts", binary=str(_fake(tmp_path / "a", banner)))
    assert own.version() == banner
    other = engines.get("liggghts", binary=str(_fake(tmp_path / "b", "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.7.0)")))
    config = small_config()
    assert run_key(state_point(config, own)) != run_key(state_point(config, other))
    with pytest.raises(EngineNotFound, match="version banner"):
        engines.get("liggghts", binary=str(_fake(tmp_path / "c", "something else"))).version()


def test_the_launcher_comes_from_the_profile_or_the_environment(monkeypatch, tmp_path):
    exe = _fake(tmp_path, "LIGGGHTS (Version x)")
    argv = liggghts.Profile(str(exe), "mpirun -np 4").argv("in.pdsim", "log.liggghts")
    assert argv[argv.index("mpirun"):] == ["mpirun", "-np", "4", str(exe), "-in", "in.pdsim", "-log", "log.liggghts"]
    monkeypatch.setenv("PDSIM_LIGGGHTS_LAUNCHER", "env OMP_NUM_THREADS=1")
    argv = liggghts.Profile(str(exe)).argv("in.pdsim", "log.liggghts")
    assert argv[argv.index("env"):argv.index("env") + 3] == ["env", "OMP_NUM_THREADS=1", str(exe)]
    with pytest.raises(ConfigError, match="launcher"):
        liggghts.Profile(str(exe), 'mpirun "-np').launcher_argv


@needs_liggghts
@pytest.mark.liggghts
def test_a_real_run_goes_through_the_launcher(tmp_path):
    engine = engines.get("liggghts", launcher="env PDSIM_TEST_LAUNCHER=1")
    result = simulate(small_config(periods=2, transient=0, particles=2), tmp_path, engine=engine)
    assert result.valid
    assert engine.provenance()["liggghts_launcher"] == ["env", "PDSIM_TEST_LAUNCHER=1"]


def test_a_campaign_file_carries_an_engine_profile(tmp_path):
    base = '[base]\nconfinement = "q1d"\nfrequency_hz = 160\naccel_g = 3\n'
    path = tmp_path / "c.toml"
    path.write_text(base + '[liggghts]\nlauncher = "mpirun -np 2"\n')
    campaign = spec.read(path)
    assert campaign.profiles == {"liggghts": {"launcher": "mpirun -np 2"}}
    path.write_text(base + '[liggghts]\nthreads = "2"\n')
    with pytest.raises(CampaignError, match="not a profile of the liggghts engine"):
        spec.read(path)
    path.write_text(base + '[liggghts]\nlauncher = 2\n')
    with pytest.raises(CampaignError, match="liggghts.launcher: must be a string"):
        spec.read(path)


def test_the_model_is_engine_neutral():
    setup = model.setup(small_config(confinement="3d", particles=40))
    assert setup.positions_m.shape == (40, 3)
    assert setup.time.total_steps == timestep.time_grid(small_config(confinement="3d", particles=40)).total_steps
    assert setup.domain.zlo < setup.drive.z0_m < setup.domain.zhi


@pytest.mark.engine
def test_a_campaign_runner_leaves_compiled_kernels_to_its_workers():
    """warm_up(load=False) loads nothing when numba's cache holds the kernels (the workers load them)."""
    import subprocess
    import sys

    from pdsim.engines.native import engine as native

    native.compile_seconds()  # the cache now holds them
    probe = ("from pdsim.engines.native import engine as e; e.NativeEngine().warm_up(load={}); "
             "print((False, False) not in e._ready_s)")
    for load, untouched in ((False, "True"), (True, "False")):
        out = subprocess.run([sys.executable, "-c", probe.format(load)], capture_output=True, text=True, check=True)
        assert out.stdout.strip() == untouched


def test_a_compile_still_needed_says_so_with_its_duration_before_it_starts(monkeypatch):
    """The first run of spheres of several classes compiles a variant of its own (about a minute):
    it is announced before, never done in silence."""
    from pdsim.engines.native import engine as native

    said, order = [], []
    monkeypatch.setattr(native, "kernels_cached", lambda blocked=False, several=False: not several)
    monkeypatch.setattr(native, "_ready", lambda blocked, several=False: order.append((blocked, several)) or 0.0)
    monkeypatch.setattr(native, "_ready_s", {})
    native.warm_up(lambda text: (said.append(text), order.append("said")), several=True)
    assert said == [native.SEVERAL_NOTE] and "about 35-50 s" in said[0]
    assert order == [(False, False), "said", (False, True)]  # said before the compile it announces
