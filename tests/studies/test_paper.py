"""The paper's figures and report: the tests behind the verdicts on synthetic data with known answers,
and every figure and the report page from a small committed campaign table (tests/data/paper)."""

import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pdsim.cli.main import main
from pdsim.errors import ReadError
from pdsim.studies.paper import claims, gallery, report, study, verdict, verdicts, wording
from tests import paths
from tests.paths import ROOT

DATA = paths.DATA / "paper"
TABLES = [DATA / "tiny_160.csv", DATA / "tiny_8.csv"]
ALL = [*TABLES, DATA / "tiny_fr.csv"]
"""A frequency response of three points besides the strict 1D and the 8 Hz runs."""


def test_a_power_law_comes_back_exactly():
    a = np.geomspace(2.0, 6.0, 7)
    fit = claims.power_law(a, 0.7 * a**-2.0, 0.01 * a**-2.0, 2.0, 6.0)
    assert fit.exponent == pytest.approx(-2.0, abs=1e-12)
    assert fit.prefactor == pytest.approx(0.7, rel=1e-12)
    assert fit.points == 7 and fit.chi2_per_dof == pytest.approx(0.0, abs=1e-20)


def test_the_power_law_uses_the_range_and_positive_values_only():
    a = np.array([1.0, 2.0, 3.0, 4.0, 8.0, 9.0])
    y = np.array([5.0, 1 / 2, 1 / 3, 1 / 4, -0.1, 1 / 9 + 10])
    fit = claims.power_law(a, y, np.full(6, 0.01), 2.0, 8.0)
    assert fit.exponent == pytest.approx(-1.0, abs=1e-12) and (fit.lo, fit.hi, fit.points) == (2.0, 4.0, 3)
    assert claims.power_law(a, y, np.full(6, 0.01), 8.0, 9.0) is None


def test_the_exponent_error_is_scaled_up_when_points_scatter_more_than_their_errors():
    rng = np.random.default_rng(1)
    a = np.geomspace(2.0, 6.0, 12)
    y = a**-2.0 * np.exp(rng.normal(0, 0.05, a.size))
    tiny = claims.power_law(a, y, 0.005 * y, 2.0, 6.0)
    tinier = claims.power_law(a, y, 0.0005 * y, 2.0, 6.0)
    unscaled = claims.power_law(a, y, 0.05 * y, 2.0, 6.0).exponent_err / 10  # this draw's chi2/dof is < 1
    # errors 10x too small come back scaled to the scatter of the points, whatever their size
    assert tiny.exponent_err == pytest.approx(tinier.exponent_err, rel=1e-9)
    assert tiny.exponent_err == pytest.approx(unscaled * math.sqrt(tiny.chi2_per_dof), rel=1e-9)
    assert tiny.exponent_err > 5 * unscaled


def test_a_known_crossing_comes_back_with_its_error():
    a = np.arange(1.0, 13.0)
    exact = claims.crossing(a, 0.6 - 0.1 * a, np.full(a.size, 0.01))
    assert exact.state == "crossing" and exact.at == pytest.approx(6.0, abs=1e-12)
    rng = np.random.default_rng(7)
    found = [claims.crossing(a, 0.6 - 0.1 * a + rng.normal(0, 0.01, a.size), np.full(a.size, 0.01)) for _ in range(400)]
    ats = np.array([c.at for c in found])
    assert np.mean(ats) == pytest.approx(6.0, abs=0.02)
    # the reported error is the scatter of the crossings found in independent draws
    assert np.median([c.err for c in found]) == pytest.approx(np.std(ats), rel=0.25)


def test_a_noise_dip_is_not_taken_for_the_crossing():
    a = np.arange(1.0, 11.0)
    y = np.array([0.5, 0.4, -0.01, 0.3, 0.25, 0.15, 0.05, -0.05, -0.15, -0.25])
    cross = claims.crossing(a, y, np.full(a.size, 0.01))
    assert 7.0 < cross.at < 8.0


def test_no_crossing_is_said_so():
    a = np.arange(1.0, 6.0)
    assert claims.crossing(a, 1 / a, np.full(5, 0.01)).state == "above"
    assert claims.crossing(a, -1 / a, np.full(5, 0.01)).state == "below"
    assert claims.crossing(a, 0.4 / a, np.full(5, 0.01), level=0.5).state == "below"


def test_jumps_are_found_where_the_values_rise_sharply():
    a = np.arange(1.0, 12.0, 0.5)
    y = 1 / a + 0.3 * (a > 4.6) + 0.3 * (a > 7.8)
    found = claims.jumps(a, y, np.full(a.size, 0.01), min_step=0.1)
    assert [j.at for j in found] == [4.75, 7.75] and all(j.err == 0.25 for j in found)
    assert claims.jumps(a, 1 / a, np.full(a.size, 0.01), 0.1) == []


def test_bounds_and_negative_values_count_only_significant_departures():
    a = np.array([2.0, 4.0, 8.0])
    bound = claims.upper_bound(a, np.array([0.5, 0.3, 0.125]), np.full(3, 0.01), lambda x: 1 / x)
    assert (bound.above, bound.worst_at) == (1, 4.0)
    neg = claims.negative(a, np.array([0.1, -0.005, -0.05]), np.full(3, 0.01))
    assert neg.accel_g == (8.0,) and neg.most_negative == -0.05


def test_same_curves_pass_and_shifted_ones_differ():
    rng = np.random.default_rng(3)
    a = np.arange(1.0, 11.0)
    y = 1 / a
    e = np.full(a.size, 0.01)
    curves = {"x": (a, y + rng.normal(0, 0.01, a.size), e), "y": (a, y + rng.normal(0, 0.01, a.size), e),
              "z": (a, y + 0.05, e)}
    tests = {(t.first, t.second): t for t in claims.same_curve(curves)}
    assert not tests[("x", "y")].differ and tests[("x", "z")].differ and tests[("y", "z")].differ


def test_a_periodic_orbit_is_told_from_chaos():
    s = 50
    t = np.arange(20 * s) / s
    two = claims.periodicity(np.abs(np.sin(np.pi * t / 2)), s)
    assert two.periodic and two.periods == 2
    noise = claims.periodicity(np.random.default_rng(0).normal(size=20 * s), s)
    assert not noise.periodic and noise.mismatch > 1.0


def test_the_committed_tables_load_with_their_variants():
    loaded = study.load(TABLES)
    assert len(loaded.runs) == 17
    assert set(loaded.runs["variant"]) == {"", "kinematic"}
    points = loaded.points()
    assert len(points) == 11 and set(points[points["frequency_hz"] == 160.0]["seeds"]) == {2}
    # the one pooling rule: fewer than four steady seeds are pooled only where their own errors can be
    # trusted (converged), and these short runs' cannot, so no point has a number to quote
    assert not loaded.runs["converged"].any() and points["m_over_mp_err"].isna().all()


def test_a_variant_label_names_what_departs_from_the_paper():
    from pdsim.model.config import RunConfig

    base = dict(confinement="1d", frequency_hz=160, accel_g=3.0)
    assert study.variant(RunConfig(**base)) == ""
    label = study.variant(RunConfig(**base, particles=30, damping_factor=1.0, limit_force=True, dt="paper",
                                    primary={"mass_kg": 1.0}))
    assert label == "particles 30, damping x1, limit_force, dt paper, M 1 kg"


@pytest.mark.slow
def test_every_figure_is_drawn_from_the_committed_runs(tmp_path):
    loaded = study.load(ALL)
    for name, draw in gallery.FIGURES.items():
        if name in gallery.OWN_SECTION_FIGURES:
            continue  # drawn from their own studies (tests/studies/test_negative_mass.py)
        paths = draw(loaded, tmp_path)
        assert [p.suffix for p in paths] == [".png", ".pdf"], name
        assert all(p.stat().st_size > 10_000 for p in paths), name


def _as_converged(tmp_path: Path, tables=ALL) -> list[Path]:
    """The tiny tables with every run marked converged (their runs are 4-10 periods: really they are not),
    beside a copy of their run directories, so that the verdicts' tested paths run."""
    shutil.copytree(DATA / "runs", tmp_path / "runs", dirs_exist_ok=True)
    out = []
    for table in tables:
        frame = pd.read_csv(table)
        frame["converged"] = True
        frame.to_csv(tmp_path / table.name, index=False)
        out.append(tmp_path / table.name)
    return out


@pytest.mark.slow
def test_the_report_states_a_verdict_for_every_claim(tmp_path):
    loaded = study.load(_as_converged(tmp_path / "data"))
    page, files, skipped, _ = report.write(loaded, tmp_path)
    # the six figures of the paper's runs and Fig. 4's claims read each way, each a png (no pdf unless asked)
    assert skipped == [] and sorted(p.suffix for p in files) == [".png"] * 7
    text = page.read_text()
    assert text.count("data:image/png;base64,") == 7
    found = verdicts.verdicts(loaded)
    assert all(v.verdict in verdict.LEGEND for v in found)
    assert all(v.finding and v.summary and v.needs for v in found)
    # the kinematic variant is in the runs, so the coupling claim is tested, not skipped
    coupling = next(v for v in found if "kinematic drive" in v.claim)
    assert coupling.verdict != "not tested" and "kinematic:" in coupling.finding
    assert "git_commit" not in text and "pdsim" in text and "Provenance" in text
    assert (tmp_path / "claims.md").read_text().count("| **") == len(found)


def test_claims_fed_only_unconverged_runs_say_so_and_are_not_tested():
    # the tiny tables' runs are 4-10 periods long, all unconverged
    found = verdicts.verdicts(study.load(ALL))
    assert {v.verdict for v in found} == {"not tested"}
    for v in found:
        assert v.left_out.split(" ")[0].isdigit() and "runs:" in v.left_out, v.claim
        assert "unconverged" in v.summary, v.claim


def test_a_campaign_that_stops_short_of_a_claims_range_is_not_tested(tmp_path):
    # strict 1D at 2 and 6 g only: 'm < 0 above 6' needs points beyond 8
    short = tmp_path / "short.csv"
    frame = pd.read_csv(_as_converged(tmp_path, [TABLES[0]])[0])
    frame[frame["accel_g"] < 7].to_csv(short, index=False)
    found = {v.claim: v for v in verdicts.verdicts(study.load([short]))}
    negative = found["m < 0 above A_γ/g ≳ 6 at 160 Hz"]
    assert negative.verdict == "not tested" and "1D's converged points span 2.01-6.03" in negative.finding
    crossover = next(v for claim, v in found.items() if claim.startswith("in 1D at 160 Hz"))
    assert crossover.verdict == "not tested" and "reaches" in crossover.finding
    # with the 12 g runs strict 1D is tested (the other confinements are still missing)
    full = {v.claim: v for v in verdicts.verdicts(study.load([tmp_path / TABLES[0].name]))}
    finding = full["m < 0 above A_γ/g ≳ 6 at 160 Hz"].finding
    assert finding.startswith("1D: m") and "1D's converged points" not in finding and "no converged 3D run" in finding


def test_no_claim_shows_a_significance_beyond_what_its_errors_resolve():
    assert wording.sigmas(3206.9) == "> 5σ" and wording.sigmas(-188.8) == "< −5σ" and wording.sigmas(2.04) == "+2.0σ"
    assert wording.p_text(0.0) == "p < 10^(−6)" and wording.p_text(0.0123) == "p = 0.012"
    assert wording.effect(0.082, 0.01) == "+0.082 (95 % CI +0.062 to +0.102)"
    shipped = (ROOT / "docs" / "results" / "report" / "claims.md").read_text()
    import re

    assert not [z for z in re.findall(r"([0-9.]+)σ", shipped) if float(z) > wording.MAX_SIGMA]
    assert not re.search(r"\bp = 0(?![.\d])", shipped) and "p = 1e-" not in shipped
    assert all(f"**{name}**" not in shipped or name in verdict.LEGEND for name in verdict.LEGEND)


def test_the_page_escapes_its_text():
    assert report.markup("A_γ/g < 6 & m_p/M, (A_γ/g)^(−1)") == \
        "A<sub>γ</sub>/g &lt; 6 &amp; m<sub>p</sub>/M, (A<sub>γ</sub>/g)<sup>−1</sup>"
    assert report.markup("<script>") == "&lt;script&gt;"
    assert report.markup("m = −Re(P_1/γ_1), fig2_160hz") == "m = −Re(P<sub>1</sub>/γ<sub>1</sub>), fig2_160hz"


def test_the_page_marks_up_its_tables_too_and_folds_its_state_points(tmp_path):
    import re

    loaded = study.load(_as_converged(tmp_path / "data"))
    page = report.write(loaded, tmp_path / "out")[0].read_text()
    text = re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "", page)
    assert "^" not in text
    # a table's cells as the text is: "p < 10^(−6)" of the seed-scatter and factorial tables
    cell = report._table(pd.DataFrame({"m_p/M": ["3.71 (p < 10^(−6))"]}))
    assert "<th>m<sub>p</sub>/M</th>" in cell and "<td>3.71 (p &lt; 10<sup>−6</sup>)</td>" in cell
    points = text.split("<h2>State points</h2>")[1].split("<h2>")[0]
    groups = loaded.paper_part().points().groupby(["confinement", "frequency_hz"]).ngroups
    assert points.count("<details><summary>") == groups and points.count("<table") == groups
    assert "1D, 160 Hz: " in points and "m/m<sub>p</sub>" in points


@pytest.mark.slow
def test_report_command_writes_the_page_and_refuses_a_missing_source(tmp_path, capsys):
    assert main(["report", *map(str, TABLES), "--out", str(tmp_path)]) == 0
    assert (tmp_path / "report.html").exists() and (tmp_path / "fig2.png").exists()
    assert not (tmp_path / "fig2.pdf").exists()
    assert main(["report", *map(str, TABLES), "--out", str(tmp_path / "print"), "--pdf"]) == 0
    assert (tmp_path / "print" / "fig2.pdf").exists() and (tmp_path / "print" / "fig2.png").exists()
    assert main(["report", str(tmp_path / "nothing.csv"), "--out", str(tmp_path / "other")]) == 4
    assert "nothing.csv" in capsys.readouterr().err


@pytest.mark.slow
def test_the_report_says_each_step_before_it_starts_and_each_figure_as_it_is_drawn(tmp_path, capsys):
    tables = [str(t) for t in _as_converged(tmp_path / "data")]
    assert main(["report", *tables, "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    said = [line for line in capsys.readouterr().err.splitlines() if line.startswith("pdsim: report: ")]
    steps = ["loading the analysis", "reading 3 campaign(s)", "drawing the paper's 6 figures", "fig2 drawn",
             "fig3 drawn", "frequency_response drawn", "testing the paper's claims", "seed-scatter check",
             "writing report.html"]
    at = [next(i for i, line in enumerate(said) if words in line) for words in steps]
    assert at == sorted(at), said
    assert main(["-q", "report", *tables, "--out", str(tmp_path / "out"), "--overwrite"]) == 0
    assert "pdsim: report:" not in capsys.readouterr().err


@pytest.mark.slow
def test_figures_drawn_by_worker_processes_are_those_drawn_here(tmp_path):
    tables = _as_converged(tmp_path / "data")
    here, there = study.load(tables), study.load(tables)
    one = report.write(here, tmp_path / "one", workers=1)
    said = []
    two = report.write(there, tmp_path / "two", said.append, workers=2)
    assert [p.name for p in one[1]] == [p.name for p in two[1]] and one[2] == two[2] and one[3] == two[3]
    for path in one[1]:
        if path.suffix == ".png":
            assert path.read_bytes() == (tmp_path / "two" / path.name).read_bytes(), path.name
    md = [(tmp_path / d / "claims.md").read_text().split("\n", 1)[1] for d in ("one", "two")]
    assert md[0] == md[1]
    # the extracts the workers read (Figs. 3 and 5) are the study's: a bundle written from it holds them
    assert here.store.requested == there.store.requested and {k for k, _ in here.store.requested} >= {"landing"}
    assert sum(" drawn (PNG; " in line for line in said) == len(one[1])


@pytest.mark.slow
def test_a_figure_a_worker_cannot_draw_fails_as_it_does_without_workers(tmp_path, monkeypatch):
    def broken(study, out_dir, formats=None):
        raise ReadError(out_dir / "fig3.png", "a damaged extract")

    def empty(study, out_dir, formats=None):
        raise ValueError("sensitivity: nothing to draw")

    monkeypatch.setitem(gallery.FIGURES, "sensitivity", empty)
    loaded = study.load(_as_converged(tmp_path / "data"))
    skipped = report.write(loaded, tmp_path / "one", workers=2)[2]
    assert skipped == [f"sensitivity: {s}" for s in ["sensitivity: nothing to draw"]] == \
        report.write(loaded, tmp_path / "two", workers=1)[2]
    monkeypatch.setitem(gallery.FIGURES, "fig3", broken)
    for workers in (2, 1):
        with pytest.raises(ReadError, match="a damaged extract"):
            report.write(loaded, tmp_path / f"w{workers}", workers=workers)


@pytest.mark.slow
def test_a_report_or_figure_is_never_replaced_unless_asked(tmp_path, capsys):
    assert main(["report", *map(str, TABLES), "--out", str(tmp_path)]) == 0
    page = (tmp_path / "report.html").read_bytes()
    assert main(["report", *map(str, TABLES), "--out", str(tmp_path)]) == 2
    assert "--overwrite" in capsys.readouterr().err and (tmp_path / "report.html").read_bytes() == page
    # --overwrite passes the one gate the report and the figures share: tried on the cheaper figure
    assert main(["figure", "fig2", str(TABLES[0]), "--out", str(tmp_path / "f")]) == 0
    drawn = (tmp_path / "f" / "fig2.png").stat().st_mtime_ns
    assert main(["figure", "fig2", str(TABLES[0]), "--out", str(tmp_path / "f")]) == 2
    assert (tmp_path / "f" / "fig2.png").stat().st_mtime_ns == drawn
    assert main(["figure", "fig2", str(TABLES[0]), "--out", str(tmp_path / "f"), "--overwrite"]) == 0
    assert (tmp_path / "f" / "fig2.png").stat().st_mtime_ns != drawn


def test_figure_command_says_its_steps(tmp_path, capsys):
    assert main(["figure", "fig2", str(TABLES[0]), "--out", str(tmp_path)]) == 0
    said = [line for line in capsys.readouterr().err.splitlines() if line.startswith("pdsim: figure: ")]
    at = [next(i for i, line in enumerate(said) if words in line)
          for words in ("loading the analysis", "reading 1 campaign(s)", "drawing fig2 as PNG and PDF")]
    assert at == sorted(at), said


@pytest.mark.slow
def test_figure_command_says_what_is_missing(tmp_path, capsys):
    assert main(["figure", "fig4", str(TABLES[0]), "--out", str(tmp_path)]) == 4
    assert "no state point" in capsys.readouterr().err
    assert main(["figure", "fig2", str(TABLES[0]), "--out", str(tmp_path)]) == 0
    assert (tmp_path / "fig2.png").exists()


def test_a_run_in_two_campaigns_counts_once(tmp_path):
    shutil.copytree(DATA / "runs", tmp_path / "runs")
    shutil.copy(TABLES[0], tmp_path / "copy.csv")
    loaded = study.load([TABLES[0], tmp_path / "copy.csv"])
    assert len(loaded.runs) == 12 and set(loaded.points()["seeds"]) == {2}


@pytest.mark.engine
def test_the_frequency_response_example_validates_and_a_two_point_version_runs(tmp_path):
    from pdsim.campaign import spec

    campaign, points = spec.load(ROOT / "campaigns" / "frequency_response.toml")
    freqs = sorted({p.config.frequency_hz for p in points})
    assert len(points) == 32 and freqs[0] == pytest.approx(5.0) and freqs[-1] == pytest.approx(300.0)
    small = tmp_path / "fr.toml"
    small.write_text("""description = "two-point frequency response"
output = "out"
[base]
engine = "native"
confinement = "q1d"
accel_g = 3.4
transient = 1
periods = 3
samples_per_period = 40
[sweep]
frequency_hz = [40, 160]
""")
    assert main(["-q", "campaign", "run", "--workers", "1", str(small)]) == 0
    assert main(["figure", "frequency_response", str(small), "--out", str(tmp_path)]) == 0
    assert (tmp_path / "frequency_response.png").stat().st_size > 10_000
    # one frequency is no response: refused with the reason, exit 4
    assert main(["figure", "frequency_response", str(TABLES[0]), "--out", str(tmp_path / "one")]) == 4


def test_other_grains_and_boxes_are_variants_not_the_papers_model():
    from pdsim.model.config import RunConfig
    from pdsim.studies.paper.study import variant

    paper = RunConfig(confinement="3d", frequency_hz=100.0, accel_g=4.0)
    assert variant(paper) == ""
    assert variant(paper.replace(box_m=paper.box_size_m)) == ""  # the confinement's own box, given explicitly
    glass = paper.replace(box_m=(0.04, 0.04), material=paper.material.model_copy(update={"density_kg_m3": 2500.0}))
    assert variant(glass) == "density 2500, box 40 x 40 mm"
