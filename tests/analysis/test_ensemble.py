"""Adaptive ensembles (``--seeds auto``): the stop rule on synthetic seeds whose spread is known, and a
real small ensemble through the command line and the Python API."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pdsim.analysis import ensemble
from pdsim.cli.main import main
from pdsim.errors import ConfigError


def _seed(value, err, converged=True, valid=True):
    return {"m_over_mp": value, "m_over_mp_err": err, "eta_over_mass_ratio": 0.5, "eta_over_mass_ratio_err": 0.001,
            "converged": converged, "valid": valid}


def _grow(target, draw):
    runs = []
    decision = ensemble.decide(target, runs)
    while not decision.done:
        runs += [draw() for _ in range(decision.more)]
        decision = ensemble.decide(target, runs)
    return runs, decision


def test_four_seeds_first_then_as_many_as_the_spread_asks():
    target = ensemble.Target(0.01, max_seeds=32)
    first = ensemble.decide(target, [])
    assert not first.done and first.more == 4
    # four seeds 0.04 apart with tiny own errors: the seed spread (se 0.02) decides, and 1/sqrt(n)
    # says four times as many seeds are needed
    runs = [_seed(v, 0.001) for v in (0.10, 0.14, 0.06, 0.10 + 0.0)]
    spread = np.std([r["m_over_mp"] for r in runs], ddof=1) / 2 * ensemble.small_sample_factor(4)
    decision = ensemble.decide(target, runs)
    assert not decision.done and decision.errors["m_over_mp"] == pytest.approx(spread)
    assert decision.more == math.ceil(4 * (spread / 0.01) ** 2) - 4
    # the same seeds with honest own errors larger than the spread: those errors decide
    assert ensemble.decide(target, [_seed(r["m_over_mp"], 0.05) for r in runs]).errors["m_over_mp"] == \
        pytest.approx(math.sqrt(4 * 0.05**2) / 4)


def test_unconverged_and_invalid_seeds_are_not_pooled_but_count_against_the_cap():
    target = ensemble.Target(0.5, max_seeds=6)
    runs = [_seed(0.1, 0.01), _seed(0.1, 0.01, converged=False), _seed(0.1, 0.01, valid=False), _seed(0.11, 0.01)]
    decision = ensemble.decide(target, runs)
    assert decision.pooled_seeds == 2 and not decision.done and decision.more == 2
    decision = ensemble.decide(target, runs + [_seed(0.1, 0.01, converged=False)] * 2)
    assert decision.done and decision.reason == ensemble.CAP_REACHED and decision.pooled_seeds == 2


def test_the_rule_stops_at_the_target_and_its_error_covers_the_truth():
    # seeds whose own errors are 10x too small, as in a bed that keeps its packing: the spread is 0.03
    rng = np.random.default_rng(7)
    target = ensemble.Target(0.01, max_seeds=64)
    misses, sizes = 0, []
    for _ in range(300):
        runs, decision = _grow(target, lambda: _seed(0.2 + 0.03 * rng.standard_normal(), 0.003))
        assert decision.reason == ensemble.TARGET_REACHED and decision.errors["m_over_mp"] <= 0.01
        mean = np.mean([r["m_over_mp"] for r in runs])
        misses += abs(mean - 0.2) > 3 * decision.errors["m_over_mp"]
        sizes.append(len(runs))
    # (0.03 / 0.01)^2 = 9 seeds is what the target needs; the small-sample factor asks a few more
    assert 9 <= np.median(sizes) <= 15
    # an honest 3-error interval misses 0.3 % of the time; a rule that stops on a lucky low spread misses
    # more: 4-5 % measured over 3000 ensembles (pdsim.analysis.ensemble.pool), 6 % without the factor
    assert misses <= 0.08 * 300


def test_a_target_out_of_reach_stops_at_the_cap():
    rng = np.random.default_rng(1)
    runs, decision = _grow(ensemble.Target(1e-6, max_seeds=9), lambda: _seed(0.2 + 0.03 * rng.standard_normal(), 0.01))
    assert decision.reason == ensemble.CAP_REACHED and len(runs) == 9 and decision.errors["m_over_mp"] > 1e-6


def test_bad_targets_are_refused_naming_the_field():
    with pytest.raises(ConfigError, match="target_error"):
        ensemble.Target(0.0)
    with pytest.raises(ConfigError, match="max_seeds"):
        ensemble.Target(0.01, max_seeds=3)


SHORT = ["--engine", "native", "--confinement", "q1d", "--frequency", "160", "--accel", "3", "--periods", "60",
         "--transient", "5", "--samples-per-period", "20"]


@pytest.mark.engine
def test_a_real_ensemble_reaches_its_target_with_at_least_four_seeds(tmp_path, capsys):
    code = main(["-q", "run", *SHORT, "--target-error", "0.03", "--seeds", "auto", "--max-seeds", "10",
                 "--workdir", str(tmp_path / "ens"), "--json"])
    record = json.loads(capsys.readouterr().out)
    pooled = record["pooled"]
    assert code == 0 and pooled["stop_reason"] == "target error reached"
    assert 4 <= pooled["seeds_pooled"] <= pooled["seeds"] <= 10
    assert pooled["m_over_mp"]["error"] <= 0.03
    seeds = sorted(p.name for p in (tmp_path / "ens").iterdir() if p.name.startswith("seed"))
    assert len(seeds) == pooled["seeds"] and all((tmp_path / "ens" / s / "result.json").exists() for s in seeds)
    # every seed ran its fixed length: the target is the ensemble's, not the run's
    assert {r["n_periods"] for r in record["runs"]} == {60}
    # and nothing finished is replaced without being asked
    assert main(["-q", "run", *SHORT, "--target-error", "0.03", "--seeds", "auto",
                 "--workdir", str(tmp_path / "ens")]) == 2


@pytest.mark.engine
def test_the_python_api_runs_the_same_ensemble(tmp_path):
    from pdsim import RunConfig, simulate

    config = RunConfig(engine="native", confinement="q1d", frequency_hz=160, accel_g=3.0, periods=60, transient=5,
                       samples_per_period=20, target_error=0.03)
    result = simulate(config, tmp_path / "api", seeds="auto", max_seeds=10)
    assert result.stop_reason == "target error reached" and result.m_over_mp_err <= 0.03
    assert result.decision.pooled_seeds >= 4 and result.seeds <= 10


def test_bad_ensemble_flags_are_refused_before_anything_runs(tmp_path, capsys):
    assert main(["run", *SHORT, "--seeds", "auto", "--workdir", str(tmp_path / "a")]) == 2
    assert "--seeds" in capsys.readouterr().err and not (tmp_path / "a").exists()
    assert main(["run", *SHORT, "--max-seeds", "8", "--workdir", str(tmp_path / "b")]) == 2
    assert "--max-seeds" in capsys.readouterr().err
    assert main(["run", *SHORT, "--target-error", "0.01", "--seeds", "auto", "--max-seeds", "2",
                 "--workdir", str(tmp_path / "c")]) == 2
    assert "max_seeds" in capsys.readouterr().err


ENSEMBLE_CAMPAIGN = """description = "adaptive ensembles, short native runs"
output = "out"

[base]
engine = "native"
confinement = "q1d"
frequency_hz = 160
periods = 60
transient = 5
samples_per_period = 20
target_error = {target}

[sweep]
accel_g = [2.5]
seeds = {{min = 4, max = 8}}
"""


def _campaign_keys(path):
    from pdsim.campaign import ensembles, spec

    campaign, _ = spec.load(path)
    planned = ensembles.grown(campaign)
    return campaign, planned


@pytest.mark.engine
def test_a_campaign_of_ensembles_adds_seeds_per_point_and_resumes_mid_ensemble(tmp_path, capsys):
    import shutil

    from pdsim.campaign import ensembles
    from pdsim.campaign.runner import survey

    path = tmp_path / "ens.toml"
    path.write_text(ENSEMBLE_CAMPAIGN.format(target=0.02))
    assert main(["-q", "campaign", "run", "--workers", "2", str(path)]) == 0
    said = capsys.readouterr().out
    assert "ensembles:" in said and "state points" in said
    campaign, planned = _campaign_keys(path)
    found = ensembles.decisions(campaign, planned, survey(planned))
    assert len(found) == 1 and all(d.done for d in found.values())
    assert all(4 < d.seeds <= 8 for d in found.values()), "the target should need more than the first four seeds"
    keys = sorted(p.key for p in planned)
    # the report's study reads every seed the ensemble added, not only the first four
    from pdsim.studies.paper import study

    assert sorted(study.load([path]).runs["key"]) == keys
    # the table says how many seeds each point needed and why it stopped
    frame = __import__("pdsim").Campaign.from_file(path).table(pooled=True)
    assert set(frame["ensemble"]) <= {"target error reached", "seed cap reached"}
    assert (frame["seeds"] > 4).all() and len(frame) == 1
    # lose the added seeds and one of the first four, as a kill mid-ensemble would: the same command
    # finds the rest, decides the same and ends with the same runs
    extra = [p for p in planned if p.point.config.seed > 4]
    for p in [*extra, planned[0]]:
        shutil.rmtree(p.record.path)
    assert main(["-q", "campaign", "run", "--workers", "2", str(path)]) == 0
    campaign, again = _campaign_keys(path)
    assert sorted(p.key for p in again) == keys


def test_an_ensemble_campaign_without_a_target_is_refused_naming_the_key(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(ENSEMBLE_CAMPAIGN.format(target=0.02).replace("target_error = 0.02\n", ""))
    assert main(["campaign", "status", str(path)]) == 2
    assert "sweep.seeds" in capsys.readouterr().err
    path.write_text(ENSEMBLE_CAMPAIGN.format(target=0.02).replace("max = 8", "max = 2"))
    assert main(["campaign", "status", str(path)]) == 2
    assert "sweep.seeds.max" in capsys.readouterr().err


def test_one_rule_pools_steady_seeds_and_needs_their_own_errors_only_when_few():
    from pdsim.analysis.ensemble import pooled_runs

    def run(seed, start, converged):
        return {"seed": seed, "valid": True, "equilibration_period": start, "transient_periods": 10,
                "converged": converged}

    rough = [run(1, 0, False), run(2, 3, True), run(3, 10, True)]
    # three steady seeds: the seed spread is too rough to stand in, so the rough one is left out
    assert [r["seed"] for r in pooled_runs(rough)] == [2, 3]
    # a fourth steady seed: all four are pooled (the spread of four sets the error's floor)
    assert [r["seed"] for r in pooled_runs(rough + [run(4, 0, False)])] == [1, 2, 3, 4]
    # a seed whose steady state began after the transient is never pooled, nor an invalid one
    late = run(5, 11, True)
    invalid = {**run(6, 0, True), "valid": False}
    assert [r["seed"] for r in pooled_runs(rough + [run(4, 0, False), late, invalid])] == [1, 2, 3, 4]
    # rows of old tables without equilibration columns fall back on converged
    assert len(pooled_runs([{"valid": True, "converged": True}, {"valid": True, "converged": False}])) == 1


@pytest.mark.engine
def test_an_ensemble_campaign_stopped_in_a_later_round_says_where_the_grown_plan_stands(tmp_path, capsys,
                                                                                       monkeypatch):
    """Interrupted after it has asked for more seeds, the command counts the plan those seeds make,
    not the plan it started with."""
    from pdsim.campaign import runner

    path = tmp_path / "ens.toml"
    path.write_text(ENSEMBLE_CAMPAIGN.format(target=0.02))
    real, rounds = runner.run, []

    def first_round_only(*args, **kwargs):
        rounds.append(len(args[1]))
        if len(rounds) > 1:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(runner, "run", first_round_only)
    assert main(["-q", "campaign", "run", "--workers", "2", str(path)]) == 130
    _, planned = _campaign_keys(path)
    assert rounds[0] == 4 and rounds[1] == len(planned) > 4
    said = capsys.readouterr().err
    assert f"{len(planned)} runs: 4 complete" in said, said


def test_a_grown_plan_is_its_final_rounds_point_for_point(tmp_path, monkeypatch):
    """Seeds added to the first state point move the later points' indices: the grown plan reuses an
    earlier round's planning of a run but gives it this round's point."""
    from types import SimpleNamespace

    from pdsim.campaign import ensembles, spec
    from pdsim.campaign.record import COMPLETE

    path = tmp_path / "ens.toml"
    path.write_text(ENSEMBLE_CAMPAIGN.format(target=0.02).replace("accel_g = [2.5]", "accel_g = [2.5, 3.5]"))
    campaign, _ = spec.load(path)
    monkeypatch.setattr(ensembles, "survey",
                        lambda planned: {p.key: SimpleNamespace(status=COMPLETE, result=None) for p in planned})
    labels = list(dict.fromkeys(spec.state_label(p.params) for p in spec.expand(campaign, {})))
    wants = dict(zip(labels, (8, 6)))  # seeds each point ends with, added two a round: the second point's
    # added seeds move when the first point asks for more in the third round

    def decide(campaign, planned, inspections):
        out = {}
        for label, want in wants.items():
            count = sum(spec.state_label(p.point.params) == label for p in planned)
            more = 2 if count < want else 0
            out[label] = ensemble.Decision(done=not more, reason=ensemble.MORE if more else ensemble.TARGET_REACHED,
                                           seeds=count, pooled_seeds=count, more=more)
        return out

    monkeypatch.setattr(ensembles, "decisions", decide)
    planned = ensembles.grown(campaign)
    final = spec.expand(campaign, wants)
    assert len(planned) == 14
    assert [p.point for p in planned] == final
    assert [p.key for p in planned] == [p.key for p in ensembles.plan(campaign, final)]
