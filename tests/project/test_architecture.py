"""The package's layers hold: every import between layers points down a floor, none runs up, and no
two layers import each other (docs/architecture.md; the picture is docs/studies/architecture.py's)."""

from __future__ import annotations

import importlib.util

import pytest

from tests.paths import ROOT


def _architecture():
    spec = importlib.util.spec_from_file_location("architecture", ROOT / "docs" / "studies" / "architecture.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_every_import_between_layers_points_down():
    architecture = _architecture()
    found = architecture.arrows()
    assert found, "no imports read"
    assert architecture.problems(found) == []


def test_every_module_belongs_to_a_layer():
    architecture = _architecture()
    layers = {name for name, _ in architecture.FLOORS}
    for path in (ROOT / "pdsim").rglob("*.py"):
        module = ".".join(path.relative_to(ROOT).with_suffix("").parts)
        layer = architecture.layer_of(module)
        assert layer in layers or layer == "facade", f"{module} is in no layer ({layer})"


def test_an_upward_import_would_be_caught():
    architecture = _architecture()
    assert architecture.problems({("model", "engines"): 1})
    assert architecture.problems({("engines", "analysis"): 1})
