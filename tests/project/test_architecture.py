"""The package's layers hold: every import between layers points down a floor, none runs up, no two
layers import each other, and no modules import each other in a circle, not even through an import
inside a function (docs/architecture.md; the picture is docs/studies/architecture.py's)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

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


def test_no_modules_import_each_other_in_a_circle():
    architecture = _architecture()
    graph = architecture.module_graph()
    assert graph["pdsim.model.config"], "no imports read"
    assert architecture.circles(graph) == []


def _package(root: Path, modules: dict[str, str]) -> Path:
    """A made-up package ``pdsim`` under ``root``: dotted module name -> its source."""
    for name, source in modules.items():
        path = root.joinpath(*name.split(".")).with_suffix(".py")
        path.parent.mkdir(parents=True, exist_ok=True)
        for folder in path.relative_to(root).parents:
            if folder != Path("."):
                (root / folder / "__init__.py").touch()
        path.write_text(source)
    return root / "pdsim"


def test_a_circle_inside_one_layer_would_be_caught_even_through_a_lazy_import(tmp_path):
    architecture = _architecture()
    package = _package(tmp_path, {
        "pdsim.model.config": "from pdsim.model import placement\n",
        # the import that closes the circle stands inside a function, as a lazy one would
        "pdsim.model.placement": "def place(config):\n    from pdsim.model.config import RunConfig\n",
        "pdsim.model.drive": "from pdsim.model import placement\n",
    })
    graph = architecture.module_graph(package)
    assert graph["pdsim.model.placement"] == {"pdsim.model.config"}
    assert architecture.circles(graph) == [["pdsim.model.config", "pdsim.model.placement"]]


def test_a_longer_circle_is_one_group_and_a_chain_is_none(tmp_path):
    architecture = _architecture()
    chain = _package(tmp_path / "chain", {
        "pdsim.studies.paper.verdicts": "from pdsim.studies.paper import labels\n",
        "pdsim.studies.paper.figures": "import pdsim.studies.paper.verdicts\n",
        "pdsim.studies.paper.labels": "LABELS = {}\n",
    })
    assert architecture.circles(architecture.module_graph(chain)) == []
    loop = _package(tmp_path / "loop", {
        "pdsim.studies.paper.verdicts": "from pdsim.studies.paper.figures import LABELS\n",
        "pdsim.studies.paper.figures": "def draw():\n    from pdsim.studies.paper import negative_mass\n",
        "pdsim.studies.paper.negative_mass": "from pdsim.studies.paper.verdicts import Verdict\n",
    })
    assert architecture.circles(architecture.module_graph(loop)) == [
        ["pdsim.studies.paper.figures", "pdsim.studies.paper.negative_mass", "pdsim.studies.paper.verdicts"]]
