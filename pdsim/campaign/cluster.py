"""The dask executor: the same runs as tasks on an existing ``dask.distributed`` scheduler.

Each task is :func:`~pdsim.campaign.execute.execute_run` on a run directory
the runner prepared, so the workers must see the campaign's output directory
at the same path (a shared file system on a cluster) and have the same pdsim,
templates and engine installed; a worker whose templates or engine version
give another key refuses the run. The run's lock (flock) keeps two tasks or
two runners from running the same run at once.

Interrupting the runner cancels the tasks that have not started; a task
already running on a worker cannot be stopped from here (dask runs it in a
thread) and finishes and records its run, which the next ``campaign run``
then finds complete.
"""

from __future__ import annotations

import time
import uuid

from pdsim.errors import PdsimError
from pdsim.campaign.execute import Outcome, execute_run
from pdsim.campaign.local import record_crash
from pdsim.campaign.record import COMPLETE, FAILED, RunRecord, inspect

POLL_S = 0.5
CONNECT_TIMEOUT_S = 30


class SchedulerUnreachable(PdsimError):
    pass


def run_dask(records: list[RunRecord], command: dict, events, scheduler: str,
             connect_timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    from distributed import Client, as_completed

    try:
        client = Client(scheduler, timeout=connect_timeout_s)
    except (OSError, TimeoutError, ValueError, TypeError) as err:  # ValueError: not an address
        raise SchedulerUnreachable(f"cannot reach the dask scheduler at {scheduler!r}: {err}") from err
    with client:
        # A fresh token per campaign invocation: dask would otherwise hand back a cached
        # result of a task with the same key from an earlier invocation.
        token = uuid.uuid4().hex[:8]
        futures = {}
        for record in records:
            future = client.submit(execute_run, str(record.path), command, key=f"pdsim-{record.key}-{token}",
                                   pure=False, retries=0)
            futures[future] = record
            events.started(record)
        done = as_completed(list(futures))
        running = set(futures)
        try:
            while not done.is_empty():
                for future in done.next_batch(block=False) if done.has_ready() else []:
                    running.discard(future)
                    events.finished(_outcome(futures[future], future))
                events.tick([futures[f] for f in running])
                time.sleep(POLL_S)
        except BaseException:
            client.cancel(list(running))
            raise


def _outcome(record: RunRecord, future) -> Outcome:
    if future.status == "finished":
        return future.result()
    # The task is lost or failed (a worker or its nanny died, or pdsim is missing on it): the run's
    # own record decides. A run that finished before its worker went keeps its result; otherwise
    # it is the infrastructure's failure, recorded as the run's (execute_run never raises for one).
    inspection = inspect(record)
    if inspection.status == COMPLETE:
        prov = inspection.provenance or {}
        return Outcome(record.key, COMPLETE, wall_s=prov.get("wall_s", float("nan")), host=prov.get("host", ""))
    if future.status == "error":
        err = future.exception()
        error = f"dask task failed: {type(err).__name__}: {err}"
    else:
        error = f"dask task {future.status}"
    return Outcome(record.key, FAILED, record_crash(record, error, ""))
