"""docs/api.md's examples run as written, in order, in a fresh directory: the page cannot drift from
the API it documents."""

from __future__ import annotations

import os
import re

import pytest

from tests.paths import ROOT

PAGE = ROOT / "docs" / "api.md"


def examples() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", PAGE.read_text(), flags=re.S | re.M)


def test_the_page_has_examples_of_every_part_of_the_api():
    text = "\n".join(examples())
    for name in ("simulate(", "seeds=", "overwrite=True", "RunConfig.from_toml(", "load(", "load_frames(",
                 "Campaign.from_file(", ".plan()", ".run(", ".status()", ".table(pooled=True)"):
        assert name in text, name


@pytest.mark.engine
def test_the_examples_of_docs_api_md_run(tmp_path, capsys):
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        namespace: dict = {}
        for number, code in enumerate(examples(), start=1):
            try:
                exec(compile(code, f"docs/api.md example {number}", "exec"), namespace)
            except Exception as err:
                raise AssertionError(f"docs/api.md example {number} failed: {err!r}\n{code}") from err
    finally:
        os.chdir(here)
    out = capsys.readouterr().out
    assert "pass overwrite=True" in out and "--overwrite" not in out  # Python's words, not the CLI's
    assert "from 3 seeds" in out and "frequency_hz" in out
    campaign = namespace["campaign"]
    assert campaign.status()["complete"] == 6
    points = namespace["points"]
    assert len(points) == 3 and (points["seeds"] == 2).all()
    runs = namespace["runs"]
    assert len(runs) == 6 and set(runs["status"]) == {"complete"}
    # a rerun runs nothing
    summary = campaign.run(workers=2)
    assert summary.all_complete and not summary.outcomes
