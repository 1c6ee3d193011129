"""Fig. 4's claims read each way (pdsim.studies.paper.readings): the readings are an extract that a bundle
keeps and checks, a bundle's run gains them from a campaign that ran it again, every reading is made on
the same runs, and each one changes exactly the columns it names."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pdsim.analysis.readings import Readings
from pdsim.errors import ReadError
from pdsim.studies.paper import extracts, readings, study
from tests import paths

DATA = paths.DATA / "paper"
SAMPLE = Readings(m_spring_kg=0.01, m_spring_err_kg=0.001, m_walls_kg=0.0098, m_walls_err_kg=0.0012,
                  m_walls_magnitude_kg=0.02, m_walls_magnitude_err_kg=float("nan"), accel_measured_g=4.6,
                  accel_drive_g=4.61)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    where = tmp_path_factory.mktemp("tiny")
    shutil.copytree(DATA / "runs", where / "runs")
    frame = pd.read_csv(DATA / "tiny_8.csv")
    frame["converged"] = True
    frame.to_csv(where / "tiny_8.csv", index=False)
    return study.load([where / "tiny_8.csv"])


def _parts(record) -> dict:
    return {name.rsplit("/", 1)[1]: array for name, array in extracts.to_arrays("readings", "k", record).items()}


def test_readings_round_trip_as_floats_and_damaged_ones_are_named():
    arrays = extracts.to_arrays("readings", "k", SAMPLE)
    back = extracts.from_arrays("readings", "k", arrays)
    assert type(back.m_walls_kg) is float
    assert back.m_walls_kg == SAMPLE.m_walls_kg and np.isnan(back.m_walls_magnitude_err_kg)
    assert extracts.check("readings", _parts(SAMPLE)) == ""  # an unknown error (nan) is allowed
    bad = _parts(SAMPLE)
    bad["m_walls_err_kg"] = np.array(-1.0)
    assert "m_walls_err_kg is not an error" in extracts.check("readings", bad)
    bad = _parts(SAMPLE)
    bad["m_walls_kg"] = np.array(np.inf)
    assert "m_walls_kg holds a value that is not finite" == extracts.check("readings", bad)
    bad = _parts(SAMPLE)
    bad["accel_drive_g"] = np.array([1.0, 2.0])
    assert "accel_drive_g has the shape (2,), not ()" == extracts.check("readings", bad)
    bad = _parts(SAMPLE)
    del bad["accel_measured_g"]
    assert extracts.check("readings", bad) == "accel_measured_g is missing"


class _Store:
    """A store holding one run, with or without its readings."""

    def __init__(self, key, found):
        self.configs, self.found, self.requested = {key: None}, found, set()

    def config(self, key):
        return None

    def extract(self, kind, key):
        if self.found is None:
            raise ReadError(Path("extracts.npz"), f"holds no {kind} of run {key}")
        return self.found


def test_a_bundles_run_gains_its_readings_from_a_campaign_that_ran_it_again():
    combined = study.CombinedStore(_Store("k", None), _Store("k", SAMPLE))
    assert combined.extract("readings", "k") is SAMPLE
    assert combined.requested == {("readings", "k")}
    nowhere = study.CombinedStore(_Store("k", None), _Store("other", SAMPLE))
    with pytest.raises(ReadError, match="holds no readings"):
        nowhere.extract("readings", "k")
    assert nowhere.requested == set()  # a bundle written from it would not hold what was never found


def test_every_reading_is_made_on_the_same_runs_and_changes_only_what_it_names(tiny):
    have = readings.runs(tiny)
    assert len(have) == len(tiny.where(frequency_hz=8.0).runs) >= 5
    # Eq. (11) recomputed from the series is the run's own m
    np.testing.assert_allclose(have["m_spring_over_mp"], have["m_over_mp"], rtol=1e-9, atol=1e-12)
    for r in readings.READINGS:
        read = readings.read_as(have, r)
        assert list(read["key"]) == list(have["key"])
        m_moved = not np.array_equal(read["m_over_mp"], have["m_over_mp"])
        a_moved = not np.array_equal(read["measured_accel_g"], have["measured_accel_g"])
        assert m_moved == (r.m != "own") and a_moved == r.drive_accel, r.name
        if r.drive_accel:
            assert (read["measured_accel_g"] == read["target_accel_g"]).all() and (read["measured_accel_g_err"] == 0).all()
    magnitude = readings.read_as(have, readings.READINGS[2])["m_over_mp"]
    walls = readings.read_as(have, readings.READINGS[1])["m_over_mp"]
    assert (magnitude >= walls.abs() - 1e-12).all()  # counts the loss as mass: never negative


def test_the_section_tells_each_verdict_that_a_reading_changes(tiny):
    own = readings.section(tiny)
    table = own.table()
    assert list(table.columns) == ["claim", *(r.label for r in readings.READINGS)]
    assert len(table) == 4  # Fig. 4's claims: jumps, no negative m, the bounds, confinement
    changed = own.changed()
    differs = sum((table[r.label] != table[readings.READINGS[0].label]).sum() for r in readings.READINGS[1:])
    assert len(changed) == differs
    assert ("no reading changes any of its 4 verdicts" in own.summary()) == (differs == 0)
    assert own.runs == len(readings.runs(tiny)) and own.eq11_deviation < 1e-9


def test_no_series_no_section(tiny):
    class Nothing:
        configs: dict = {}

        def extract(self, kind, key):
            raise ReadError(Path("x"), "no series")

    assert readings.section(study.Study(tiny.runs, tiny.sources, Nothing())) is None
