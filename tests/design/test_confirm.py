"""``pdsim design optimize``'s ranking with errors and its confirmation of the best designs by direct runs:
the ranking on a hand-made table, a tiny study confirmed end to end and resumed after its confirmation
was interrupted, the direct runs of a response objective, and bad ``confirm`` keys refused."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest

from pdsim.cli.main import main
from tests.design.test_optimize import design, response_design
from tests.paths import ROOT

OBJ = "eta_per_mass_ratio"


def hand_made() -> pd.DataFrame:
    """Four designs and one left out: design 2 best (1.00 ± 0.05); design 4 (0.90 ± 0.05) within two combined
    errors of it (0.14); design 1 (0.70 ± 0.01) below it; design 3 left out."""
    return pd.DataFrame({"design": [1, 2, 3, 4], "particles": [10, 20, 30, 40],
                         OBJ: [0.70, 1.00, math.nan, 0.90], f"{OBJ}_err": [0.01, 0.05, math.nan, 0.05],
                         "mp_kg": [0.01, 0.02, 0.03, 0.04], "note": ["", "", "no finished valid run", ""]})


def test_the_ranking_marks_each_design_tied_with_or_below_the_best_and_lists_a_left_out_one_last():
    from pdsim.design import ranking

    ranked = ranking.rank(hand_made(), OBJ)
    assert list(ranked["design"]) == [2, 4, 1, 3]
    assert list(ranked["rank"].iloc[:3]) == [1, 2, 3] and pd.isna(ranked["rank"].iloc[3])
    assert list(ranked["distinguishable_from_best"].iloc[:3]) == [False, False, True]
    assert list(ranked["group"]) == [ranking.TIED, ranking.TIED, ranking.BELOW, ranking.LEFT_OUT]
    assert ranked["note"].iloc[3] == "no finished valid run"
    assert ranking.distinguishable(1.0, 0.05, 0.85, 0.05) and not ranking.distinguishable(1.0, 0.05, 0.86, 0.05)
    lines = ranking.summary(ranked, OBJ, {"particles": [10, 40]}, shown=2)
    assert len(lines) == 4 and "1.00" not in lines[1] and "1 ± 0.05" in lines[1] and "best" in lines[1]
    assert "not distinguishable" in lines[2] and "design 4" in lines[3] and "1 of the 2 others; 1 left out" in lines[3]
    assert "not distinguishable from the second (design 4)" in ranking.verdict(ranked, OBJ)


def test_a_confirmation_agrees_within_three_combined_errors_and_the_verdict_says_so():
    from pdsim.design import ranking

    ranked = ranking.rank(hand_made(), OBJ)
    confirmed = pd.DataFrame({"design": [2, 4], f"{OBJ}_confirmed": [0.85, 0.60], f"{OBJ}_confirmed_err": [0.02, 0.02],
                              "confirm_note": ["", ""]})
    out = ranking.with_confirmed(ranked, confirmed, OBJ)
    # 1.00 ± 0.05 against 0.85 ± 0.02: 0.15 within 3 x 0.054; 0.90 ± 0.05 against 0.60 ± 0.02: not
    assert list(out["confirmed_agrees"].iloc[:2]) == [True, False] and out["confirmed_agrees"].iloc[2:].isna().all()
    assert list(out.columns[-3:]) == ["confirmed_agrees", "confirm_note", "note"]
    words = ranking.verdict(out, OBJ)
    assert "design 2) is confirmed" in words and "distinguishable in the confirmation runs" in words
    assert "not distinguishable in the confirmation" not in words  # 0.85 ± 0.02 against 0.60 ± 0.02


def confirm_runs(out: Path) -> dict[str, int]:
    """The confirmation's runs: key -> seed."""
    return {p.parent.name: json.loads(p.read_text())["seed"] for p in out.glob("confirm/confirm.out/runs/*/config.json")}


def trial_runs(out: Path) -> set[str]:
    return {p.name for p in out.glob("trials/designs.out/runs/*") if p.is_dir()}


@pytest.mark.engine
def test_a_study_without_confirmation_is_confirmed_later_with_fresh_seeds_reusing_its_runs(tmp_path, capsys):
    """A study run with confirm = 0 (as an output from before confirmation has no ranking.csv) then
    confirmed with confirm = 2: its study resumes (the fingerprint does not hold `confirm`), none of its
    designs runs again, and the two best are run with seeds 5-8, which the study did not use."""
    path = design(tmp_path, trials=3)
    path.write_text(path.read_text().replace("seeds = 4\n", "seeds = 4\nconfirm = 0\n"))
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 0
    out = tmp_path / "tiny.opt"
    assert "confirmed" not in capsys.readouterr().err and not (out / "confirm").exists()
    study = trial_runs(out)
    (out / "ranking.csv").unlink()
    path.write_text(path.read_text().replace("confirm = 0\n", "confirm = 2\n"))
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 0
    assert trial_runs(out) == study
    ranked = pd.read_csv(out / "ranking.csv")
    assert list(ranked["rank"]) == [1, 2, 3] and ranked[OBJ].is_monotonic_decreasing
    assert ranked[f"{OBJ}_confirmed"].iloc[:2].gt(0).all() and ranked[f"{OBJ}_confirmed"].iloc[2:].isna().all()
    assert ranked[f"{OBJ}_confirmed_err"].iloc[:2].gt(0).all() and ranked["confirmed_agrees"].iloc[:2].notna().all()
    seeds = confirm_runs(out)
    assert len(seeds) == 8 and set(seeds.values()) == {5, 6, 7, 8}
    err = capsys.readouterr().err
    assert "vs the best" in err and "by its direct runs" in err and "from the second" in err
    # the confirmation's campaign holds the design at the operating point
    designs = sorted(int(p.stem.split("_")[1]) for p in (out / "confirm").glob("design_*.toml"))
    assert designs == sorted(ranked["design"].iloc[:2])


@pytest.mark.engine
def test_an_interrupted_confirmation_resumes_reusing_its_finished_runs(tmp_path, monkeypatch):
    from pdsim.design import confirm

    path = design(tmp_path, trials=2)
    path.write_text(path.read_text().replace("seeds = 4\n", "seeds = 4\nconfirm = 2\n"))
    real, calls = confirm.one, []

    def interrupted(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:  # killed as the second design's confirmation begins
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(confirm, "one", interrupted)
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 130
    out = tmp_path / "tiny.opt"
    first = {key: (out / "confirm" / "confirm.out" / "runs" / key).stat().st_mtime_ns for key in confirm_runs(out)}
    assert len(first) == 4
    ranked = pd.read_csv(out / "ranking.csv")  # the study's ranking, written before the confirmation
    assert f"{OBJ}_confirmed" not in ranked.columns
    monkeypatch.setattr(confirm, "one", real)
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 0
    after = confirm_runs(out)
    assert len(after) == 8 and set(after.values()) == {5, 6, 7, 8}
    assert all((out / "confirm" / "confirm.out" / "runs" / key).stat().st_mtime_ns == t for key, t in first.items())
    assert pd.read_csv(out / "ranking.csv")[f"{OBJ}_confirmed"].notna().sum() == 2


@pytest.mark.parametrize("text, key", [
    ("confirm = -1", "confirm"), ("confirm = 4", "confirm"), ("confirm = 1.5", "confirm"),
    ('confirm = "2"', "confirm"), ("confirm = true", "confirm"),
    ("confirm_seeds = 1", "confirm_seeds"), ("confirm_seeds = 2.5", "confirm_seeds"),
    ("confirm_seeds = 1001", "confirm_seeds"),
])
def test_a_bad_confirmation_is_refused_before_a_run_naming_its_key(tmp_path, capsys, text, key):
    path = design(tmp_path, trials=3)
    path.write_text(path.read_text().replace("seeds = 4\n", f"seeds = 4\n{text}\n"))
    assert main(["design", "optimize", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{key}:" in err or f"{key} " in err
    assert "Traceback" not in err and not (tmp_path / "tiny.opt").exists()


def test_the_confirmation_keys_default_and_leave_the_studys_fingerprint_as_it_was(tmp_path):
    from pdsim.design import spec, storage

    # the shipped design files' fingerprints as their studies recorded them before confirmation was added
    # (glass_fill_radius's as its study recorded it once its beds settled by themselves, settle_s = "auto")
    for name, recorded in (("glass_fill_radius", "1d59eb83e3780273"), ("glass_fill_peak", "8a28f3486deebda4"),
                           ("negative_mass_search", "ce53f11058d0c0aa")):
        plan = spec.read(ROOT / "campaigns" / "designs" / f"{name}.toml")
        assert storage.fingerprint(plan) == recorded
    plan = spec.read(design(tmp_path, trials=2))
    assert (plan.confirm, plan.confirm_seeds) == (2, 4)  # at most the budget; the study's seeds
    path = design(tmp_path, trials=5)
    path.write_text(path.read_text().replace("seeds = 4\n", "seeds = 1\nconfirm = 1\n"))
    plan = spec.read(path)
    assert (plan.confirm, plan.confirm_seeds) == (1, 2)  # at least two seeds, for an error from their spread


@pytest.mark.parametrize("force", [False, True])
def test_a_response_objectives_confirmation_runs_the_damper_directly_around_its_predicted_peak(tmp_path, force):
    from pdsim.campaign import spec as campaigns
    from pdsim.design import confirm, spec

    path = response_design(tmp_path)
    if force:
        path.write_text(path.read_text().replace("base_amplitude_m = 2.7e-6", "force_N = 0.14"))
    plan = spec.read(path)
    assert confirm.frequencies(plan, 160.0, 0.3) == [158.4, 160.0, 161.6]  # 1 % of the peak, more than its error
    assert confirm.frequencies(plan, 160.0, 3.0) == [157.0, 160.0, 163.0]
    assert confirm.frequencies(plan, 153.0, 3.0) == [152.0, 153.0, 156.0]  # within the band
    written = confirm.campaign_file(plan, 2, {"particles": 7}, [158.4, 160.0, 161.6])
    assert written == tmp_path / "tiny.opt" / "confirm" / "design_0002.toml"
    _, points = campaigns.load(written)
    configs = [p.config for p in points]
    assert sorted((c.frequency_hz, c.seed) for c in configs) == [(f, s) for f in (158.4, 160.0, 161.6)
                                                                   for s in (5, 6, 7, 8)]
    assert all(c.particles == 7 and c.accel_g is None for c in configs)
    if force:
        assert all(c.primary.excitation == "force" and c.primary.force_amplitude_N == 0.14 and c.amplitude_m is None
                   for c in configs)
    else:
        assert all(c.amplitude_m == 2.7e-6 and c.primary.excitation == "base" for c in configs)


@pytest.mark.engine
def test_a_response_objectives_best_design_is_confirmed_by_its_measured_peak(tmp_path, capsys):
    path = response_design(tmp_path, trials=1)
    path.write_text(path.read_text().replace("seeds = 4\n", "seeds = 4\nconfirm = 1\n"))
    assert main(["-q", "design", "optimize", str(path), "--workers", "1"]) == 0
    out = tmp_path / "tiny.opt"
    ranked = pd.read_csv(out / "ranking.csv")
    row = ranked.iloc[0]
    name = "peak_reduction_per_mass_ratio"
    assert row["confirmed_peak_hz"] == pytest.approx(row["peak_hz"], abs=0.02 * row["peak_hz"])
    assert 0 < row["confirmed_peak_z_m"] < row["alone_peak_z_m"] and row["confirmed_peak_z_err_m"] > 0
    # the confirmed objective is 1 - Z/Z_alone per m_p/M, its error Z's
    ratio = row["mp_kg"] / 0.05
    assert row[f"{name}_confirmed"] == pytest.approx((1 - row["confirmed_peak_z_m"] / row["alone_peak_z_m"]) / ratio)
    assert row[f"{name}_confirmed_err"] == pytest.approx(row["confirmed_peak_z_err_m"] / row["alone_peak_z_m"] / ratio)
    seeds = confirm_runs(out)
    assert len(seeds) == 12 and set(seeds.values()) == {5, 6, 7, 8}
    assert "only design" in capsys.readouterr().err
