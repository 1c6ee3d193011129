"""A progress line for long runs: simulated time done of total, rate, time left.

Fed with (steps done, steps in all, wall seconds) by an engine. On a
terminal it redraws one line; elsewhere (logs, CI) it prints a line every 10 %.
:class:`Count` counts like items; :class:`Steps` tells a command's steps, and that a long one goes on.
"""

from __future__ import annotations

import os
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


_LIVE_STEPS = []
"""The :class:`Steps` whose reminder threads run: their locks are held across a fork (below), so that a
child is never forked while a reminder writes (it would inherit the stream's lock held)."""


def _before_fork() -> None:
    for steps in list(_LIVE_STEPS):
        steps._lock.acquire()


def _after_fork() -> None:
    for steps in list(_LIVE_STEPS):
        steps._lock.release()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(before=_before_fork, after_in_parent=_after_fork, after_in_child=_after_fork)


class Steps:
    """The steps of a command told as each starts (``say(text)``), and, when one goes on for longer than
    ``quiet_s`` without another line, told again that it is still going, every ``quiet_s``: on a busy
    machine a step of one second takes three, and the command is never silent for longer than that.

    Callable with a step's text; a context manager (its reminder thread stops at the end). Lines may come
    from several threads (a worker's figure told by the thread that waits for it): they are told one at a
    time."""

    def __init__(self, say, quiet_s: float = 2.0):
        import threading

        self._say, self.quiet_s = say, quiet_s
        self._lock = threading.Lock()
        self._step, self._started = "", time.monotonic()
        self._last = self._started
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._remind, name="pdsim-steps", daemon=True)

    def __enter__(self) -> "Steps":
        _LIVE_STEPS.append(self)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()
        _LIVE_STEPS.remove(self)

    def __call__(self, text: str, step: bool = True) -> None:
        """Tell ``text``; ``step``: it starts a step (a line that only reports, such as a figure drawn while
        the step goes on, is ``step=False``)."""
        with self._lock:
            now = time.monotonic()
            if step:
                self._step, self._started = text, now
            self._last = now
            self._say(text)

    def heard(self) -> None:
        """Something else just told the user how the step goes (a count of frames, of frequencies)."""
        with self._lock:
            self._last = time.monotonic()

    def _remind(self) -> None:
        while not self._stop.wait(min(0.25, self.quiet_s / 4)):
            with self._lock:
                now = time.monotonic()
                if self._step and now - self._last >= self.quiet_s:
                    self._last = now
                    self._say(f"{self._step} … {now - self._started:.0f} s so far")
