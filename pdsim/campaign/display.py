"""The campaign's progress line: runs done of total, failures, running runs' own progress, time left.

On a terminal one line is redrawn and each finished run is printed above it;
elsewhere (logs, CI) each finished run is printed, one line each, with the
counts, and the progress line once a minute. Per-run progress comes from the ``progress.json`` the engines
update about once a second (:class:`~pdsim.campaign.execute.FileProgress`).
"""

from __future__ import annotations

import json
import sys
import time

from pdsim.progress import _clock
from pdsim.campaign.execute import Outcome
from pdsim.campaign.record import FAILED, RunRecord


def run_fraction(record: RunRecord) -> float:
    """Fraction of the run's steps done, 0 if it has not reported yet."""
    try:
        data = json.loads(record.progress_file.read_text())
        return min(1.0, max(0.0, data["done"] / data["total"]))
    except (OSError, ValueError, KeyError, TypeError, ZeroDivisionError):
        return 0.0


class CampaignDisplay:
    """Told of each started and finished run and ticked with the running ones; draws the line."""

    def __init__(self, total: int, complete: int, todo: int, labels: dict[str, str], stream=None,
                 min_interval_s: float | None = None):
        self.total = total
        self.complete = complete
        self.todo = todo
        self.labels = labels
        self.failed = 0
        self.finished_now = 0
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.min_interval_s = min_interval_s if min_interval_s is not None else (0.5 if self.tty else 60.0)
        self.start = time.monotonic()
        self._last_draw = 0.0

    def started(self, record: RunRecord) -> None:
        pass

    def finished(self, outcome: Outcome) -> None:
        self.finished_now += 1
        if outcome.status == FAILED:
            self.failed += 1
        elif outcome.status in ("complete", "skipped"):
            self.complete += 1
        label = self.labels.get(outcome.key, outcome.key)
        detail = f" in {outcome.wall_s:.1f} s" if outcome.wall_s == outcome.wall_s else ""
        if outcome.error:
            detail += f": {outcome.error.strip().splitlines()[0]}"
        host = f" on {outcome.host}" if outcome.host else ""
        self._print(f"{outcome.status:<11} {label} [{outcome.key}]{host}{detail}  ({self._counts()})")

    def tick(self, running: list[RunRecord]) -> None:
        now = time.monotonic()
        if now - (self._last_draw or self.start) < self.min_interval_s:
            return
        self._last_draw = now
        fractions = [run_fraction(r) for r in running]
        done_work = self.finished_now + sum(fractions)
        elapsed = now - self.start
        left_work = self.todo - done_work
        left = _clock(left_work * elapsed / done_work) if done_work > 0 else "--:--"
        share = (self.complete + sum(fractions)) / self.total if self.total else 1.0
        bar = "#" * int(20 * share)
        each = " ".join(f"{100 * f:.0f}%" for f in fractions[:8])
        line = (f"[{bar:<20}] {self._counts()}, {len(running)} running ({each})  "
                f"{_clock(elapsed)} elapsed, {left} left")
        self.stream.write("\r\x1b[K" + line if self.tty else line + "\n")
        self.stream.flush()

    def _counts(self) -> str:
        return f"{self.complete}/{self.total} done, {self.failed} failed"

    def _print(self, text: str) -> None:
        if self.tty:
            self.stream.write("\r\x1b[K")
        self.stream.write(text + "\n")
        self.stream.flush()
        if self.tty:
            self._last_draw = 0.0  # redraw the bar at once below the new line

    def close(self) -> None:
        if self.tty:
            self.stream.write("\r\x1b[K")
            self.stream.flush()
