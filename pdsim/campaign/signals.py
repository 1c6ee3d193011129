"""SIGTERM as an exception, so a terminated runner or worker cleans up like an interrupted one."""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager


class Terminated(BaseException):
    """SIGTERM, raised in the main thread. Not an Exception: no handler takes it for a failed run."""


def _raise(signum, frame):
    raise Terminated(f"signal {signum}")


@contextmanager
def sigterm_raises():
    """Within the body SIGTERM raises :class:`Terminated` (only possible in the main thread)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
