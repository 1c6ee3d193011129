"""Every reader of the files users bring, given damaged copies of the shipped files (cut short, bytes
changed, a value anywhere replaced by one of another type or left out), reads what it can use or refuses
the file as bad input (a ConfigError naming it), never anything else; through the command line that is
exit 2 and no traceback."""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pdsim.errors import ConfigError
from tests.campaign_util import cli
from tests.conftest import small_config
from tests.fuzz_util import mutated, truncated
from tests.paths import ROOT

SURFACES = sorted((ROOT / "docs" / "results" / "design").glob("*_surface.json"))
CAMPAIGNS = [ROOT / "campaigns" / f"{name}.toml" for name in
             ("demo", "fig2_160hz", "crossval_mixture_40hz", "crossval_lid_3d_20hz", "design_glass_surface")]
BUNDLE = ROOT / "docs" / "results" / "bundle"

FUZZ = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                       HealthCheck.data_too_large, HealthCheck.large_base_example])
"""Bounded, and the same examples on every run: a failure found once is found again."""

DROP = object()
"""A replacement that leaves the value out (a key removed, a list shorter)."""


# -- damage ----------------------------------------------------------------------


def damaged_json(data, raw: bytes) -> bytes:
    """A JSON file's bytes cut short, with bytes changed, or with values of other types: one drawn."""
    damage = data.draw(st.sampled_from(["truncated", "mutated", "retyped"]))
    if damage == "retyped":
        return json.dumps(data.draw(retyped(json.loads(raw)))).encode()
    return data.draw(truncated(raw) if damage == "truncated" else mutated(raw))


def _paths(value, prefix=()):
    """Every place in a JSON or TOML value: tuples of keys and indices."""
    out = [prefix]
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, child in items:
        out += _paths(child, prefix + (key,))
    return out


def _others(none: bool):
    """Values of every type a hand edit may leave: a file's value replaced by one of these."""
    scalars = st.one_of(st.booleans(), st.integers(), st.sampled_from([0, -1, 10**30, 2**63]),
                        st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e308, -1e308, 1e-320]),
                        st.text(max_size=12), *([st.none()] if none else []))
    return st.one_of(scalars, st.just([]), st.just({}), st.lists(scalars, max_size=3),
                     st.dictionaries(st.text(max_size=6), scalars, max_size=2),
                     st.just([[[[1.0]]]]), st.just(DROP))


def retyped(value, none: bool = True, root: bool = True):
    """``value`` (a parsed JSON or TOML document) with one place given a value of another type, or left
    out; the places inside containers as likely as the leaves, so that whole tables are hit too."""
    every = [p for p in _paths(value) if p or root]
    containers = [p for p in every if isinstance(_at(value, p), (dict, list))]

    def apply(args):
        where, new = args
        out = json.loads(json.dumps(value))  # a deep copy
        if not where:
            return {} if new is DROP else new
        parent = _at(out, where[:-1])
        if new is DROP:
            del parent[where[-1]]
        else:
            parent[where[-1]] = new
        return out

    return st.tuples(st.one_of(st.sampled_from(containers), st.sampled_from(every)), _others(none)).map(apply)


def _at(value, where):
    for key in where:
        value = value[key]
    return value


def refused_or_read(read, path: Path):
    """What ``read(path)`` returns, or None if it refused ``path`` as bad input naming it; anything else
    it raises fails the test."""
    try:
        return read(path)
    except ConfigError as err:
        assert path.name in str(err), str(err)
        return None


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    """Where each example's damaged file is written (a fresh folder each)."""
    return tmp_path_factory.mktemp("damaged")


def _scratch(scratch: Path, name: str, data: bytes) -> Path:
    folder = Path(tempfile.mkdtemp(dir=scratch))
    (folder / name).parent.mkdir(exist_ok=True)
    (folder / name).write_bytes(data)
    return folder / name


# -- surfaces ---------------------------------------------------------------------


def _load_and_use(path: Path):
    """``design predict``'s use of a surface that loads: its primary, and a prediction inside it."""
    from pdsim.design import response, surrogate

    surface = surrogate.load(path)
    primary = response.primary_of(surface.damper["primary"])
    f = float(np.median(surface.frequency_hz))
    try:
        table = response.predict(surface, primary, [f], 1e-4, "base", draws=2)
    except ConfigError as err:  # e.g. a frequency the surface does not hold: said, not a crash
        assert err.parameter == "band", err
        return surface
    assert len(table)
    return surface


@pytest.mark.slow
@pytest.mark.parametrize("shipped", SURFACES, ids=lambda p: p.stem)
@FUZZ
@given(data=st.data())
def test_a_damaged_surface_is_read_or_refused(shipped, scratch, data):
    raw = shipped.read_bytes()
    text = damaged_json(data, raw)
    refused_or_read(_load_and_use, _scratch(scratch, "surface.json", text))


def renumbered(value):
    """``value`` with one number replaced by another, of any size and sign: the edits that may pass
    :func:`~pdsim.design.surrogate.load` and reach the prediction."""
    numbers = [p for p in _paths(value)
               if isinstance(_at(value, p), (int, float)) and not isinstance(_at(value, p), bool)]

    def apply(args):
        where, new = args
        out = json.loads(json.dumps(value))
        _at(out, where[:-1])[where[-1]] = new
        return out

    return st.tuples(st.sampled_from(numbers), st.one_of(st.floats(-1e6, 1e6), st.floats(1e-300, 1e-3),
                                                          st.integers(-10**6, 10**6))).map(apply)


@pytest.mark.slow
# numpy's, through scikit-learn's sample_y: numbers redrawn at random can leave a posterior covariance that is
# not positive semi-definite; the draws are made all the same, and predicting is what this test allows
@pytest.mark.filterwarnings("ignore:covariance is not symmetric positive-semidefinite:RuntimeWarning")
@pytest.mark.parametrize("shipped", SURFACES, ids=lambda p: p.stem)
@settings(FUZZ, max_examples=12)
@given(data=st.data())
def test_a_surface_with_other_numbers_is_refused_or_predicts(shipped, scratch, data):
    text = json.dumps(data.draw(renumbered(json.loads(shipped.read_bytes())))).encode()
    refused_or_read(_load_and_use, _scratch(scratch, "surface.json", text))


def test_a_surface_refuses_each_kind_of_damage_naming_what(tmp_path):
    from pdsim.design import surrogate

    good = json.loads(SURFACES[0].read_text())
    n = len(good["accel_g"])
    damages = [
        ("accel_g", lambda d: d.update(accel_g="0.3")),
        ("frequency_hz", lambda d: d.update(frequency_hz=d["frequency_hz"][:-1])),
        ("values.m_over_mp[0]", lambda d: d["values"]["m_over_mp"][0].pop()),
        ("values.m_over_mp[0][3]", lambda d: d["values"]["m_over_mp"][0].__setitem__(3, math.nan)),
        ("values.eta_over_mass_ratio[1][0]", lambda d: d["values"]["eta_over_mass_ratio"][1].__setitem__(0, -1.0)),
        ("values", lambda d: d["values"].pop("eta_over_mass_ratio")),
        ("kernels.m_over_mp", lambda d: d["kernels"].update(m_over_mp=[0.1, 0.2])),
        ("kernels.m_over_mp[1]", lambda d: d["kernels"]["m_over_mp"].__setitem__(1, 800.0)),
        ("damper.primary", lambda d: d["damper"].pop("primary")),
        ("damper.primary.mass_kg", lambda d: d["damper"]["primary"].update(mass_kg="1")),
        ("damper.primary.stiffness_N_m", lambda d: d["damper"]["primary"].update(stiffness_N_m=-5.0)),
        ("damper.mp_kg", lambda d: d["damper"].update(mp_kg=True)),
        ("transforms.eta_over_mass_ratio", lambda d: d["transforms"].update(eta_over_mass_ratio="softplus/inf")),
        ("accel_g[0]", lambda d: d["accel_g"].__setitem__(0, 1e300)),
        ("accel_g", lambda d: d.update(accel_g=[])),
        ("format", lambda d: d.pop("format")),
        ("accel_g", lambda d: d.update(accel_g=[1.0 + k for k in range(n)], frequency_hz=[30.0] * n)),
    ]
    for where, damage in damages:
        data = json.loads(json.dumps(good))
        damage(data)
        path = tmp_path / "s.json"
        path.write_text(json.dumps(data))
        with pytest.raises(ConfigError) as err:
            surrogate.load(path)
        message = str(err.value)
        assert f"cannot read the surface file {path}: {where}: " in message, message
    (tmp_path / "list.json").write_text("[1, 2]")
    with pytest.raises(ConfigError, match="is a JSON list"):
        surrogate.load(tmp_path / "list.json")
    (tmp_path / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ConfigError, match="nested too deeply"):
        surrogate.load(tmp_path / "deep.json")
    (tmp_path / "empty.json").write_text("")
    with pytest.raises(ConfigError, match="not valid JSON"):
        surrogate.load(tmp_path / "empty.json")


# -- campaign files ---------------------------------------------------------------


def _campaign(path: Path):
    """The campaign, after its ``[base]`` read as a run's configuration (``RunConfig.from_toml``)."""
    from pdsim.campaign import spec
    from pdsim.model.config import RunConfig

    refused_or_read(RunConfig.from_toml, path)  # the base alone may lack what the sweep gives: refused
    return spec.load(path)


@pytest.mark.parametrize("shipped", CAMPAIGNS, ids=lambda p: p.stem)
@FUZZ
@given(data=st.data())
def test_a_damaged_campaign_file_is_read_or_refused(shipped, scratch, data):
    import tomllib

    tomli_w = pytest.importorskip("tomli_w")
    raw = shipped.read_bytes()
    damage = data.draw(st.sampled_from(["truncated", "mutated", "retyped"]))
    if damage == "retyped":
        try:
            text = tomli_w.dumps(data.draw(retyped(tomllib.loads(raw.decode()), none=False, root=False))).encode()
        except (TypeError, ValueError):  # a value TOML cannot hold: no such file can be written
            return
    else:
        text = data.draw(truncated(raw) if damage == "truncated" else mutated(raw))
    refused_or_read(_campaign, _scratch(scratch, shipped.name, text))


def test_a_campaign_refuses_each_kind_of_damage_naming_what(tmp_path):
    from pdsim.campaign import spec

    demo = (ROOT / "campaigns" / "demo.toml").read_text()
    mixture = (ROOT / "campaigns" / "crossval_mixture_40hz.toml").read_text()
    damages = [
        (b"\x80" + demo.encode(), "(file)", "not UTF-8"),
        (demo.replace("start = 1.5", f"start = {10**400}").encode(), "sweep.accel_g.start", "finite number"),
        (mixture.replace("radius_m = 0.0025", "radius_m = 1e-194").encode(), "base.dt", "too small"),
    ]
    for text, where, words in damages:
        path = tmp_path / "c.toml"
        path.write_bytes(text)
        with pytest.raises(ConfigError) as err:
            spec.load(path)
        assert str(err.value).startswith(f"{path}: {where}: ") and words in str(err.value), str(err.value)
    # an integer beyond 64 bits is a number like another (numpy could not space it): read, or refused as one
    (tmp_path / "c.toml").write_text(demo.replace("start = 1.5", f"start = {2**64}"))
    refused_or_read(spec.load, tmp_path / "c.toml")
    (tmp_path / "folder.toml").mkdir()
    with pytest.raises(ConfigError, match="is a directory, not a regular file"):
        spec.load(tmp_path / "folder.toml")


# -- results bundles --------------------------------------------------------------


@pytest.fixture(scope="module")
def small_bundle(tmp_path_factory) -> Path:
    """The shipped bundle's extracts with the runs they are of and a few more: a bundle that reads in a
    fraction of a second."""
    from pdsim.studies.paper import bundle

    out = tmp_path_factory.mktemp("bundle")
    with np.load(BUNDLE / bundle.EXTRACTS) as data:
        keys = {name.split("/")[0] for name in data.files}
    rows = pd.read_csv(BUNDLE / bundle.RUNS, dtype=str, keep_default_na=False)
    keep = rows["key"].isin(keys) | (rows.index < 8)
    rows[keep].to_csv(out / bundle.RUNS, index=False)
    shutil.copy(BUNDLE / bundle.META, out / bundle.META)
    shutil.copy(BUNDLE / bundle.EXTRACTS, out / bundle.EXTRACTS)
    assert len(bundle.read(out).runs) == keep.sum()
    return out


def _damaged_bundle(small: Path, name: str, data: bytes) -> Path:
    folder = Path(tempfile.mkdtemp(dir=small.parent))
    for other in small.iterdir():
        os.symlink(other, folder / other.name)  # the others as they are, without copying megabytes
    (folder / name).unlink()
    (folder / name).write_bytes(data)
    return folder / name


def _bundle_of(path: Path):
    from pdsim.studies.paper import bundle

    return bundle.read(path.parent)


@FUZZ
@given(data=st.data())
def test_a_damaged_bundle_json_is_read_or_refused(small_bundle, data):
    raw = (small_bundle / "bundle.json").read_bytes()
    text = damaged_json(data, raw)
    refused_or_read(_bundle_of, _damaged_bundle(small_bundle, "bundle.json", text))


@FUZZ
@given(data=st.data())
def test_a_truncated_or_changed_runs_table_is_read_or_refused(small_bundle, data):
    raw = (small_bundle / "runs.csv").read_bytes()
    text = data.draw(st.one_of(truncated(raw), mutated(raw)))
    refused_or_read(_bundle_of, _damaged_bundle(small_bundle, "runs.csv", text))


def test_damaged_extracts_are_refused(small_bundle):
    from pdsim.studies.paper import bundle

    raw = (small_bundle / bundle.EXTRACTS).read_bytes()
    with np.load(small_bundle / bundle.EXTRACTS) as data:
        arrays = {name: data[name] for name in data.files}
    name = next(n for n in arrays if n.endswith("/counts"))
    wrong = dict(arrays, **{name: arrays[name][:3]})
    for damaged in (b"", b"not a zip", raw[: len(raw) // 2], raw[:-10]):
        with pytest.raises(ConfigError, match="extracts.npz"):
            _bundle_of(_damaged_bundle(small_bundle, bundle.EXTRACTS, damaged))
    path = _damaged_bundle(small_bundle, bundle.EXTRACTS, b"")
    np.savez(path, **wrong)
    with pytest.raises(ConfigError, match="counts has the shape"):
        _bundle_of(path)


# -- particle dumps ---------------------------------------------------------------


@pytest.fixture(scope="module")
def dumped(tmp_path_factory) -> Path:
    """A short native run with particle output."""
    from pdsim.run import simulate

    path = tmp_path_factory.mktemp("run")
    simulate(small_config(engine="native", periods=2, transient=0, samples_per_period=20), path, dump_every=4)
    return path


@pytest.fixture(scope="module")
def read_dump(dumped):
    """The particle output of ``dumped`` as ``pdsim animate`` reads it, from a dump given in its place."""
    from pdsim import model
    from pdsim.rundir import dump
    from pdsim.rundir.layout import RunDir
    from pdsim.rundir.timeseries import TimeSeries
    from pdsim.run import load_config

    setup = model.settled(model.setup(load_config(dumped)), TimeSeries.load(RunDir(dumped).timeseries).meta)

    def read(path: Path):
        return dump.read(RunDir(path.parent.parent), setup.time.dt_s, setup.time.settle_steps, setup.spheres.count)

    return read


@pytest.mark.engine
@FUZZ
@given(data=st.data())
def test_a_damaged_dump_is_read_or_refused(dumped, read_dump, scratch, data):
    from pdsim.rundir import dump

    raw = (dumped / "dump" / dump.TEXT_NAME).read_bytes()
    text = data.draw(st.one_of(truncated(raw), mutated(raw)))
    shots = refused_or_read(read_dump, _scratch(scratch, f"dump/{dump.TEXT_NAME}", text))
    for shot in shots or ():
        assert np.isfinite(shot.x_m).all() and len(np.unique(shot.ids)) == len(shot.ids)


# -- through the command line -----------------------------------------------------


def _refused(out, *words):
    assert out.returncode == 2, out.stdout + out.stderr
    assert "Traceback" not in out.stderr, out.stderr
    for word in words:
        assert word in out.stderr, out.stderr


@pytest.mark.slow
def test_design_predict_refuses_a_damaged_surface_and_predicts_from_an_odd_one(tmp_path):
    data = json.loads(SURFACES[0].read_text())
    data["damper"]["primary"] = "heavy"
    (tmp_path / "bad.json").write_text(json.dumps(data))
    args = ["--base-amplitude", "1e-4", "--from", "26", "--to", "40", "--points", "3"]
    _refused(cli("design", "predict", str(tmp_path / "bad.json"), *args, "--out", str(tmp_path / "o"), timeout=120),
             "cannot read the surface file", "damper.primary")
    # damaged but usable: numbers far from the shipped ones, still in their ranges
    data = json.loads(SURFACES[0].read_text())
    data["damper"]["primary"].update(gravity_m_s2=1.0, mass_kg=50.0, extra="ignored")
    data["damper"]["mp_kg"] = 1e-6
    (tmp_path / "odd.json").write_text(json.dumps(data))
    out = cli("design", "predict", str(tmp_path / "odd.json"), *args, "--out", str(tmp_path / "o"), timeout=120)
    assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr


@pytest.mark.slow
def test_report_and_figure_refuse_a_damaged_bundle(small_bundle, tmp_path):
    bad = _damaged_bundle(small_bundle, "bundle.json", b"[1, 2]").parent
    _refused(cli("report", "--from", str(bad), "--out", str(tmp_path / "r"), timeout=120),
             "cannot read the results bundle", "bundle.json")
    bad = _damaged_bundle(small_bundle, "runs.csv", (small_bundle / "runs.csv").read_bytes()[:-300]).parent
    _refused(cli("figure", "fig2", "--from", str(bad), "--out", str(tmp_path / "f"), timeout=120),
             "cannot read the results bundle", "runs.csv")


@pytest.mark.engine
@pytest.mark.parametrize("content", [b"", b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe"], ids=["empty", "binary"])
def test_animate_refuses_an_empty_or_binary_dump(dumped, tmp_path, content):
    from pdsim.rundir import dump

    run = tmp_path / "run"
    shutil.copytree(dumped, run)
    (run / "dump" / dump.TEXT_NAME).write_bytes(content)
    _refused(cli("animate", str(run), "--out", str(tmp_path / "a.gif"), timeout=120),
             "cannot read the particle dump", dump.TEXT_NAME)


@pytest.mark.slow
def test_a_fifo_given_as_a_campaign_or_configuration_is_refused_without_waiting(tmp_path):
    os.mkfifo(tmp_path / "c.toml")
    # a reader that opened it would wait for a writer for ever: the timeout fails the test instead
    _refused(cli("campaign", "status", str(tmp_path / "c.toml"), timeout=60), "FIFO", "c.toml")
    _refused(cli("run", "--config", str(tmp_path / "c.toml"), "--frequency", "160", "--accel", "3",
                 "--workdir", str(tmp_path / "w"), timeout=60), "FIFO", "c.toml")
