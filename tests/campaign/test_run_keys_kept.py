"""Every run of every shipped campaign keeps its key: the keys were computed once (before the package
was reorganised into layers) and are pinned in tests/data/run_keys.json. A change that re-keys runs on
purpose (a new default, a changed contact law) rewrites that file and says so in its commit."""

from __future__ import annotations

import json

import pytest

from pdsim.campaign import spec
from pdsim.campaign.runner import plan
from tests.paths import ROOT

PINNED = json.loads((ROOT / "tests" / "data" / "run_keys.json").read_text())


@pytest.mark.liggghts
@pytest.mark.parametrize("name", sorted(PINNED))
def test_every_shipped_campaign_keeps_its_run_keys(name):
    campaign, points = spec.load(ROOT / "campaigns" / name)
    assert len(points) == len(PINNED[name])
    assert [p.key for p in plan(campaign, points)] == PINNED[name]


def test_every_shipped_campaign_is_pinned():
    # the campaigns, and those of the worked examples in their own folders (designs/ holds design files)
    shipped = [p.name for p in (ROOT / "campaigns").glob("*.toml")]
    shipped += [f"cantilever/{p.name}" for p in (ROOT / "campaigns" / "cantilever").glob("*.toml")]
    assert sorted(shipped) == sorted(PINNED)
