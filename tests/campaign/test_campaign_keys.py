"""Run keys: the hash of the type-normalised state point, pinned; what the engine consumes, not our
source bytes, decides it; and a record that no longer hashes to its name is refused."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pdsim import engines, model

from pdsim.campaign import spec
from pdsim.campaign.errors import RecordMismatch
from pdsim.campaign.keys import normalise, run_key, state_point
from pdsim.campaign.record import DAMAGED, PENDING, RunRecord, inspect, read_state, write_state
from pdsim.campaign.runner import plan
from pdsim.model.config import RunConfig
from tests.paths import ROOT

PINNED_STATE = {"config": {"frequency_hz": 160, "dt": "paper", "box_m": None, "limit_force": False,
                           "n": [1, 2.5]}, "engine": "liggghts"}
PINNED_KEY = "e64f41a73bbe72d4"
"""Changing this means every existing run directory gets a new name, i.e. every campaign is redone."""

PACKAGE = ROOT / "pdsim"
TEMPLATES = ROOT / "templates"


class FakeEngine:
    """Stands in for an engine where only the key's arithmetic is tested."""

    def __init__(self, name="liggghts", version="v", digest=None):
        self.name, self._version, self._digest = name, version, digest

    def version(self):
        return self._version

    def inputs_digest(self, setup):
        return self._digest or f"{setup.time.total_steps}-{setup.drive.amplitude_m!r}-{setup.spheres.count}"


T = FakeEngine()


def test_the_key_of_a_known_state_point_is_pinned():
    assert run_key(PINNED_STATE) == PINNED_KEY


def test_ints_and_floats_of_equal_value_are_the_same_run():
    assert run_key({"f": 160, "x": [1, -0.0]}) == run_key({"x": [1.0, 0.0], "f": 160.0})
    a = RunConfig(confinement="q1d", frequency_hz=160, accel_g=3, periods=4, blocks=2)
    b = RunConfig(confinement="q1d", frequency_hz=160.0, accel_g=3.0, periods=4.0, blocks=2)
    assert run_key(state_point(a, T)) == run_key(state_point(b, T))


def test_booleans_strings_and_none_are_not_numbers():
    assert normalise({"a": True, "b": None, "c": "1"}) == {"a": True, "b": None, "c": "1"}
    assert run_key({"a": True}) != run_key({"a": 1})
    assert run_key({"a": "1"}) != run_key({"a": 1})


def test_anything_that_changes_the_run_changes_the_key():
    config = RunConfig(confinement="q1d", frequency_hz=160, accel_g=3)
    base = run_key(state_point(config, T))
    assert run_key(state_point(config.replace(accel_g=3.0001), T)) != base
    assert run_key(state_point(config.replace(seed=2), T)) != base
    assert run_key(state_point(config, FakeEngine(digest="other inputs"))) != base
    assert run_key(state_point(config, FakeEngine(version="another engine version"))) != base
    assert run_key(state_point(config, FakeEngine(name="native"))) != base


@pytest.mark.parametrize("name", ["liggghts", "native"])
def test_the_inputs_digest_follows_the_physics(name):
    engine = engines.get(name)
    config = RunConfig(confinement="q1d", frequency_hz=160, accel_g=3, periods=4)
    digest = engine.inputs_digest(model.setup(config))
    assert engine.inputs_digest(model.setup(RunConfig(**config.to_dict()))) == digest
    for changed in (config.replace(accel_g=3.1), config.replace(seed=2), config.replace(damping_factor=1.0),
                    config.replace(material={"friction": 0.2}), config.replace(limit_force=True)):
        assert engine.inputs_digest(model.setup(changed)) != digest


def test_the_liggghts_digest_ignores_comments_and_blank_lines():
    from pdsim.engines.liggghts import engine as liggghts

    deck = {"in.pdsim": "# pdsim 0.1.0\nunits si\n\nrun 10  # the drive\n"}
    same = {"in.pdsim": "# pdsim 9.9.9, reworded\nunits   si\nrun 10\n"}
    assert liggghts.inputs_digest(deck) == liggghts.inputs_digest(same)
    assert liggghts.inputs_digest(deck) != liggghts.inputs_digest({"in.pdsim": "units si\nrun 11\n"})


def test_the_code_digest_ignores_comments_and_docstrings(tmp_path):
    code = 'X = 1\n"""X\'s doc."""\n\n\ndef f(a):\n    """Doc."""\n    return a + X  # add\n'
    reworded = '# a new comment\nX = 1\n"""X, reworded."""\n\n\ndef f(a):\n    return a + X\n'
    changed = 'X = 1\n\n\ndef f(a):\n    return a - X\n'
    digests = []
    for name, text in (("a", code), ("b", reworded), ("c", changed)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "m.py").write_text(text)
        digests.append(engines.code_digest([tmp_path / name / "m.py"]))
    assert digests[0] == digests[1] != digests[2]


KEYS_OF = """
import json, sys
from pdsim.campaign.keys import run_key, state_point
from pdsim.model.config import RunConfig
out = {}
for engine in ("liggghts", "native"):
    for accel in (2.0, 3.0):
        c = RunConfig(confinement="q1d", frequency_hz=160, accel_g=accel, periods=4, engine=engine)
        out[f"{engine}-{accel}"] = run_key(state_point(c))
print(json.dumps(out))
"""


def _keys_of_a_copy(tmp_path: Path, name: str, edit=None) -> dict:
    """Run keys computed by a copy of pdsim (optionally edited), in a fresh interpreter."""
    root = tmp_path / name
    shutil.copytree(PACKAGE, root / "pdsim", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(TEMPLATES, root / "pdsim" / "templates", ignore=shutil.ignore_patterns("__pycache__"))
    if edit:
        edit(root / "pdsim")
    out = subprocess.run([sys.executable, "-c", KEYS_OF], capture_output=True, text=True, timeout=120,
                         cwd=root, env={"PATH": "/usr/bin:/bin", "PYTHONPATH": str(root),
                                        "NUMBA_CACHE_DIR": str(tmp_path / "numba-cache")})
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def _comment_everywhere(package: Path) -> None:
    for module in ("model/config.py", "model/contact.py", "model/primary.py", "model/geometry.py",
                   "model/placement.py", "model/build.py", "engines/liggghts/deck.py", "engines/native/kernels.py",
                   "engines/native/engine.py", "engines/native/params.py"):
        path = package / module
        text = path.read_text().replace('"""', '"""Reworded. ', 1)
        path.write_text("# a comment added by a test\n" + text + "\n# and one at the end\n")
    template = package / "templates" / "damper.in.j2"
    template.write_text(template.read_text().replace("atom_style", "# a deck comment\natom_style", 1))


def _change_a_default(package: Path) -> None:
    path = package / "model" / "config.py"
    path.write_text(path.read_text().replace('settle_drag_s: float = Field(0.02,', 'settle_drag_s: float = Field(0.021,'))


def _change_the_kernel(package: Path) -> None:
    path = package / "engines" / "native" / "kernels.py"
    text = path.read_text()
    assert "fn = 0.0" in text
    path.write_text(text.replace("fn = 0.0", "fn = 0.0 * 1.0", 1))


@pytest.mark.slow
def test_comments_keep_keys_and_physics_changes_rekey(tmp_path):
    """A comment or docstring in any model module or the template keeps every key; a changed default
    re-keys every run; a changed kernel re-keys the native runs only."""
    pristine = _keys_of_a_copy(tmp_path, "pristine")
    assert len(set(pristine.values())) == 4
    assert _keys_of_a_copy(tmp_path, "commented", _comment_everywhere) == pristine
    defaults = _keys_of_a_copy(tmp_path, "default", _change_a_default)
    assert all(defaults[k] != pristine[k] for k in pristine)
    kernel = _keys_of_a_copy(tmp_path, "kernel", _change_the_kernel)
    assert all((kernel[k] != pristine[k]) == k.startswith("native") for k in pristine)


@pytest.mark.engine
def test_campaign_files_spelling_numbers_differently_give_the_same_keys(tmp_path):
    text = '[base]\nconfinement = "q1d"\nfrequency_hz = {f}\nperiods = 4\nblocks = 2\n[sweep]\naccel_g = [{a}]\n'
    (tmp_path / "a.toml").write_text(text.format(f="160", a="2, 3"))
    (tmp_path / "b.toml").write_text(text.format(f="160.0", a="2.0, 3.0e0"))
    keys = [[p.key for p in plan(*spec.load(tmp_path / name))] for name in ("a.toml", "b.toml")]
    assert keys[0] == keys[1] and len(set(keys[0])) == 2


def test_a_state_point_that_no_longer_hashes_to_its_directory_is_refused(tmp_path):
    state = state_point(RunConfig(confinement="q1d", frequency_hz=160, accel_g=3), T)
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
