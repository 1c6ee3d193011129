"""The campaign runner with the real LIGGGHTS binary on tiny runs: records, skip-if-complete,
collect, damaged and failed runs. A fake binary is used only to make one run fail."""

from __future__ import annotations

import json
import shutil
import stat
from pathlib import Path

import pandas as pd
import pytest

from campaign_util import cli, events, output_dir, provenances, statuses, write_campaign
from conftest import needs_liggghts

pytestmark = [needs_liggghts, pytest.mark.liggghts]

ACCELS = (2.0, 3.0, 4.0)


@pytest.fixture(scope="module")
def done(tmp_path_factory) -> Path:
    """A campaign of three runs, run once to completion; tests that change it work on a copy."""
    path = write_campaign(tmp_path_factory.mktemp("done"), ACCELS)
    out = cli("campaign", "run", str(path), "--workers", "2")
    assert out.returncode == 0, out.stderr
    return path


def copy_of(done: Path, tmp_path: Path) -> Path:
    shutil.copytree(done.parent, tmp_path / "c")
    return tmp_path / "c" / done.name


def test_every_run_is_recorded_with_provenance(done):
    assert set(statuses(done).values()) == {"complete"}
    runs = output_dir(done) / "runs"
    assert len(list(runs.iterdir())) == len(ACCELS)
    for run in runs.iterdir():
        names = {p.name for p in run.iterdir()}
        assert {"state.json", "config.json", "in.pdsim", "log.liggghts", "timeseries.npz", "result.json",
                "provenance.json", "samples.txt.gz"} <= names
        prov = json.loads((run / "provenance.json").read_text())
        assert prov["status"] == "complete" and prov["key"] == run.name
        for field in ("pdsim_version", "git_commit", "git_dirty", "liggghts_version", "host", "start_utc",
                      "end_utc", "wall_s", "inputs_digest", "liggghts_version"):
            assert field in prov, field
        assert prov["liggghts_version"].startswith("LIGGGHTS")
        assert prov["command"]["argv"][1:4] == ["campaign", "run", str(done)]
        assert prov["wall_s"] > 0


def test_rerun_of_a_complete_campaign_runs_nothing(done):
    before = provenances(done)
    n_events = len(events(done))
    out = cli("campaign", "run", str(done))
    assert out.returncode == 0, out.stderr
    assert "(0 run now)" in out.stdout
    assert provenances(done) == before
    new = events(done)[n_events:]
    assert [e["event"] for e in new] == ["campaign_start", "campaign_end"]
    assert new[0]["to_do"] == 0


def test_status_counts_without_running(done, tmp_path):
    path = copy_of(done, tmp_path)
    victim = next((output_dir(path) / "runs").iterdir())
    (victim / "result.json").unlink()
    out = cli("campaign", "status", str(path))
    assert out.returncode == 1
    assert "3 runs: 2 complete, 0 failed, 0 running, 1 pending, 0 damaged" in out.stdout
    assert not (victim / "result.json").exists()


def test_collect_gives_one_row_per_run(done, tmp_path):
    out = cli("campaign", "collect", str(done), "--out", str(tmp_path / "table"))
    assert out.returncode == 0, out.stderr
    csv = pd.read_csv(tmp_path / "table.csv")
    parquet = pd.read_parquet(tmp_path / "table.parquet")
    assert len(csv) == len(parquet) == len(ACCELS)
    assert sorted(parquet["accel_g"]) == list(ACCELS)
    assert set(parquet["key"]) == set(statuses(done))
    for column in ("measured_accel_g", "m_over_mp", "m_over_mp_err", "eta", "eta_err", "eta_over_mass_ratio",
                   "eta_over_mass_ratio_err", "wall_s", "confinement", "frequency_hz", "engine"):
        assert parquet[column].notna().all(), column
    assert (abs(parquet["measured_accel_g"] - parquet["accel_g"]) < 0.2 * parquet["accel_g"]).all()
    pd.testing.assert_frame_equal(csv[["accel_g", "eta"]], parquet[["accel_g", "eta"]])


@pytest.mark.parametrize("tamper, reason", [
    (lambda run: _edit(run / "state.json", lambda s: s["config"].update(frequency_hz=150.0)), "hashes to"),
    (lambda run: _edit(run / "config.json", lambda c: c.update(periods=5)), "differs from state.json"),
    (lambda run: _edit(run / "result.json", lambda r: r.update(steps=r["steps"] + 1)), "this code derives"),
])
def test_an_edited_run_is_damaged_and_never_reused_or_overwritten(done, tmp_path, tamper, reason):
    path = copy_of(done, tmp_path)
    run = sorted((output_dir(path) / "runs").iterdir())[0]
    tamper(run)
    snapshot = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()}
    status = cli("campaign", "status", str(path))
    assert f"damaged   " in status.stdout and reason in status.stdout, status.stdout
    out = cli("campaign", "run", str(path))
    assert out.returncode == 1
    assert "damaged" in out.stdout and "(0 run now)" in out.stdout
    assert {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()} == snapshot


def _edit(path: Path, change) -> None:
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")


def test_a_failing_run_does_not_stop_the_others(tmp_path):
    real = shutil.which("liggghts")
    fake = tmp_path / "liggghts"
    # Fails the run whose config.json (written before the engine starts) has A_gamma/g = 3,
    # and runs the real binary for the others.
    fake.write_text(f"""#!/bin/sh
if grep -q '"accel_g": 3.0,' config.json; then echo "ERROR: fake failure for the test"; exit 1; fi
exec {real} "$@"
""")
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    path = write_campaign(tmp_path / "c", ACCELS)
    out = cli("campaign", "run", str(path), "--workers", "2", env={"PDSIM_LIGGGHTS": str(fake)})
    assert out.returncode == 1, out.stderr
    assert sorted(statuses(path).values()) == ["complete", "complete", "failed"]
    failed = [p for p in provenances(path).values() if p["status"] == "failed"]
    assert len(failed) == 1
    assert "LIGGGHTS exited with status 1" in failed[0]["error"]
    assert "ERROR: fake failure for the test" in failed[0]["log_tail"]
    assert "failed" in out.stdout and "accel_g=3" in out.stdout

    again = cli("campaign", "run", str(path), env={"PDSIM_LIGGGHTS": str(fake)})
    assert again.returncode == 1 and "(0 run now)" in again.stdout

    retried = cli("campaign", "run", str(path), "--retry-failed")
    assert retried.returncode == 0, retried.stdout + retried.stderr
    assert "(1 run now)" in retried.stdout
    assert set(statuses(path).values()) == {"complete"}


def test_a_refused_campaign_starts_nothing(tmp_path):
    path = write_campaign(tmp_path, ACCELS)
    path.write_text(path.read_text().replace("periods = 4", "periods = -4"))
    out = cli("campaign", "run", str(path))
    assert out.returncode == 2
    assert f"{path}: base.periods: " in out.stderr
    assert not output_dir(path).exists()


def test_a_native_campaign_records_the_numba_version(tmp_path):
    path = write_campaign(tmp_path / "c", (2.0, 3.0))
    path.write_text(path.read_text().replace("[base]", '[base]\nengine = "native"'))
    out = cli("campaign", "run", str(path), "--workers", "2")
    assert out.returncode == 0, out.stdout + out.stderr
    assert set(statuses(path).values()) == {"complete"}
    from importlib.metadata import version

    for prov in provenances(path).values():
        assert prov["engine"] == "native" and prov["numba_version"] == version("numba")
        assert prov["engine_version"].startswith("pdsim-native ")
        assert "liggghts_version" not in prov


def test_complete_but_invalid_runs_are_listed(done, tmp_path):
    path = copy_of(done, tmp_path)
    run = sorted((output_dir(path) / "runs").iterdir())[0]
    _edit(run / "result.json", lambda r: r.update(valid=False, invalid_reason="a sphere left the box"))
    out = cli("campaign", "status", str(path))
    assert out.returncode == 0  # complete: rerunning would give the same
    assert "1 complete runs are invalid" in out.stdout
    assert f"[{run.name}]: a sphere left the box" in out.stdout


def test_one_worker_process_serves_many_runs_and_each_keeps_its_own_log(tmp_path):
    """Imports and the native kernels are loaded once per worker, not once per run."""
    path = write_campaign(tmp_path / "c", (2.0, 3.0, 4.0, 5.0))
    path.write_text(path.read_text().replace("[base]", '[base]\nengine = "native"'))
    out = cli("campaign", "run", str(path), "--workers", "1")
    assert out.returncode == 0, out.stdout + out.stderr
    provs = provenances(path)
    assert set(statuses(path).values()) == {"complete"} and len(provs) == 4
    assert len({p["pid"] for p in provs.values()}) == 1
    for run in (output_dir(path) / "runs").iterdir():
        assert (run / "worker.log").exists() and (run / "native.log").exists()
