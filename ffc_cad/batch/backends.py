"""Where tasks run: local worker processes or a Dask distributed cluster, behind one interface.

Both backends take a picklable module-level function and a list of picklable items, and yield a
:class:`TaskOutcome` per item as each finishes (in completion order, not item order). A
:class:`WorkerSetup` runs once in every worker process before its first task; the batch uses it to
ship the model file once per worker instead of once per task.

Fault isolation is the engine's, not ours:

- local: a ``ProcessPoolExecutor`` (spawn). At most ``workers`` tasks are submitted at a time, so
  the tasks in flight are exactly the running ones. When a worker process dies the pool breaks;
  the parts that were in flight are run again one at a time, so the one that kills its worker is
  found and reported and the others complete. A task over its time limit is reported as timed out
  and the pool is replaced (its processes are killed: a running task cannot be cancelled otherwise).
- Dask: ``dask.distributed.Client``; the scheduler re-runs the tasks of a worker that died and gives
  up on a task that killed ``distributed.scheduler.allowed-failures`` workers (``KilledWorker``).
  A task over its time limit is cancelled and its worker restarted by its nanny.
"""

from __future__ import annotations

import collections
import multiprocessing
import os
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Protocol, Sequence


__all__ = [
    "SCHEDULER_ENV",
    "TaskOutcome",
    "WorkerSetup",
    "Backend",
    "LocalBackend",
    "make_backend",
    "scheduler_address",
]

SCHEDULER_ENV = "FFC_DASK_SCHEDULER"
WORKER_DIED = "the worker process died while running it (a crash in OCCT/gmsh, out of memory, or killed)"


@dataclass
class TaskOutcome:
    """The result of one item.

    Attributes:
        index: position of the item in the list given to the backend.
        value: the function's return value (None on failure).
        error: one-line reason when it failed: its exception, a dead worker or the time limit.
        exception: the exception the function raised, when it raised one (to re-raise it).
    """

    index: int
    value: Any = None
    error: str | None = None
    exception: BaseException | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class WorkerSetup:
    """``fn(*args)`` run once in each worker process before its first task (picklable)."""

    fn: Callable[..., None]
    args: tuple = field(default_factory=tuple)


class Backend(Protocol):
    """What the batch and dataset description need from an execution engine."""

    name: str

    def run(self, fn: Callable[[Any], Any], items: Sequence[Any], timeout: float | None = None) -> Iterator[TaskOutcome]:
        """Yield one outcome per item as each finishes; ``timeout`` seconds per item (None = none)."""
        ...

    def close(self) -> None: ...


def _error_text(exc: BaseException) -> str:
    msg = " ".join(str(exc).split())
    return msg or exc.__class__.__name__


def _ready() -> None:
    """A no-op task: done once its worker process is up."""


def _run_setup(setup: WorkerSetup | None) -> None:
    from threadpoolctl import threadpool_limits

    # one BLAS/OpenMP thread per worker process, as Dask's nanny does: the parallelism is the processes,
    # and N workers x N BLAS threads oversubscribe the cores (measured: 2 workers were 1.06x 1 worker)
    threadpool_limits(limits=1)
    # likewise one feature process per part (ffc_cad.workers): the batch's parallelism is its parts
    os.environ.setdefault("FFC_WORKERS", "1")
    if setup is not None:
        setup.fn(*setup.args)


class LocalBackend:
    """Local worker processes (``ProcessPoolExecutor``, spawn).

    Args:
        workers: worker processes.
        setup: run once per worker process.
        isolate: False lets one worker run in this process (no isolation, no time limit): what
            dataset description did before, and the fastest for tests.
    """

    name = "local"

    def __init__(self, workers: int, setup: WorkerSetup | None = None, isolate: bool = True) -> None:
        self.workers = max(1, int(workers))
        self.setup = setup
        self.isolate = isolate

    def close(self) -> None:  # pools live only inside run()
        pass

    def _pool(self) -> ProcessPoolExecutor:
        # spawn, not fork: OCCT and gmsh keep global state that must not be shared with a child
        ctx = multiprocessing.get_context("spawn")
        pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx, initializer=_run_setup,
                                   initargs=(self.setup,))
        # start every worker (and its setup) before the first task: a task's time limit then counts
        # its own work, not a process start that takes seconds on a loaded machine
        for fut in [pool.submit(_ready) for _ in range(self.workers)]:
            fut.result()
        return pool

    def run(self, fn: Callable[[Any], Any], items: Sequence[Any], timeout: float | None = None) -> Iterator[TaskOutcome]:
        if not self.isolate and self.workers <= 1:
            yield from self._run_inline(fn, items)
            return
        yield from self._run_pool(fn, items, timeout)

    def _run_inline(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[TaskOutcome]:
        _run_setup(self.setup)
        for i, item in enumerate(items):
            try:
                yield TaskOutcome(i, fn(item))
            except Exception as exc:  # noqa: BLE001 - reported per item, the caller decides
                yield TaskOutcome(i, error=_error_text(exc), exception=exc)

    def _run_pool(self, fn: Callable[[Any], Any], items: Sequence[Any], timeout: float | None) -> Iterator[TaskOutcome]:
        pending = collections.deque(range(len(items)))
        suspects: collections.deque[int] = collections.deque()  # in flight when a worker died
        inflight: dict[Future, tuple[int, float]] = {}
        pool: ProcessPoolExecutor | None = None
        solo = False  # a suspect runs alone: if its worker dies, it is the culprit
        try:
            while pending or suspects or inflight:
                if pool is None:
                    pool = self._pool()
                if not inflight:
                    solo = False
                    if suspects:
                        i = suspects.popleft()
                        inflight[pool.submit(fn, items[i])] = (i, time.monotonic())
                        solo = True
                if not solo and not suspects:
                    while pending and len(inflight) < self.workers:
                        i = pending.popleft()
                        inflight[pool.submit(fn, items[i])] = (i, time.monotonic())
                wait_s = None
                if timeout is not None:
                    first = min(t0 for _, t0 in inflight.values())
                    wait_s = max(0.05, first + timeout - time.monotonic())
                done, _ = wait(list(inflight), timeout=wait_s, return_when=FIRST_COMPLETED)
                crashed: list[int] = []
                for fut in done:
                    i, _ = inflight.pop(fut)
                    exc = fut.exception()
                    if exc is None:
                        yield TaskOutcome(i, fut.result())
                    elif isinstance(exc, BrokenProcessPool):
                        crashed.append(i)
                    else:
                        yield TaskOutcome(i, error=_error_text(exc), exception=exc)
                now = time.monotonic()
                expired = [f for f, (_, t0) in inflight.items() if timeout is not None and now - t0 >= timeout]
                for fut in expired:
                    i, _ = inflight.pop(fut)
                    yield TaskOutcome(i, error=f"timed out after {timeout:g} s (the part was stopped)")
                if not (expired or crashed):
                    continue
                # the pool is gone or must go: collect what finished, then decide about the rest
                others = []
                for fut, (i, _) in inflight.items():
                    if fut.done() and fut.exception() is None:
                        yield TaskOutcome(i, fut.result())
                    else:
                        others.append(i)
                inflight.clear()
                if expired:  # the others were not at fault: back to the front of the queue
                    pending.extendleft(reversed(others + crashed))
                    _kill(pool)
                else:
                    dead = crashed + others
                    if len(dead) == 1:
                        yield TaskOutcome(dead[0], error=WORKER_DIED)
                    else:
                        suspects.extend(dead)
                    pool.shutdown(wait=True, cancel_futures=True)
                pool = None
        finally:
            if pool is not None:
                if inflight:
                    _kill(pool)
                else:
                    pool.shutdown(wait=True)


def _kill(pool: ProcessPoolExecutor) -> None:
    """Stop a pool whose tasks must not finish (Python 3.14 has ``terminate_workers`` for this)."""
    procs = list(getattr(pool, "_processes", {}).values())
    for p in procs:
        if p.is_alive():
            p.kill()
    pool.shutdown(wait=True, cancel_futures=True)


def scheduler_address(scheduler: str | None) -> str | None:
    """``scheduler``, else ``$FFC_DASK_SCHEDULER``, else None (local processes)."""
    return scheduler or os.environ.get(SCHEDULER_ENV) or None


def make_backend(workers: int | None = None, scheduler: str | None = None, setup: WorkerSetup | None = None,
                 isolate: bool = True) -> Backend:
    """A Dask backend when a scheduler address is given (or in ``FFC_DASK_SCHEDULER``), else local processes.

    Raises:
        InputError: the scheduler cannot be reached, or ``ffc-cad[cluster]`` is not installed.
    """
    address = scheduler_address(scheduler)
    if address:
        from ffc_cad.batch.dask_backend import DaskBackend

        return DaskBackend(address, setup=setup)
    from ffc_cad.pipeline import default_workers

    return LocalBackend(workers or default_workers(), setup=setup, isolate=isolate)
