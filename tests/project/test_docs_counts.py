"""The counts the docs quote of the shipped results are the shipped results': the runs of the bundle and
of the paper's campaigns, and the verdicts of the paper's claims, as the shipped claims.md has them."""

from __future__ import annotations

import json
import re
from collections import Counter
from pathlib import Path

import pandas as pd

from pdsim.studies.paper.study import OWN_SECTION

from tests.paths import ROOT
BUNDLE = ROOT / "docs" / "results" / "bundle"
CLAIMS = ROOT / "docs" / "results" / "report" / "claims.md"


def _number(text: str) -> int:
    return int(text.replace(" ", "").replace(",", ""))


def _verdicts() -> tuple[Counter, Counter]:
    """(the paper's own claims' verdicts, Masmoudi et al.'s), from claims.md's table."""
    own, quoted = Counter(), Counter()
    for line in CLAIMS.read_text().splitlines():
        cells = [c.strip() for c in line.split("|")[1:-1]]
        if len(cells) == 5 and cells[0].isdigit():
            verdict = cells[3].strip("*")
            if cells[1].startswith("(ours)"):
                continue
            (quoted if "Masmoudi" in cells[2] else own)[verdict] += 1
    return own, quoted


def test_the_runs_the_docs_count_are_the_bundles():
    meta = json.loads((BUNDLE / "bundle.json").read_text())
    sources = pd.read_csv(BUNDLE / "runs.csv", usecols=["source"])["source"]
    paper = int((~sources.isin(OWN_SECTION)).sum())
    readme = (ROOT / "README.md").read_text()
    assert meta["runs"] == _number(re.search(r"results bundle in the repository \(([\d ,]+) runs", readme).group(1))
    for page in ("paper.md", "validation.md"):
        text = (ROOT / "docs" / page).read_text()
        quoted = re.findall(r"on the ([\d ,]+) runs of the paper's campaigns", text)
        assert quoted and {_number(q) for q in quoted} == {paper}, page
    assert meta["runs"] == _number(re.search(r"holds the ([\d ,]+) runs", (ROOT / "docs" / "paper.md").read_text()).group(1))


def test_the_verdicts_the_docs_count_are_the_reports():
    own, quoted = _verdicts()
    assert sum(own.values()) == 12 and sum(quoted.values()) == 2
    words = {"partly": "partly", "disagrees": "disagree", "inconclusive": "inconclusive", "agrees": "agree"}
    for page in ("paper.md", "validation.md"):
        text = " ".join((ROOT / "docs" / page).read_text().split())
        sentence = re.search(r"\d+ (?:of the paper's )?hold \*partly\*.{0,80}", text)
        assert sentence, page
        for verdict, count in own.items():
            assert re.search(rf"{count} (?:of the paper's )?(?:hold |is |are )?\*{words[verdict]}", sentence.group(0)), (page, verdict, count)
