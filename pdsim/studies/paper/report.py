"""``pdsim report``: the paper's figures and one self-contained HTML page that states, for each claim of
the paper, what our runs show (the verdicts of :mod:`.verdicts`), with ``claims.md`` beside it.
"""

from __future__ import annotations

import base64
import html
import re
from datetime import datetime, timezone
from pathlib import Path

import pandas as pd

from pdsim.version import __version__
from pdsim.rundir.layout import atomic_write_text
from pdsim.studies.paper import columns, figure_workers, gallery, honesty, negative_mass, readings, seed_caps
from pdsim.studies.paper.labels import LABELS
from pdsim.studies.paper.study import Study
from pdsim.studies.paper.variants import sensitivity_table
from pdsim.studies.paper.verdict import LEGEND, Verdict
from pdsim.studies.paper.verdicts import verdicts
from pdsim.studies.paper.wording import pm

def _provenance(study: Study) -> dict:
    runs = study.runs

    def values(name: str) -> list:
        return [v for v in runs[name] if isinstance(v, str) and v] if name in runs.columns else []

    dirty = runs["git_dirty"] if "git_dirty" in runs.columns else pd.Series([None] * len(runs))
    commits = {c[:10] + (" (dirty)" if d is True or d == "True" else "") for c, d in zip(runs.get("git_commit", []), dirty)
               if isinstance(c, str) and c}
    unrecorded = int(sum(1 for c in runs.get("git_commit", [None] * len(runs)) if not isinstance(c, str) or not c))
    if unrecorded:
        commits.add(f"not recorded for {unrecorded} runs (taken from campaign tables)")
    cost = pd.to_numeric(runs["wall_s"], errors="coerce").fillna(0.0).sum() if "wall_s" in runs.columns else 0.0
    return {"pdsim": __version__, "engines": sorted(set(values("engine_version"))) or ["?"],
            "commits": sorted(commits), "first run": min(values("start_utc"), default="?"),
            "last run": max(values("end_utc") or values("start_utc"), default="?"),
            "runs": len(runs), "run time (h, summed over runs)": round(float(cost) / 3600.0, 2),
            "written": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}


def _embed(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<img alt="{html.escape(path.stem)}" src="data:image/png;base64,{data}">'


def _points_table(points: pd.DataFrame) -> str:
    """The state points, a table per confinement and frequency, each folded under a line that says what it
    holds (560 rows were 12,000 pixels of the page)."""
    def fmt(value, err, digits=3):
        return pm(value, err, digits)

    rows = pd.DataFrame({
        "engine": points["engine"],
        "variant": points["variant"].replace("", "—"), "A_γ/g target": points["target_accel_g"],
        "A_γ/g measured": [fmt(a, e) for a, e in zip(points["measured_accel_g"], points["measured_accel_g_err"])],
        "m/m_p": [fmt(a, e) for a, e in zip(points["m_over_mp"], points["m_over_mp_err"])],
        "η/(m_p/M)": [fmt(a, e) for a, e in zip(points["eta_over_mass_ratio"], points["eta_over_mass_ratio_err"])],
        "seeds": points["seeds"], "periods": points["n_periods"].round(0).astype(int)})
    out = []
    for (conf, freq), group in rows.groupby([points["confinement"], points["frequency_hz"]], sort=False):
        engines = ", ".join(sorted({"LIGGGHTS" if e == "liggghts" else e for e in group["engine"]}))
        variants = group["variant"].nunique()
        what = (f"{LABELS.get(conf, conf)}, {freq:g} Hz: {len(group)} points ({engines}"
                + (f"; {variants} variants of the model" if variants > 1 else "") + ")")
        out.append(f"<details><summary>{html.escape(what)}</summary>{_table(group, classes='points')}</details>")
    return "\n".join(out)


def _table(frame: pd.DataFrame, **options) -> str:
    """A table as HTML, its text escaped and then marked up as :func:`markup` does (subscripts, and
    ``^(...)`` as superscripts: "p < 10^(−6)" in a cell)."""
    return _marks(frame.to_html(index=False, border=0, **options))


STYLE = """body{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4;color:#222}
table{border-collapse:collapse;font-size:85%}td,th{padding:2px 8px;border-bottom:1px solid #ddd;text-align:left}
img{max-width:100%}.agrees{color:#176917}.disagrees{color:#a11}.partly{color:#a60}.not{color:#777}
details{margin:.3em 0}dl.legend dt{font-weight:bold;float:left;clear:left;width:8em}dl.legend dd{margin-left:8.5em}
table.claims td{vertical-align:top}"""


def write(study: Study, out_dir: Path, say=None, workers: int = 1,
          formats: tuple[str, ...] = (".png",)) -> tuple[Path, list[Path], list[str], list[Verdict]]:
    """Draw every figure the runs allow, write report.html; returns (page, figure files, figures skipped,
    the verdicts). ``say`` is told each step before it starts, and each figure as it is drawn (a
    :class:`pdsim.progress.Steps` also says that a long step is still going);
    ``workers`` > 1 draws the figures in that many processes while the claims are tested here
    (:mod:`.figure_workers`)."""
    from pdsim.progress import Steps

    if isinstance(say, Steps):
        steps = say
        told = lambda text: steps(text, step=False)  # noqa: E731  (a figure drawn: not a step of its own)
    else:
        say = told = figure_workers.serialised(say)
    out_dir.mkdir(parents=True, exist_ok=True)
    paper_figures = [name for name in gallery.FIGURES if name not in gallery.OWN_SECTION_FIGURES]
    with figure_workers.Drawing(study, workers, told) as pending:
        say(f"drawing the paper's {len(paper_figures)} figures as {' and '.join(s[1:].upper() for s in formats)}"
            + (f", {workers} at a time, while the claims are tested" if workers > 1 else ""))
        for name in paper_figures:
            # the paper's studies share a few accelerations across 8 and 160 Hz: a frequency
            # response needs a sweep
            options = {"formats": formats, **({"min_frequencies": 3} if name == "frequency_response" else {})}
            pending.draw_study(gallery.draw, name, out_dir, options, skip=(ValueError,))
        say("the negative-mass factorial's section: its cells, fits and the map over column length")
        own = columns.section(study)
        # drawn from the section's cells, not computed again
        if own is not None and "negative_mass" in gallery.FIGURES:
            pending.draw("negative_mass", negative_mass.heatmap, (own.cells, out_dir), {"formats": formats})
        if own is not None and "negative_mass_columns" in gallery.FIGURES and own.columns is not None:
            pending.draw("negative_mass_columns", columns.figure, (own.columns, out_dir), {"formats": formats})
        say("Fig. 4 read each way (the runs' readings)")
        each_way = readings.section(study)
        if each_way is not None:
            pending.draw("fig4_readings", readings.figure, (each_way, out_dir), {"formats": formats})
        paper = study.paper_part()
        say(f"testing the paper's claims on {len(paper.runs)} runs")
        found = verdicts(paper)
        prov = _provenance(study)
        say("the seed-scatter check of every point, and where the seeds' cap bound")
        trust = honesty.by_confinement(honesty.table(study))
        caps = seed_caps.lines(study)
        say("the sensitivity table and the state points")
        table = sensitivity_table(paper)
        points = _points_table(paper.points())
        if workers > 1:
            say("waiting for the figures")
        drawn, not_drawn = pending.results()
    skipped = [f"{name}: {reason}" for name, reason in not_drawn.items()]
    say("writing report.html and claims.md")
    parts = [f"<!doctype html><html lang='en'><meta charset='utf-8'><title>pdsim: the paper reproduced</title>"
             f"<style>{STYLE}</style>",
             "<h1>Ferreyra et al., <i>Effect of lateral confinement on the apparent mass of particle dampers</i>: "
             "what our runs show</h1>",
             "<p>Each claim of the paper is quoted with its section; the finding is computed from the runs listed "
             "below (seed means, errors the larger of the seed spread and the runs' correlation-aware errors; "
             "unconverged runs left out). Differences are given with their 95 % confidence intervals.</p>",
             "<dl class=legend>" + "".join(f"<dt class={_css(k)}>{html.escape(k)}</dt><dd>{html.escape(v)}</dd>"
                                           for k, v in LEGEND.items()) + "</dl>",
             "<h2>Claims</h2><table class=claims><tr><th>the paper says</th><th>where</th><th>verdict</th>"
             "<th>what our runs show</th></tr>"]
    for v in found:
        details = (f"<details><summary>numbers</summary><p><b>needs:</b> {markup(v.needs)}</p><p>{markup(v.finding)}</p>"
                   + (f"<p><b>left out (unconverged):</b> {markup(v.left_out)}</p>" if v.left_out else "")
                   + "</details>")
        parts.append(f"<tr><td>{markup(v.claim)}</td><td>{html.escape(v.source)}</td>"
                     f"<td class={_css(v.verdict)}>{html.escape(v.verdict)}</td><td>{markup(v.summary)}{details}</td></tr>")
    parts.append("</table>")
    if not table.empty:
        parts.append("<h2>What moves the zero of m (strict 1D, 160 Hz)</h2>")
        parts.append(_table(table.drop(columns=["at", "err", "lo", "hi"])))
    if each_way is not None:
        parts.append(_readings_html(each_way, drawn["fig4_readings"]))
    captions = {"fig2": "Fig. 2, 160 Hz", "fig3": "Fig. 3, strict 1D at 160 Hz", "fig4": "Fig. 4, 8 Hz",
                "fig5": "Fig. 5, quasi-1D at 8 Hz", "sensitivity": "Sensitivity of m in strict 1D at 160 Hz",
                "frequency_response": "Frequency response"}
    for name, paths in drawn.items():
        if name in captions:
            parts.append(f"<h2>{captions[name]}</h2>{_embed(paths[0])}")
    if own is not None:
        parts.append(_own_section_html(own, drawn.get("negative_mass"), drawn.get("negative_mass_columns")))
    if skipped:
        parts.append("<p>Not drawn: " + "; ".join(html.escape(s) for s in skipped) + "</p>")
    if caps:
        parts.append(f"<h2>Where the seeds' cap bound</h2><p>{markup(seed_caps.INTRO)}</p><ul>"
                     + "".join(f"<li>{markup(line)}</li>" for line in caps) + "</ul>")
    if not trust.empty:
        parts.append("<h2>Can a single run's error be trusted?</h2><p>The seed-scatter check on every point with "
                     "two or more pooled seeds, of every campaign: how far the seeds scatter in units of their own "
                     "errors (1 when those errors are right), summed per confinement and frequency, with the "
                     "p-value of the sum.</p>" + _table(trust))
    parts.append("<h2>State points</h2><p>Seed means per state point, a table per confinement and frequency "
                 "(open one to see its points).</p>" + points)
    parts.append("<h2>Provenance</h2><table>" + "".join(
        f"<tr><th>{html.escape(k)}</th><td>{html.escape(', '.join(v) if isinstance(v, list) else str(v))}</td></tr>"
        for k, v in prov.items()) + "</table>")
    parts.append("<p>Sources: " + "; ".join(f"{html.escape(s.name)} ({html.escape(s.description)})"
                                              for s in study.sources) + "</p>")
    page = out_dir / "report.html"
    atomic_write_text(page, "\n".join(parts) + "\n")
    atomic_write_text(out_dir / "claims.md", claims_markdown(found, prov, own, trust, caps, each_way))
    return page, [p for paths in drawn.values() for p in paths], skipped, found


def _css(verdict: str) -> str:
    return {"not tested": "not", "inconclusive": "not"}.get(verdict, verdict)


def markup(text: str) -> str:
    """Plain claim text (:mod:`.verdicts`) as HTML: escaped first, then marked up (:func:`_marks`)."""
    return _marks(html.escape(text, quote=False))


def _marks(text: str) -> str:
    """``_γ``/``_p``/``_1`` (the fundamental: P_1, γ_1) as subscripts and ``^(...)`` as superscripts, in text
    already escaped."""
    text = re.sub(r"_(γ|p)(?![A-Za-z])|(?<=[Pγ])_(1)(?![A-Za-z0-9])",
                  lambda m: f"<sub>{m.group(1) or m.group(2)}</sub>", text)
    return re.sub(r"\^\(([^)]*)\)", r"<sup>\1</sup>", text)


def claims_markdown(found: list[Verdict], prov: dict, own=None, trust=None, caps=None, each_way=None) -> str:
    """The claims as Markdown (for docs and notes): a short table, then each claim's needs and numbers."""
    cell = lambda text: text.replace("|", "/")  # noqa: E731
    lines = [f"Claims of the paper tested on {prov['runs']} runs (written {prov['written']} by `pdsim report`).", "",
             "Verdicts: " + "; ".join(f"*{k}*: {v}" for k, v in LEGEND.items()) + ".", "",
             "| # | the paper says | where | verdict | what our runs show |", "| --- | --- | --- | --- | --- |"]
    lines += [f"| {i} | {cell(v.claim)} | {v.source} | **{v.verdict}** | {cell(v.summary)} |"
              for i, v in enumerate(found, 1)]
    for i, v in enumerate(found, 1):
        lines += ["", f"## {i}. {v.claim}", "", f"*{v.source}* — **{v.verdict}**. {v.summary}", "",
                  f"- needs: {v.needs}", f"- numbers: {v.finding}"]
        if v.left_out:
            lines.append(f"- left out (unconverged): {v.left_out}")
    if own is not None:
        v = own.verdict
        lines += ["", f"## Beyond the paper: {v.claim}", "", f"*{v.source}* — **{v.verdict}**. {v.summary}", "",
                  f"- needs: {v.needs}", f"- numbers: {v.finding}", "",
                  "Main effects on m/m_p (change from the paper's choice, averaged over the others):", "",
                  _markdown_table(own.effects) if not own.effects.empty else "(no complete design)", "",
                  "Strongest two-factor interactions (largest contrast, Wald test of the pair):", "",
                  _markdown_table(own.interactions) if not own.interactions.empty else "(none)"]
    if each_way is not None:
        lines += ["", *readings.markdown(each_way)]
    if caps:
        lines += ["", "## Where the seeds' cap bound", "", seed_caps.INTRO, ""] + [f"- {line}" for line in caps]
    if trust is not None and not trust.empty:
        lines += ["", "## Can a single run's error be trusted?", "",
                  "Seeds' scatter in units of their own errors, every point of two or more pooled seeds, summed per "
                  "confinement and frequency (1 when the runs' errors are right):", "", _markdown_table(trust)]
    return "\n".join(lines) + "\n"


def _markdown_table(frame: pd.DataFrame) -> str:
    cell = lambda value: str(value).replace("|", "/")  # noqa: E731
    lines = ["| " + " | ".join(map(cell, frame.columns)) + " |", "|" + " --- |" * len(frame.columns)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join(lines)


def _own_section_html(own, paths, column_paths=None) -> str:
    v = own.verdict
    out = ["<h2>Beyond the paper: where could its negative mass come from?</h2>",
           f"<p><b>Question:</b> {markup(v.claim)}. <b class={_css(v.verdict)}>{html.escape(v.verdict)}</b>: "
           f"{markup(v.summary)}</p>",
           f"<details><summary>numbers</summary><p><b>needs:</b> {markup(v.needs)}</p><p>{markup(v.finding)}</p>"
           "</details>"]
    if paths:
        out.append(_embed(paths[0]))
    if not own.effects.empty:
        out.append("<h3>Main effects on m/m<sub>p</sub> (from the paper's choice, averaged over the others)</h3>"
                   + _table(own.effects))
    if not own.interactions.empty:
        out.append("<h3>Strongest two-factor interactions</h3>" + _table(own.interactions))
    if column_paths:
        out.append("<h3>Over column length (strict 1D and the tube, damping ×1, coupled, 160 Hz)</h3>"
                   + _embed(column_paths[0]))
    return "\n".join(out)


def _readings_html(each_way, paths) -> str:
    """Fig. 4's claims read each way (:mod:`.readings`): the claims x readings table and the curves."""
    head = "".join(f"<th>{markup(r.label)}</th>" for r in readings.READINGS)
    rows = "".join(f"<tr><td>{markup(claim)}</td>" + "".join(f"<td class={_css(c)}>{html.escape(c)}</td>" for c in cells)
                   + "</tr>" for claim, *cells in each_way.table().itertuples(index=False))
    return ("<h2>Fig. 4 read each way: m from the walls' force, A<sub>γ</sub> from the drive</h2>"
            f"<p>{markup(readings.INTRO)}</p><p>{markup(each_way.summary())}</p>"
            f"<table class=claims><tr><th>claim (8 Hz)</th>{head}</tr>{rows}</table>"
            "<ul>" + "".join(f"<li>{markup(line)}</li>" for line in each_way.lowest())
            + f"<li>Eq. (11) recomputed from the series matches the runs' own m/m_p to {each_way.eq11_deviation:.1g}.</li></ul>"
            + _embed(paths[0]))
