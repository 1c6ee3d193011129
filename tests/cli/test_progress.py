"""A command's steps told as they start (pdsim.progress.Steps): a step that goes on longer than the quiet
limit is told again, and again, until the next line; lines that only report do not start a step; and a
process forked while the reminders run is not left holding their lock."""

from __future__ import annotations

import os
import threading
import time

from pdsim.progress import Steps


def test_a_long_step_is_told_again_until_the_next_line():
    said = []
    with Steps(said.append, quiet_s=0.1) as steps:
        steps("reading")
        time.sleep(0.45)
        steps("drawing")
    assert said[0] == "reading" and said[-1] == "drawing"
    reminders = said[1:-1]
    assert 1 <= len(reminders) <= 6 and all(r.startswith("reading … ") and r.endswith(" s so far") for r in reminders)


def test_a_quick_step_is_told_once_and_a_report_line_keeps_the_step():
    said = []
    with Steps(said.append, quiet_s=1.0) as steps:
        steps("testing the claims")
        for k in range(4):
            time.sleep(0.1)
            steps(f"fig{k} drawn", step=False)  # each line resets the quiet time
        time.sleep(1.4)
    assert said[:5] == ["testing the claims", "fig0 drawn", "fig1 drawn", "fig2 drawn", "fig3 drawn"]
    assert said[5].startswith("testing the claims … ")  # the step the figures were drawn in


def test_heard_counts_as_a_line():
    said = []
    with Steps(said.append, quiet_s=1.0) as steps:
        steps("harmonic balance")
        for _ in range(8):
            time.sleep(0.2)
            steps.heard()
    assert said == ["harmonic balance"]


def test_a_fork_while_reminders_run_leaves_the_child_free_to_tell():
    said = []
    with Steps(said.append, quiet_s=0.01) as steps:  # the reminder thread writes all the time
        steps("busy")
        for _ in range(20):
            pid = os.fork()
            if pid == 0:  # the child must be able to take the lock at once
                os._exit(0 if steps._lock.acquire(timeout=2) else 1)
            _, status = os.waitpid(pid, 0)
            assert os.waitstatus_to_exitcode(status) == 0
    assert not any(t.name == "pdsim-steps" for t in threading.enumerate())
