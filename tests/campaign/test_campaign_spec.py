"""Campaign files: what is refused (naming file, key and reason) and what the shipped ones expand to."""

from __future__ import annotations

from pathlib import Path

import pytest

from pdsim.campaign import spec
from pdsim.campaign.errors import CampaignError
from pdsim.model.confinements import CONFINEMENTS
from pdsim.model import timestep
from tests.paths import ROOT

CAMPAIGNS = ROOT / "campaigns"

GOOD = """
[base]
confinement = "q1d"
frequency_hz = 160
periods = 4
transient = 1
blocks = 2
[sweep]
accel_g = {start = 2, stop = 8, count = 3, spacing = "log"}
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "c.toml"
    path.write_text(text)
    return path


def test_good_file_expands_to_the_product_of_the_axes(tmp_path):
    path = write(tmp_path, GOOD + 'seed = [1, 2]\n')
    campaign, points = spec.load(path)
    assert campaign.swept == ("accel_g", "seed")
    assert [p.params for p in points[:2]] == [{"accel_g": 2.0, "seed": 1}, {"accel_g": 2.0, "seed": 2}]
    assert [p.config.accel_g for p in points[::2]] == [2.0, 4.0, 8.0]
    assert campaign.output_dir == tmp_path / "c.out"


def test_linear_range_and_nested_axis(tmp_path):
    text = GOOD.replace('spacing = "log"', 'spacing = "linear"') + "[sweep.material]\nfriction = [0.1, 0.3]\n"
    _, points = spec.load(write(tmp_path, text))
    assert sorted({p.config.accel_g for p in points}) == [2.0, 5.0, 8.0]
    assert sorted({p.config.material.friction for p in points}) == [0.1, 0.3]


@pytest.mark.parametrize(
    "text, key, reason",
    [
        (GOOD + "[extra]\nx = 1\n", "extra", "unknown key"),
        (GOOD.replace("periods = 4", "periods = 4\nperiod = 3"), "base.period", "unknown parameter"),
        (GOOD.replace("periods = 4", 'periods = "four"'), "base.periods", "must be"),
        (GOOD.replace("accel_g =", "accel ="), "sweep.accel", "did you mean 'accel_g'"),
        (GOOD.replace("frequency_hz = 160", "frequency_hz = -160"), "base.frequency_hz", "> 0"),
        (GOOD.replace("periods = 4", "periods = 4.5"), "base.periods", "whole number"),
        (GOOD.replace('confinement = "q1d"', 'confinement = "4d"'), "base.confinement", "unknown"),
        (GOOD.replace("count = 3", "count = 0"), "sweep.accel_g.count", ">= 1"),
        (GOOD.replace("start = 2", "start = -2"), "sweep.accel_g", "log spacing needs"),
        (GOOD.replace('spacing = "log"', 'spacing = "cubic"'), "sweep.accel_g.spacing", "must be one of"),
        (GOOD.replace("count = 3,", "count = 3, step = 1,"), "sweep.accel_g.step", "unknown range key"),
        (GOOD + 'confinement = ["q1d"]\n', "sweep.confinement", "also set in [base]"),
        (GOOD + "seed = []\n", "sweep.seed", "empty list"),
        (GOOD + "seed = [1, 1.0]\n", "sweep", "same run after normalisation"),
        (GOOD.replace('confinement = "q1d"\n', ""), "base.confinement", "required"),
        (GOOD.replace("blocks = 2", "blocks = 9"), "base.blocks", "at least as many periods"),
        ("[base\n", "(file)", "not valid TOML"),
    ],
)
def test_refused(tmp_path, text, key, reason):
    path = write(tmp_path, text)
    with pytest.raises(CampaignError) as caught:
        spec.load(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: {key}: "), message
    assert reason in message


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(CampaignError, match="cannot read"):
        spec.load(tmp_path / "nope.toml")


def shipped(name: str):
    return spec.load(CAMPAIGNS / name)


def test_fig2_is_the_160hz_study_over_all_confinements():
    campaign, points = shipped("fig2_160hz.toml")
    assert {p.config.frequency_hz for p in points} == {160.0}
    assert {p.config.confinement for p in points} == set(CONFINEMENTS)
    accels = sorted({p.config.accel_g for p in points})
    assert accels[0] > 1.0 and accels[-1] >= 12.0
    assert {p.config.dt for p in points} == {"paper"}


def test_fig4_is_the_8hz_study():
    campaign, points = shipped("fig4_8hz.toml")
    assert {p.config.frequency_hz for p in points} == {8.0}
    assert {"q1d", "q2d", "3d"} <= {p.config.confinement for p in points}
    accels = sorted({p.config.accel_g for p in points})
    assert accels[0] > 1.0 and accels[-1] >= 10.5
    # the jumps near 4, 6 and 10 need points closer than their width
    assert max(b - a for a, b in zip(accels, accels[1:])) <= 0.3


def test_crossval_runs_both_engines_on_the_same_points():
    _, points = shipped("crossval.toml")
    by_engine = {}
    for p in points:
        rest = {k: v for k, v in p.config.to_dict().items() if k != "engine"}
        by_engine.setdefault(p.config.engine, []).append(rest)
    assert set(by_engine) == {"liggghts", "native"}
    assert sorted(map(repr, by_engine["liggghts"])) == sorted(map(repr, by_engine["native"]))


def test_demo_is_small():
    _, points = shipped("demo.toml")
    steps = sum(timestep.time_grid(p.config).total_steps for p in points)
    assert 2 <= len(points) <= 16 and steps < 1.5e7


@pytest.mark.parametrize("name", sorted(p.name for p in CAMPAIGNS.glob("*.toml")))
def test_every_shipped_campaign_validates(name):
    campaign, points = shipped(name)
    assert points, name


def test_the_design_example_is_one_glass_damper_at_five_fill_levels():
    _, points = shipped("design_glass.toml")
    assert {p.config.n_particles for p in points} == {50, 100, 200, 400, 800}
    assert {p.config.material.density_kg_m3 for p in points} == {2500.0}
    assert {p.config.primary.mass_kg for p in points} == {1.0}
    _, sweep = shipped("design_glass_frequency.toml")
    # the same damper: everything but the frequency (and the seed) as in design_glass.toml at 400 spheres, 4 g
    same = {p.config.replace(frequency_hz=100.0, seed=1) for p in sweep}
    assert len(same) == 1
    reference = next(p.config for p in points if p.config.n_particles == 400 and p.config.accel_g == 4
                     and p.config.seed == 1)
    assert same.pop() == reference.replace(periods=100)
