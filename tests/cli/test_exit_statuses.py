"""docs/cli.md's table of exit statuses against the code: every status a command can return is in the
table, the table holds no status the code lacks, and no command returns a bare number."""

from __future__ import annotations

import ast
import re
import signal

from tests.paths import ROOT


def documented() -> set[int]:
    text = (ROOT / "docs" / "cli.md").read_text()
    table = text.split("## Exit statuses", 1)[1].split("\n## ", 1)[0]
    found = set()
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and re.fullmatch(r"[\d, ]+", cells[0]):
            found |= {int(n) for n in cells[0].split(",")}
    return found


def in_code() -> set[int]:
    from pdsim.cli import campaign, common, crossval
    from pdsim.signals import Terminated

    constants = {getattr(module, name) for module in (common, campaign, crossval) for name in dir(module)
                 if name.startswith("EXIT_") and isinstance(getattr(module, name), int)}
    return {0} | constants | {Terminated(s).exit_status for s in (signal.SIGTERM, signal.SIGHUP)}


def test_the_table_lists_every_status_the_commands_return_and_no_other():
    assert documented() == in_code()


def test_no_command_returns_a_bare_number_other_than_zero():
    bare = []
    for path in sorted((ROOT / "pdsim" / "cli").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            value = node.value if isinstance(node, ast.Return) else None
            if isinstance(value, ast.Constant) and isinstance(value.value, int) and value.value not in (0, False):
                bare.append(f"{path.name}:{node.lineno} returns {value.value}")
    assert bare == []
