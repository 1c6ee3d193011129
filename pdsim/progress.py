"""A progress line for long runs: simulated time done of total, rate, time left.

Fed with (steps done, steps in all, wall seconds) by an engine. On a
terminal it redraws one line; elsewhere (logs, CI) it prints a line every 10 %.
"""

from __future__ import annotations

import sys
import time


def _clock(seconds: float) -> str:
    seconds = max(0, int(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h:d}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


class Progress:
    """Callable progress reporter for one run of ``total_steps`` steps of ``dt_s``."""

    def __init__(self, label: str, dt_s: float, stream=None, min_interval_s: float = 0.5):
        self.label = label
        self.dt_s = dt_s
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.min_interval_s = min_interval_s
        self._last_draw = 0.0
        self._last_decile = -1

    def __call__(self, done: int, total: int, elapsed_s: float) -> None:
        fraction = min(1.0, done / total) if total else 1.0
        now = time.monotonic()
        if self.tty:
            if now - self._last_draw < self.min_interval_s and fraction < 1.0:
                return
        else:
            decile = int(fraction * 10)
            if decile == self._last_decile:
                return
            self._last_decile = decile
        self._last_draw = now
        rate = done / elapsed_s if elapsed_s > 0 else 0.0
        left = (total - done) / rate if rate > 0 else float("nan")
        bar = "#" * int(20 * fraction)
        text = (
            f"{self.label} [{bar:<20}] {100 * fraction:5.1f}%  sim {done * self.dt_s:.4g}/{total * self.dt_s:.4g} s  "
            f"{rate:,.0f} steps/s  {_clock(elapsed_s)} elapsed, {_clock(left) if left == left else '--:--'} left"
        )
        if self.tty:
            self.stream.write("\r" + text + ("\n" if fraction >= 1.0 else ""))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty and self._last_draw:
            self.stream.write("\n")
            self.stream.flush()


class Count:
    """Progress of ``total`` like items (frames written, frames drawn): called with (done, total).

    On a terminal it redraws one line; elsewhere it prints a line every 10 %.
    """

    def __init__(self, label: str, unit: str, stream=None):
        self.label, self.unit = label, unit
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self._last_decile = -1

    def __call__(self, done: int, total: int) -> None:
        decile = 10 if total <= 0 else int(10 * done / total)
        if not self.tty and decile == self._last_decile:
            return
        self._last_decile = decile
        text = f"{self.label}: {done} of {total} {self.unit}"
        end = "\n" if (not self.tty or done >= total) else ""
        self.stream.write(("\r" if self.tty else "") + text + end)
        self.stream.flush()
