"""Property-based fuzzing of the design path's files (hypothesis): the shipped design files truncated,
byte-mutated and with values of the wrong type at random places, and an optimiser's study.db damaged at
random bytes. Each reader gives its answer or a ConfigError naming what is wrong; nothing else."""

from __future__ import annotations

import copy
import math
import shutil
import tomllib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pdsim.design import spec, storage
from pdsim.errors import ConfigError
from test_hardening_design import study  # noqa: F401 (the fixture: a one-design study to damage)
from tests.fuzz_util import mutated, truncated
from tests.paths import ROOT

DESIGNS = sorted((ROOT / "campaigns" / "designs").glob("*.toml"))
SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**20, 10**20), st.floats(allow_nan=True),
                    st.text(max_size=8), st.just(math.inf), st.just(-1), st.just(0))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                       st.dictionaries(st.text(max_size=6), inner, max_size=3)),
                      max_leaves=6)


def _paths(table, prefix=()):
    for key, value in table.items():
        yield (*prefix, key)
        if isinstance(value, dict):
            yield from _paths(value, (*prefix, key))


def _replace(table: dict, path: tuple, value) -> dict:
    out = copy.deepcopy(table)
    inner = out
    for key in path[:-1]:
        inner = inner[key]
    if value is None:
        del inner[path[-1]]
    else:
        inner[path[-1]] = value
    return out


def _read(path: Path):
    try:
        return spec.read(path)
    except ConfigError:
        return None


@pytest.mark.slow
@SETTINGS
@given(data=st.data())
def test_a_design_file_with_a_value_of_any_type_anywhere_is_read_or_refused(tmp_path, data):
    import tomli_w

    source = data.draw(st.sampled_from(DESIGNS))
    table = tomllib.loads(source.read_text())
    path = data.draw(st.sampled_from(list(_paths(table))))
    value = data.draw(values)
    try:
        text = tomli_w.dumps(_replace(table, path, value))
    except (TypeError, ValueError):  # not representable in TOML (a None in a list): not a file anyone has
        return
    target = tmp_path / "design.toml"
    target.write_text(text)
    _read(target)


@SETTINGS
@given(data=st.data())
def test_a_truncated_or_byte_mutated_design_file_is_read_or_refused(tmp_path, data):
    raw = data.draw(st.sampled_from(DESIGNS)).read_bytes()
    target = tmp_path / "design.toml"
    target.write_bytes(data.draw(truncated(raw) if data.draw(st.booleans()) else mutated(raw)))
    _read(target)


@pytest.mark.engine
@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_a_study_damaged_at_random_bytes_opens_or_is_refused_naming_it(study, tmp_path_factory, data):
    from pdsim.errors import StudyFileError

    where = tmp_path_factory.mktemp("damaged")
    shutil.copytree(study, where, dirs_exist_ok=True)
    db = where / "tiny.opt" / "study.db"
    raw = db.read_bytes()
    db.write_bytes(data.draw(truncated(raw) if data.draw(st.booleans()) else mutated(raw)))
    plan = spec.read(where / "design.toml")
    try:
        opened = storage.open_study(plan)
    except StudyFileError as err:
        assert "study.db" in str(err)
    else:
        try:
            _ = [t.params for t in opened.trials]
        except Exception as err:  # pragma: no cover - what the test is for
            pytest.fail(f"a study that opened cannot be read: {type(err).__name__}: {err}")
