"""``pdsim`` as a program freezes its objects out of the garbage collector; a caller of ``main()`` keeps
collecting what it makes."""

from __future__ import annotations

import gc

from pdsim.cli import common
from pdsim.cli import main as cli_main


def test_long_lived_does_not_freeze_a_callers_process(monkeypatch):
    frozen = []
    monkeypatch.setattr(gc, "freeze", lambda: frozen.append(True))
    monkeypatch.setattr(common, "OWN_PROCESS", False)
    common.long_lived()
    assert frozen == []


def test_the_program_freezes_before_it_exits_and_says_its_process_is_its_own(monkeypatch):
    frozen, own = [], []
    monkeypatch.setattr(gc, "freeze", lambda: frozen.append(True))
    monkeypatch.setattr(common, "OWN_PROCESS", False)
    monkeypatch.setattr(cli_main, "main", lambda: own.append(common.OWN_PROCESS) or 0)
    assert cli_main.program() == 0
    assert own == [True] and frozen == [True]
    common.long_lived()
    assert frozen == [True, True]
