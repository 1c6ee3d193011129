"""The map of m/m_p over column length (pdsim.studies.paper.columns): its minimum located with the cells
the map cannot tell from it, its figure, and a results bundle grown by a campaign of it (the report and
the figures read the bundle and the campaign together)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from campaign_util import cli
from pdsim.studies.paper import columns
from tests.paths import ROOT


def _cells(values: dict) -> pd.DataFrame:
    rows = [{"engine": "native", "confinement": conf, "particles": n, "damping": 1.0, "drive": "coupled",
             "stiffness": "Hertz", "target_accel_g": a, "seeds": 4, "seeds_pooled": 4, "m_over_mp": m,
             "m_over_mp_err": e, "eta_over_mass_ratio": 0.1, "eta_over_mass_ratio_err": 0.01, "measured_accel_g": a}
            for (conf, n, a), (m, e) in values.items()]
    return pd.DataFrame(rows)


def test_the_minimum_is_the_lowest_cell_and_near_it_are_those_within_two_combined_errors():
    cells = _cells({("1d", 10, 6.0): (0.02, 0.003), ("1d", 50, 9.0): (-0.060, 0.003),
                    ("1d", 40, 9.0): (-0.056, 0.002), ("1d", 40, 12.0): (-0.040, 0.002),
                    ("q1d", 30, 20.0): (-0.04, 0.002), ("q1d", 10, 6.0): (0.05, 0.002)})
    low_1d, low_q1d = columns.minima(cells)
    assert (low_1d.confinement, low_1d.particles, low_1d.accel_g) == ("1d", 50, 9.0)
    assert low_1d.m_over_mp == -0.060 and low_1d.lengths == (40, 50) and low_1d.accelerations == (9.0, 9.0)
    assert (low_q1d.particles, low_q1d.lengths) == (30, (30, 30))


def test_the_summary_quotes_the_confirmation_not_the_maps_biased_minimum():
    cells = _cells({("1d", 50, 9.0): (-0.060, 0.003), ("1d", 10, 9.0): (0.01, 0.003)})
    text = columns.summary(columns.minima(cells), (-0.052, 0.002, "1d, 50 spheres"))
    assert "-0.060 ± 0.003" in text and "-0.052 ± 0.002 (1d, 50 spheres)" in text and "shallower" in text
    deep = columns.summary(columns.minima(cells), (-0.3, 0.01, "x"))
    assert "as deep as the paper's" in deep


@pytest.mark.slow
def test_the_figure_is_drawn(tmp_path):
    cells = _cells({(c, n, a): (-0.001 * n / a, 0.002) for c in ("1d", "q1d") for n in (10, 50, 200)
                    for a in (6.0, 12.0)})
    png, pdf = columns.figure(cells, tmp_path)
    assert png.stat().st_size > 10_000 and pdf.exists()


TINY = """description = "a tiny column map"
output = "out"

[base]
engine = "native"
frequency_hz = 160
periods = 4
transient = 1
blocks = 2
samples_per_period = 50
settle_s = 0.002
settle_check = false
damping_factor = 1

[sweep]
confinement = ["1d"]
particles = [10, 20]
accel_g = [9]
seeds = 2
"""


@pytest.fixture(scope="module")
def tiny_map(tmp_path_factory) -> Path:
    where = tmp_path_factory.mktemp("columns")
    (where / "tiny_map.toml").write_text(TINY)
    done = cli("-q", "campaign", "run", "tiny_map.toml", cwd=where, timeout=300)
    assert done.returncode == 0, done.stderr
    return where


@pytest.mark.slow
def test_the_shipped_bundle_draws_the_column_map(tmp_path):
    drawn = cli("figure", "negative_mass_columns", "--from", str(ROOT / "docs" / "results" / "bundle"),
                "--out", str(tmp_path / "f"), timeout=300)
    assert drawn.returncode == 0, drawn.stderr
    assert (tmp_path / "f" / "negative_mass_columns.png").stat().st_size > 10_000


@pytest.mark.engine
def test_a_bundle_grown_by_a_campaign_holds_both_and_a_run_in_both_once(tiny_map, tmp_path):
    from pdsim.studies.paper import bundle, study

    shipped = bundle.read(ROOT / "docs" / "results" / "bundle")
    more = study.load([tiny_map / "tiny_map.toml"])
    both = study.combine(shipped, more)
    assert len(both.runs) == len(shipped.runs) + len(more.runs)
    assert [s.name for s in both.sources] == [*(s.name for s in shipped.sources), "tiny_map"]
    key = more.runs["key"].iloc[0]
    assert both.store.config(key) == more.store.config(key)
    assert both.store.config(shipped.runs["key"].iloc[0]) == shipped.store.config(shipped.runs["key"].iloc[0])
    again = study.combine(both, more)  # the same campaign once more adds no run
    assert len(again.runs) == len(both.runs)
    # and through the command line: the grown bundle is written, read back with the same verdicts
    grown = cli("bundle", str(tiny_map / "tiny_map.toml"), "--from", str(ROOT / "docs" / "results" / "bundle"),
                "--out", str(tmp_path / "grown"), timeout=300)
    assert grown.returncode == 0, grown.stderr
    assert "the same verdicts" in grown.stdout
    assert len(bundle.read(tmp_path / "grown").runs) == len(both.runs)
