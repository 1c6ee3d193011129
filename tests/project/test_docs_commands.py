"""Every command line quoted in the README and docs/ parses with the current command line, and every
``python -m pdsim...`` module it names exists: the docs cannot quote an option that is gone."""

from __future__ import annotations

import importlib.util
import re
import shlex

import pytest

from pdsim.cli.main import build_parser
from tests.paths import ROOT

PAGES = [ROOT / "README.md", ROOT / "campaigns" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PLACEHOLDER = re.compile(r"\.\.\.|\[|\||<|>|\bN\b|\bFILE\b|\bDIR\b|\bRUNDIR\b|\bCAMPAIGN\b|\bNAME=VALUE\b|…")


def _code_lines(text: str):
    """Lines of fenced and indented code blocks, with backslash continuations joined."""
    fenced = False
    pending = ""
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if not (fenced or line.startswith("    ")):
            continue
        line = pending + line.strip()
        if line.endswith("\\"):
            pending = line[:-1] + " "
            continue
        pending = ""
        yield line


def quoted_commands():
    out = []
    for page in PAGES:
        for line in _code_lines(page.read_text()):
            line = re.sub(r"^\$\s+", "", line)
            line = re.sub(r"^(\S*/)?(\.venv/bin/)", "", line)
            if not (line.startswith("pdsim ") or line.startswith("python -m pdsim")):
                continue
            command = line.split("  #")[0].split(" # ")[0].strip()
            if " && " in command or " | " in command:
                command = re.split(r" && | \| ", command)[0]
            if PLACEHOLDER.search(command):
                continue
            out.append((page.relative_to(ROOT).as_posix(), command))
    return out


COMMANDS = quoted_commands()


def test_the_docs_quote_command_lines():
    assert len([c for _, c in COMMANDS if c.startswith("pdsim ")]) >= 30


@pytest.mark.parametrize("page, command", COMMANDS, ids=[f"{p}: {c[:60]}" for p, c in COMMANDS])
def test_a_quoted_command_line_parses(page, command):
    words = shlex.split(command)
    if words[0] == "python":
        module = words[2]
        assert importlib.util.find_spec(module) is not None, f"{page}: no module {module}"
        return
    argv = words[1:]
    try:
        build_parser().parse_args(argv)
    except SystemExit as stop:
        assert stop.code == 0, f"{page}: `{command}` does not parse with the current pdsim"


def _usage_lines():
    out = []
    for page in PAGES:
        for line in _code_lines(page.read_text()):
            line = re.sub(r"^(\S*/)?(\.venv/bin/)", "", re.sub(r"^\$\s+", "", line))
            command = line.split("  #")[0].split(" # ")[0].strip()
            if command.startswith("pdsim ") and PLACEHOLDER.search(command) and "$(" not in command:
                out.append((page.relative_to(ROOT).as_posix(), command))
    return out


def _parser_of(words: list[str]):
    import argparse

    parser = build_parser()
    for word in words:
        actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not actions or word not in actions[0].choices:
            break
        parser = actions[0].choices[word]
    return parser


USAGE = _usage_lines()


@pytest.mark.parametrize("page, line", USAGE, ids=[f"{p}: {c[:60]}" for p, c in USAGE])
def test_the_options_of_a_quoted_usage_line_exist(page, line):
    words = line.split()[1:]
    parser = _parser_of(words)
    known = {s for action in parser._actions for s in action.option_strings}
    named = set(re.findall(r"(?<![\w-])(--?[a-z][a-z0-9-]*)", line))
    assert named <= known, f"{page}: `{line}` names {sorted(named - known)}, which pdsim does not have"
