"""The results bundle: the shipped one regenerates the shipped report byte for byte (apart from its date),
a bundle written from campaigns reads back to the same verdicts and figures, runs whose directories are
gone come from their collected tables, and bad bundles are refused with the file named."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pdsim.cli.main import main
from pdsim.studies.paper import bundle, readings, study, verdicts
from tests.campaign_util import native_campaign
from tests import paths
from tests.paths import ROOT

SHIPPED = ROOT / "docs" / "results" / "bundle"
REPORT = ROOT / "docs" / "results" / "report"
DATA = paths.DATA / "paper"


def _without_date(text: str) -> str:
    first, _, rest = text.partition("\n")
    return first.split(" (written")[0] + "\n" + rest


@pytest.mark.slow
def test_the_shipped_bundle_regenerates_the_shipped_report(regenerated_report):
    tmp_path, took = regenerated_report
    assert _without_date((tmp_path / "claims.md").read_text()) == _without_date((REPORT / "claims.md").read_text())
    shipped = sorted(p.name for p in REPORT.iterdir() if p.suffix in (".png", ".pdf") and p.stem != "screenshot")
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix in (".png", ".pdf")) == shipped
    meta = json.loads((SHIPPED / bundle.META).read_text())
    assert meta["runs"] == int(_without_date((REPORT / "claims.md").read_text()).split(" runs")[0].split()[-1])
    assert sum((SHIPPED / name).stat().st_size for name in bundle.FILES) < 20e6
    print(f"report from the shipped bundle in {took:.0f} s")  # the issue asks < 2 min on 2 cores


def _tiny_tables(tmp_path: Path) -> list[Path]:
    shutil.copytree(DATA / "runs", tmp_path / "runs")
    out = []
    for name in ("tiny_160.csv", "tiny_8.csv", "tiny_fr.csv"):
        frame = pd.read_csv(DATA / name)
        frame["converged"] = True  # so that the verdicts are tested, not all 'not tested'
        frame.to_csv(tmp_path / name, index=False)
        out.append(tmp_path / name)
    return out


@pytest.mark.slow
def test_a_bundle_reads_back_the_verdicts_and_figures_of_its_campaigns(tmp_path, capsys):
    tables = _tiny_tables(tmp_path / "data")
    out = tmp_path / "bundle"
    assert main(["bundle", *map(str, tables), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "read back: the same verdicts" in said
    direct, packed = study.load(tables), bundle.read(out)
    assert verdicts.verdicts(direct) == verdicts.verdicts(packed)
    assert len(packed.runs) == len(direct.runs)
    for column in ("m_over_mp", "m_over_mp_err", "eta_over_mass_ratio", "measured_accel_g"):
        assert np.array_equal(packed.runs[column].to_numpy(float), direct.runs[column].to_numpy(float))
    assert list(packed.runs["variant"]) == list(direct.runs["variant"])
    # only what the report reads: Fig. 3's three examples, the landings of the five Fig. 5 runs and the
    # readings of every 8 Hz run (Fig. 4 read each way)
    with np.load(out / bundle.EXTRACTS) as data:
        kinds = {}
        for name in data.files:
            kinds.setdefault(name.split("/")[1], set()).add(name.split("/")[0])
    assert set(kinds) == {"impulse_histogram", "landing", "readings"}
    assert len(kinds["impulse_histogram"] | kinds["landing"]) <= 8
    at_8hz = direct.paper_part().baseline().where(frequency_hz=8.0, engine="native").runs["key"]
    assert kinds["readings"] == set(at_8hz) and len(at_8hz) >= 5
    # the same runs read each way, from the bundle as from the run directories
    assert readings.section(packed).table().equals(readings.section(direct).table())
    assert readings.section(packed).eq11_deviation < 1e-9
    # figures that read extracts, from the bundle alone, the run directories gone (the whole report from a
    # bundle: test_the_shipped_bundle_regenerates_the_shipped_report)
    shutil.rmtree(tmp_path / "data" / "runs")
    for name in ("fig3", "fig5"):
        assert main(["figure", name, "--from", str(out), "--out", str(tmp_path / "fig")]) == 0
        assert (tmp_path / "fig" / f"{name}.png").stat().st_size > 10_000
    # never replaced unless asked
    assert main(["bundle", *map(str, tables[:1]), "--out", str(out)]) == 2
    assert "--overwrite" in capsys.readouterr().err


@pytest.mark.engine
def test_runs_whose_directories_are_gone_come_from_their_collected_table(tmp_path, capsys):
    path = tmp_path / "short.toml"
    path.write_text(native_campaign(accels=(2, 3)))
    assert main(["-q", "campaign", "run", "--workers", "1", str(path)]) == 0
    assert main(["campaign", "collect", str(path), "--out", str(tmp_path / "tables" / "short")]) == 0
    before = study.load([path])
    shutil.rmtree(tmp_path / "out" / "runs")
    after = study.load([path], tables=tmp_path / "tables")
    assert set(after.runs["record"]) == {"table short.csv"} and set(before.runs["record"]) == {"run directory"}
    assert list(after.runs["key"]) == list(before.runs["key"])
    for column in ("m_over_mp", "eta_over_mass_ratio", "measured_accel_g", "seed", "variant"):
        assert list(after.runs[column]) == list(before.runs[column])
    assert list(after.runs["engine_version"]) == list(before.runs["engine_version"])
    # without the table there is nothing to read
    assert main(["report", str(path), "--out", str(tmp_path / "r")]) == 4


@pytest.mark.slow
def test_bad_bundles_and_sources_are_refused_naming_the_file(tmp_path, capsys):
    assert main(["report", "--out", str(tmp_path / "r")]) == 2
    assert "--from" in capsys.readouterr().err
    # a source beside the bundle is read with it (tests/studies/test_columns.py); one that does not exist is refused
    assert main(["report", str(tmp_path / "absent.csv"), "--from", str(SHIPPED), "--out", str(tmp_path / "r")]) == 4
    assert "absent.csv" in capsys.readouterr().err
    # a damaged bundle is damaged input: refused before anything is drawn (exit 2)
    assert main(["report", "--from", str(tmp_path / "nothing"), "--out", str(tmp_path / "r")]) == 2
    assert "not a results bundle" in capsys.readouterr().err
    partial = tmp_path / "partial"
    partial.mkdir()
    shutil.copy(SHIPPED / bundle.RUNS, partial / bundle.RUNS)
    shutil.copy(SHIPPED / bundle.META, partial / bundle.META)
    assert main(["figure", "fig2", "--from", str(partial), "--out", str(tmp_path / "r")]) == 2
    assert "extracts.npz" in capsys.readouterr().err
    (partial / bundle.EXTRACTS).write_bytes(b"not a zip")
    (partial / bundle.META).write_text(json.dumps({"format": 99}))
    assert main(["figure", "fig2", "--from", str(partial), "--out", str(tmp_path / "r")]) == 2
    assert "format 99" in capsys.readouterr().err
