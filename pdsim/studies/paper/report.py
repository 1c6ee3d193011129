"""``pdsim report``: the paper's figures and one self-contained HTML page that states, for each claim of
the paper, what our runs show (the verdicts of :mod:`.verdicts`), with ``claims.md`` beside it.
"""

from __future__ import annotations

import base64
import html
import json
import re
from datetime import datetime, timezone
from pathlib import Path

import pandas as pd

from pdsim.version import __version__
from pdsim.rundir.layout import atomic_write_text
from pdsim.studies.paper import figures
from pdsim.studies.paper.study import Study
from pdsim.studies.paper.verdicts import Verdict, pm, sensitivity_table, verdicts

def _provenance(study: Study) -> dict:
    versions, commits, starts, ends, cost = set(), set(), [], [], 0.0
    for run_dir in study.runs["run_dir"]:
        try:
            prov = json.loads((Path(run_dir) / "provenance.json").read_text())
        except (OSError, ValueError):
            continue
        versions.add(prov.get("engine_version", "?"))
        commits.add((prov.get("git_commit") or "?")[:10] + (" (dirty)" if prov.get("git_dirty") else ""))
        starts.append(prov.get("start_utc", ""))
        ends.append(prov.get("end_utc", ""))
        cost += float(prov.get("wall_s") or 0.0)
    return {"pdsim": __version__, "engines": sorted(versions), "commits": sorted(commits),
            "first run": min(filter(None, starts), default="?"), "last run": max(filter(None, ends), default="?"),
            "runs": len(study.runs), "run time (h, summed over runs)": round(cost / 3600.0, 2),
            "written": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}


def _embed(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<img alt="{html.escape(path.stem)}" src="data:image/png;base64,{data}">'


def _points_table(points: pd.DataFrame) -> str:
    def fmt(value, err, digits=3):
        return pm(value, err, digits)

    rows = pd.DataFrame({
        "confinement": points["confinement"], "f (Hz)": points["frequency_hz"], "engine": points["engine"],
        "variant": points["variant"].replace("", "—"), "A_γ/g target": points["target_accel_g"],
        "A_γ/g measured": [fmt(a, e) for a, e in zip(points["measured_accel_g"], points["measured_accel_g_err"])],
        "m/m_p": [fmt(a, e) for a, e in zip(points["m_over_mp"], points["m_over_mp_err"])],
        "η/(m_p/M)": [fmt(a, e) for a, e in zip(points["eta_over_mass_ratio"], points["eta_over_mass_ratio_err"])],
        "seeds": points["seeds"], "periods": points["n_periods"].round(0).astype(int)})
    return rows.to_html(index=False, border=0, classes="points")


STYLE = """body{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4;color:#222}
table{border-collapse:collapse;font-size:85%}td,th{padding:2px 8px;border-bottom:1px solid #ddd;text-align:left}
img{max-width:100%}.agrees{color:#176917}.disagrees{color:#a11}.partly{color:#a60}.not{color:#777}
details{margin:1em 0}"""


def write(study: Study, out_dir: Path) -> tuple[Path, list[Path], list[str], list[Verdict]]:
    """Draw every figure the runs allow, write report.html; returns (page, figure files, figures skipped,
    the verdicts)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    drawn, skipped = {}, []
    for name, draw in figures.FIGURES.items():
        try:
            # the paper's studies share a few accelerations across 8 and 160 Hz: a frequency
            # response needs a sweep
            drawn[name] = draw(study, out_dir, min_frequencies=3) if name == "frequency_response" else draw(study, out_dir)
        except ValueError as err:
            skipped.append(f"{name}: {err}")
    found = verdicts(study)
    prov = _provenance(study)
    parts = [f"<!doctype html><meta charset='utf-8'><title>pdsim: the paper reproduced</title><style>{STYLE}</style>",
             "<h1>Ferreyra et al., <i>Effect of lateral confinement on the apparent mass of particle dampers</i>: "
             "what our runs show</h1>",
             "<p>Each claim of the paper is quoted with its section; the finding is computed from the runs listed "
             "below (seed means, errors the larger of the seed spread and the runs' correlation-aware errors). "
             "Verdicts: <span class=agrees>agrees</span>, <span class=partly>partly</span>, "
             "<span class=disagrees>disagrees</span>, <span class=not>inconclusive</span> (the runs cannot decide), "
             "<span class=not>not tested</span> (no runs).</p>",
             "<h2>Claims</h2><table><tr><th>the paper says</th><th>where</th><th>our runs show</th><th>verdict</th></tr>"]
    for v in found:
        css = {"not tested": "not", "inconclusive": "not"}.get(v.verdict, v.verdict)
        parts.append(f"<tr><td>{v.claim}</td><td>{v.source}</td><td>{v.finding}</td><td class={css}>{v.verdict}</td></tr>")
    parts.append("</table>")
    table = sensitivity_table(study)
    if not table.empty:
        parts.append("<h2>What moves the zero of m (strict 1D, 160 Hz)</h2>")
        parts.append(table.drop(columns=["at", "err"]).to_html(index=False, border=0))
    captions = {"fig2": "Fig. 2, 160 Hz", "fig3": "Fig. 3, strict 1D at 160 Hz", "fig4": "Fig. 4, 8 Hz",
                "fig5": "Fig. 5, quasi-1D at 8 Hz", "sensitivity": "Sensitivity of m in strict 1D at 160 Hz",
                "frequency_response": "Frequency response"}
    for name, paths in drawn.items():
        parts.append(f"<h2>{captions[name]}</h2>{_embed(paths[0])}")
    if skipped:
        parts.append("<p>Not drawn: " + "; ".join(html.escape(s) for s in skipped) + "</p>")
    parts.append("<h2>State points</h2>" + _points_table(study.points()))
    parts.append("<h2>Provenance</h2><table>" + "".join(
        f"<tr><th>{html.escape(k)}</th><td>{html.escape(', '.join(v) if isinstance(v, list) else str(v))}</td></tr>"
        for k, v in prov.items()) + "</table>")
    parts.append("<p>Sources: " + "; ".join(f"{html.escape(s.name)} ({html.escape(s.description)})"
                                              for s in study.sources) + "</p>")
    page = out_dir / "report.html"
    atomic_write_text(page, "\n".join(parts) + "\n")
    atomic_write_text(out_dir / "claims.md", claims_markdown(found, prov))
    return page, [p for paths in drawn.values() for p in paths], skipped, found


def _plain(text: str) -> str:
    """The page's markup as Markdown-safe text: A<sub>γ</sub> as A_γ, x<sup>k</sup> as x^k."""
    text = re.sub(r"<sub>(.*?)</sub>", r"_\1", text)
    text = re.sub(r"<sup>(.*?)</sup>", r"^(\1)", text)
    return html.unescape(re.sub(r"<[^>]+>", "", text)).replace("|", "/")


def claims_markdown(found: list[Verdict], prov: dict) -> str:
    """The claims table of the page as Markdown (for docs and notes), with its date and run count."""
    lines = [f"Claims of the paper tested on {prov['runs']} runs (written {prov['written']} by `pdsim report`).", "",
             "| the paper says | where | our runs show | verdict |", "| --- | --- | --- | --- |"]
    lines += [f"| {_plain(v.claim)} | {v.source} | {_plain(v.finding)} | **{v.verdict}** |" for v in found]
    return "\n".join(lines) + "\n"
