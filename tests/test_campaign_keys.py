"""Run keys: the hash of the type-normalised state point, pinned; and a record that no longer
hashes to its name is refused."""

from __future__ import annotations

import json

import pytest

from pdsim.campaign import spec
from pdsim.campaign.errors import RecordMismatch
from pdsim.campaign.keys import normalise, run_key, state_point
from pdsim.campaign.record import DAMAGED, PENDING, RunRecord, inspect, read_state, write_state
from pdsim.campaign.runner import plan
from pdsim.config import RunConfig

PINNED_STATE = {"config": {"frequency_hz": 160, "dt": "paper", "box_m": None, "limit_force": False,
                           "n": [1, 2.5]}, "engine": "liggghts"}
PINNED_KEY = "e64f41a73bbe72d4"
"""Changing this means every existing run directory gets a new name, i.e. every campaign is redone."""


def test_the_key_of_a_known_state_point_is_pinned():
    assert run_key(PINNED_STATE) == PINNED_KEY


def test_ints_and_floats_of_equal_value_are_the_same_run():
    assert run_key({"f": 160, "x": [1, -0.0]}) == run_key({"x": [1.0, 0.0], "f": 160.0})
    a = RunConfig(confinement="q1d", frequency_hz=160, accel_g=3, periods=4, blocks=2)
    b = RunConfig(confinement="q1d", frequency_hz=160.0, accel_g=3.0, periods=4.0, blocks=2)
    assert run_key(state_point(a, "t", "v")) == run_key(state_point(b, "t", "v"))


def test_booleans_strings_and_none_are_not_numbers():
    assert normalise({"a": True, "b": None, "c": "1"}) == {"a": True, "b": None, "c": "1"}
    assert run_key({"a": True}) != run_key({"a": 1})
    assert run_key({"a": "1"}) != run_key({"a": 1})


def test_anything_that_changes_the_run_changes_the_key():
    config = RunConfig(confinement="q1d", frequency_hz=160, accel_g=3)
    base = run_key(state_point(config, "t", "v"))
    assert run_key(state_point(config.replace(accel_g=3.0001), "t", "v")) != base
    assert run_key(state_point(config.replace(seed=2), "t", "v")) != base
    assert run_key(state_point(config, "other templates", "v")) != base
    assert run_key(state_point(config, "t", "another engine version")) != base


def test_campaign_files_spelling_numbers_differently_give_the_same_keys(tmp_path):
    text = '[base]\nconfinement = "q1d"\nfrequency_hz = {f}\nperiods = 4\nblocks = 2\n[sweep]\naccel_g = [{a}]\n'
    (tmp_path / "a.toml").write_text(text.format(f="160", a="2, 3"))
    (tmp_path / "b.toml").write_text(text.format(f="160.0", a="2.0, 3.0e0"))
    keys = [[p.key for p in plan(*spec.load(tmp_path / name))] for name in ("a.toml", "b.toml")]
    assert keys[0] == keys[1] and len(set(keys[0])) == 2


def test_a_state_point_that_no_longer_hashes_to_its_directory_is_refused(tmp_path):
    state = state_point(RunConfig(confinement="q1d", frequency_hz=160, accel_g=3), "t", "v")
    record = RunRecord.at(tmp_path, run_key(state))
    write_state(record, state)
    assert read_state(record) == state
    assert inspect(record).status == PENDING
    edited = json.loads(record.state_file.read_text())
    edited["config"]["frequency_hz"] = 160.5
    record.state_file.write_text(json.dumps(edited))
    with pytest.raises(RecordMismatch, match="hashes to .* not to the directory name"):
        read_state(record)
    assert inspect(record).status == DAMAGED
    with pytest.raises(RecordMismatch):
        write_state(record, state)  # the runner will not paper over it either


def test_write_state_refuses_a_state_for_another_key(tmp_path):
    with pytest.raises(ValueError, match="hashes to"):
        write_state(RunRecord.at(tmp_path, "0123456789abcdef"), normalise(PINNED_STATE))
