"""The report's figures drawn while the rest of the report is computed: in worker processes forked from
this one (``workers`` > 1), or here, one after the other, at once (1).

Drawing is most of a report's time (2026-12-24, the shipped bundle on this project's 2-core machine: 9
figures, 18 files, about 6 of the 10 s of CPU; each PNG or PDF 0.2-0.5 s, matplotlib's own work), and the
figures depend on nothing but the study: forked, each worker has the study already in memory and draws
the figures it is given, while this process tests the claims, and then draws those no worker has
started. A figure a worker cannot draw is drawn again here, so that its error is raised here as it would
be without workers. The extracts a worker reads are added to this process's store
(:attr:`.study.DirectoryStore.requested`): a bundle written from the study holds them.
"""

from __future__ import annotations

import gc
import multiprocessing
import threading
from concurrent.futures import Future, ProcessPoolExecutor

_FORKED = {}
"""What a forked worker draws from: the study, set before the workers are forked."""
FAILED = "failed"


def _stores(store) -> list:
    """The store and the stores it combines (:class:`.study.CombinedStore`), in a fixed order."""
    return [store, *(s for inner in getattr(store, "stores", ()) for s in _stores(inner))]


def _requested(store) -> list[set]:
    return [set(getattr(s, "requested", ())) for s in _stores(store)]


def _study_figure(draw, name: str, out_dir, options: dict):
    return draw(name, _FORKED["study"], out_dir, **options)


def _in_worker(fn, args: tuple, skip: tuple):
    """(paths, reason it was skipped, extracts read): ``fn(*args)`` drawn in a worker."""
    try:
        return fn(*args), None, _requested(_FORKED["study"].store)
    except skip as err:
        return None, str(err), _requested(_FORKED["study"].store)
    except Exception:  # drawn again in the parent, which raises it as it would without workers
        return FAILED, None, _requested(_FORKED["study"].store)


class Drawing:
    """Figures being drawn: :meth:`draw` hands one over, :meth:`results` waits for them all.

    ``say`` is told each figure as it is drawn (from a thread of this process when there are workers)."""

    def __init__(self, study, workers: int = 1, say=None):
        # forked workers only: they start with the study in memory (where fork is missing, here, in turn)
        forks = "fork" in multiprocessing.get_all_start_methods()
        self.study, self.workers = study, max(1, int(workers)) if forks else 1
        self.say = say or (lambda text: None)
        self._pending: list[tuple[str, object, tuple, dict, tuple, Future]] = []
        self._pool = None
        self._done = 0
        self._lock = threading.Lock()

    def __enter__(self) -> "Drawing":
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=exc[0] is not None)
            self._pool = None
            _FORKED.clear()

    def draw_study(self, draw, name: str, out_dir, options: dict | None = None, skip: tuple = ()) -> None:
        """``draw(name, study, out_dir, **options)``; ``skip``: the errors that mean "not drawn", kept as the
        reason (the others are raised)."""
        if self.workers == 1:
            self.draw(name, draw, (name, self.study, out_dir), options, skip)
        else:
            self._submit(name, _study_figure, (draw, name, out_dir, dict(options or {})), skip,
                         (draw, (name, self.study, out_dir), dict(options or {})))

    def draw(self, name: str, fn, args: tuple, options: dict | None = None, skip: tuple = ()) -> None:
        """``fn(*args, **options)``, its arguments sent to a worker (small tables, not the study)."""
        if self.workers == 1:
            future = Future()
            try:
                future.set_result((fn(*args, **(options or {})), None, None))
            except skip as err:
                future.set_result((None, str(err), None))
            self._pending.append((name, fn, args, dict(options or {}), skip, future))
            self._drawn(name, future)
            return
        self._submit(name, _with_options, (fn, args, dict(options or {})), skip, (fn, args, dict(options or {})))

    def _submit(self, name, fn, args, skip, again) -> None:
        if self._pool is None:
            _preload()
            _FORKED["study"] = self.study
            # fork: the workers start with the study and the imports of this process, at no cost; frozen,
            # the objects already made are left out of the workers' garbage collections, which would
            # otherwise write to (and so copy) every page of them (30 % of a worker's page faults: 38,000 of them
            # drawing Figs. 2, 3 and 5, 27,000 frozen)
            self._pool = ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("fork"))
            gc.freeze()
            try:
                future = self._pool.submit(_in_worker, fn, args, tuple(skip))  # forks the workers
            finally:
                gc.unfreeze()
        else:
            future = self._pool.submit(_in_worker, fn, args, tuple(skip))
        self._pending.append((name, *again, tuple(skip), future))
        future.add_done_callback(lambda f: self._drawn(name, f))

    def _drawn(self, name: str, future: Future) -> None:
        if future.cancelled() or future.exception() is not None or isinstance(future.result()[0], str):
            return
        paths, reason, _ = future.result()
        with self._lock:
            self._done += 1
            self.say(f"{name}: not drawn ({reason})" if paths is None else
                     f"{name} drawn ({' and '.join(p.suffix[1:].upper() for p in paths)}; {self._done} so far)")

    def _take_back(self) -> None:
        """Draw here the figures no worker has started, the last handed over first, while the workers draw
        the others: this process has finished its own work and would only wait."""
        while self._pool is not None:
            waiting = [k for k, entry in enumerate(self._pending) if not entry[-1].done()]
            for k in reversed(waiting):
                name, fn, args, options, skip, future = self._pending[k]
                if future.cancel():  # no worker has it yet
                    here = Future()
                    try:
                        here.set_result((fn(*args, **options), None, None))
                    except skip as err:
                        here.set_result((None, str(err), None))
                    self._pending[k] = (name, fn, args, options, skip, here)
                    self._drawn(name, here)
                    break
            else:
                return

    def results(self) -> tuple[dict, dict]:
        """({name: paths} of the figures drawn, {name: why not} of those skipped), in the order handed over."""
        self._take_back()
        drawn, skipped = {}, {}
        mine = _stores(self.study.store)
        for name, fn, args, options, skip, future in self._pending:
            try:
                paths, reason, requested = future.result()
            except Exception:  # the worker died (killed, out of memory): the figure is drawn here
                paths, reason, requested = FAILED, None, None
            if requested is not None:
                for store, found in zip(mine, requested):
                    if hasattr(store, "requested"):
                        store.requested |= found
            if isinstance(paths, str) and paths == FAILED:
                try:  # raises here what the worker met
                    paths, reason = fn(*args, **options), None
                except skip as err:
                    paths, reason = None, str(err)
            if paths is None:
                skipped[name] = reason
            else:
                drawn[name] = paths
        return drawn, skipped


def _preload() -> None:
    """Import here, once, what every figure imports the first time it is drawn (the PNG and PDF backends,
    fontTools, which embeds the fonts in a PDF, and scipy.special for the pooling): else each worker imports
    them again, about 0.3 s of CPU a worker."""
    import fontTools.subset  # noqa: F401
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.backends.backend_pdf  # noqa: F401
    import scipy.special  # noqa: F401


def serialised(say):
    """``say`` behind a lock: the figures are told from a thread of their own, the steps from the main one,
    and one line must not cut into another."""
    if say is None:
        return lambda text: None
    lock = threading.Lock()

    def told(text: str) -> None:
        with lock:
            say(text)

    return told


def _with_options(fn, args: tuple, options: dict):
    return fn(*args, **options)
