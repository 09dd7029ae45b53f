"""Spawned, reused worker processes with a CPU-time budget per job and a chain of fallback attempts.

Used for everything that may hang or crash in native code (gmsh loops for ever on some B-spline
faces): the pool is pebble's ``ProcessPool`` in the ``spawn`` context (OCCT and gmsh keep global
state that must not be forked), a job attempt that runs out of time has its worker killed and
replaced, and :func:`worker_pool` kills every worker in a ``finally``, so Ctrl-C or an exception
leaves no child process.

Partial-failure semantics (:func:`run_with_fallbacks`): each job is tried with ``attempts[0]``; a job
whose attempt fails (an exception, running out of time, a crashed worker) is retried with the next
attempt, within one budget per job; a job whose every attempt failed, or that raised
:class:`FinalError`, is returned as a failed :class:`JobOutcome` with the reasons. Other jobs are not
affected. Results come back in job order and do not depend on the number of workers.

Why the budget is CPU time: which attempt meshes a feature decides its mesh and so its descriptors.
With a wall-clock budget, a feature that meshes in 27 s on an idle machine fell back to the next
mesher when the machine was busy, and the same part got other descriptors. An attempt's CPU time is
what its work costs whatever else runs, so the kernel stops it (``RLIMIT_CPU``, SIGXCPU) when it has
used its share. A wall-clock timeout of [WALL_PER_CPU] times the share stays as the safety net for an
attempt that waits without computing; where ``RLIMIT_CPU`` does not exist (Windows) the wall-clock
share is the budget, as before.
"""

from __future__ import annotations

import atexit
import math
import multiprocessing
import multiprocessing.util
import os
import signal
import threading
import time
from collections.abc import Callable, Hashable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from multiprocessing import spawn as _spawn

from pebble import ProcessExpired, ProcessPool
from pebble.pool import process as _pebble_process

try:
    import resource
except ImportError:  # Windows: no CPU-time limit, the wall clock is the budget
    resource = None  # type: ignore[assignment]

__all__ = ["FinalError", "JobOutcome", "default_workers", "job_budget_s", "worker_pool", "shared_pool",
           "start_shared_pool", "stop_shared_pool", "run_with_fallbacks"]

#: 4 attempts of 60 s each. The slowest feature of the bundled model's training set (a generated bump,
#: benchmarks/data/slow_bump.brep) takes 28.6-31 s of CPU time in gmsh Frontal-Delaunay from run to
#: run (benchmarks/load_invariance.py); with 30 s shares it was meshed by Frontal-Delaunay in one run
#: and by Delaunay in the next, so the first attempt's share is kept well clear of it
_DEFAULT_BUDGET_S = 240.0
#: wall-clock safety net of an attempt, in multiples of its CPU-time share (a busy machine slows an
#: attempt down by the number of processes per core; an attempt that sleeps or waits is still stopped)
WALL_PER_CPU = 4.0
#: the signal the kernel kills a process with at its CPU-time limit (None where there is none)
_SIGXCPU = getattr(signal, "SIGXCPU", None) if resource is not None else None


class FinalError(Exception):
    """Raised by a job function for a failure that another attempt cannot fix (e.g. a too-small mesh)."""


@dataclass
class JobOutcome:
    """What became of one job.

    Attributes:
        value: the job function's return value (None when it failed).
        error: None on success, else one line: the last reason (all reasons in ``failures``).
        attempt: the attempt that succeeded (None when failed).
        failures: ``(attempt, reason)`` of every failed attempt, in order.
        seconds: wall time of the job's attempts in the workers (time queued for a worker not counted).
        cpu_seconds: CPU time of its attempts (what the budget counts; a stopped attempt counts its share).
    """

    value: Any = None
    error: str | None = None
    attempt: Hashable | None = None
    failures: list[tuple[Hashable, str]] = field(default_factory=list)
    seconds: float = 0.0
    cpu_seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.error is None


def default_workers() -> int:
    """Worker processes: ``FFC_WORKERS`` or the CPU count."""
    env = os.environ.get("FFC_WORKERS")
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            pass
    return max(1, os.cpu_count() or 1)


def job_budget_s() -> float:
    """CPU seconds one job may take over all its attempts: ``FFC_MESH_TIMEOUT`` or 240."""
    try:
        return max(1.0, float(os.environ.get("FFC_MESH_TIMEOUT", _DEFAULT_BUDGET_S)))
    except ValueError:
        return _DEFAULT_BUDGET_S


def _skip_main_in_workers(get_preparation_data: Callable[[str], dict]) -> Callable[[str], dict]:
    """Spawned pool workers do not re-run the caller's ``__main__``.

    ``spawn`` imports the parent's main module in every child, so a user's script without an
    ``if __name__ == "__main__"`` guard (the API's examples) would classify again in each worker and
    fail. Job functions live in importable modules, never in ``__main__``, so workers do not need it.
    """
    def prepare(name: str) -> dict:
        data = get_preparation_data(name)
        if name == _pebble_process.WORKERS_NAME:
            data.pop("init_main_from_name", None)
            data.pop("init_main_from_path", None)
        return data

    prepare.ffc_skips_main = True  # type: ignore[attr-defined]
    return prepare


if not getattr(_spawn.get_preparation_data, "ffc_skips_main", False):
    _spawn.get_preparation_data = _skip_main_in_workers(_spawn.get_preparation_data)


def _noop() -> None:
    return None


@contextmanager
def worker_pool(workers: int | None = None, initializer: Callable[[], None] | None = None) -> Iterator[ProcessPool]:
    """A pool of ``workers`` spawned processes (default :func:`default_workers`), killed on exit.

    The workers start at once (each runs ``initializer``, e.g. heavy imports) while the caller goes on.
    On leaving the block, normally or by an exception (``KeyboardInterrupt`` included), every worker
    is terminated (SIGTERM, then SIGKILL) and joined.
    """
    pool = ProcessPool(max_workers=max(1, workers or default_workers()), initializer=initializer,
                       context=multiprocessing.get_context("spawn"))
    try:
        pool.schedule(_noop)  # starts the workers now
        yield pool
    finally:
        pool.stop()
        pool.join()


class _AttemptFailed(Exception):
    """An attempt's failure as it crosses the process boundary: (reason, wall s, CPU s, final)."""


def _limit_cpu(seconds: float) -> tuple[int, int] | None:
    """In the worker: have the kernel stop this process when it has used ``seconds`` more CPU time.

    Returns the previous limits (for :func:`_unlimit_cpu`), None where there is no such limit.
    """
    if resource is None:
        return None
    old = resource.getrlimit(resource.RLIMIT_CPU)
    soft = math.ceil(time.process_time() + seconds)  # the limit counts the process's whole CPU time
    if old[1] != resource.RLIM_INFINITY:
        soft = min(soft, old[1])
    core = resource.getrlimit(resource.RLIMIT_CORE)
    if core[0] != 0:  # SIGXCPU dumps core by default: a stopped mesher must leave no core file behind
        resource.setrlimit(resource.RLIMIT_CORE, (0, core[1]))
    resource.setrlimit(resource.RLIMIT_CPU, (soft, old[1]))
    return old


def _unlimit_cpu(old: tuple[int, int] | None) -> None:
    if old is not None and resource is not None:
        resource.setrlimit(resource.RLIMIT_CPU, old)


def _timed(fn: Callable[[Any, Hashable], Any], job: Any, attempt: Hashable, cpu_s: float) -> tuple[Any, float, float]:
    """Runs in the worker with ``cpu_s`` CPU seconds: ``fn``'s value, its wall and CPU seconds; failures
    as :class:`_AttemptFailed`."""
    t0, c0 = time.monotonic(), time.process_time()
    old = _limit_cpu(cpu_s)
    try:
        value = fn(job, attempt)
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which falls back
        reason = " ".join(str(exc).split()) or exc.__class__.__name__
        raise _AttemptFailed(reason, time.monotonic() - t0, time.process_time() - c0,
                             isinstance(exc, FinalError)) from None
    finally:
        _unlimit_cpu(old)
    return value, time.monotonic() - t0, time.process_time() - c0


_SHARED: dict[str, Any] = {"pool": None, "key": None}
_SHARED_LOCK = threading.Lock()


def stop_shared_pool() -> None:
    """Terminate the workers of :func:`shared_pool` (also run at interpreter exit)."""
    pool, _SHARED["pool"], _SHARED["key"] = _SHARED["pool"], None, None
    if pool is not None:
        pool.stop()
        pool.join()


atexit.register(stop_shared_pool)
# atexit does not run in a multiprocessing child (e.g. an ``ffc batch`` worker), whose exit joins its
# children first: a multiprocessing finalizer stops the workers before that join, or the exit waits for ever
multiprocessing.util.Finalize(None, stop_shared_pool, exitpriority=100)


def start_shared_pool(workers: int | None = None, initializer: Callable[[], None] | None = None) -> ProcessPool:
    """Start (or keep) the workers of :func:`shared_pool` now, so that they import while the caller
    reads its model and part; returns the pool."""
    key = (max(1, workers or default_workers()), initializer)
    with _SHARED_LOCK:
        if _SHARED["key"] != key:
            stop_shared_pool()
            pool = ProcessPool(max_workers=key[0], initializer=initializer,
                               context=multiprocessing.get_context("spawn"))
            pool.schedule(_noop)
            _SHARED["pool"], _SHARED["key"] = pool, key
        return _SHARED["pool"]


@contextmanager
def shared_pool(workers: int | None = None, initializer: Callable[[], None] | None = None) -> Iterator[ProcessPool]:
    """Like :func:`worker_pool`, but the workers are kept for the next call in this process.

    Spawning a worker and importing OCP, gmsh and scikit-learn costs about a second, so one-part calls
    (``ffc_cad.classify`` in a loop, evaluation part by part) reuse the same workers. Leaving the block
    by an exception (``KeyboardInterrupt`` included) kills them; otherwise they wait, idle, until the
    next call or the end of the interpreter. Not for concurrent use from several threads.
    """
    pool = start_shared_pool(workers, initializer)
    try:
        yield pool
    except BaseException:
        stop_shared_pool()
        raise


def _reason(exc: BaseException, cpu_s: float, wall_s: float) -> tuple[str, float, float, bool]:
    """(reason, wall seconds, CPU seconds, final) of a failed attempt that had ``cpu_s`` CPU seconds
    and ``wall_s`` seconds of wall clock."""
    if isinstance(exc, _AttemptFailed):
        reason, wall, cpu, final = exc.args
        return str(reason), float(wall), float(cpu), bool(final)
    if isinstance(exc, TimeoutError):
        if _SIGXCPU is None:
            return f"did not finish within {wall_s:.1f} s", wall_s, cpu_s, False
        return f"did not finish within {wall_s:.1f} s of wall clock (waiting, not computing)", wall_s, cpu_s, False
    if isinstance(exc, ProcessExpired):
        if _SIGXCPU is not None and exc.exitcode == -int(_SIGXCPU):
            return f"did not finish within {cpu_s:.1f} s of CPU time", cpu_s, cpu_s, False  # ran at least that long
        return f"worker process died (exit code {exc.exitcode})", 0.0, 0.0, False
    return " ".join(str(exc).split()) or exc.__class__.__name__, 0.0, 0.0, False


def run_with_fallbacks(
    pool: ProcessPool,
    fn: Callable[[Any, Hashable], Any],
    jobs: Sequence[Any],
    attempts: Sequence[Hashable],
    budget_s: float | None = None,
    on_done: Callable[[int, JobOutcome], None] | None = None,
) -> list[JobOutcome]:
    """Run ``fn(job, attempt)`` in the pool for every job, falling back along ``attempts``.

    Each attempt of a job gets an equal share of what is left of its CPU-time budget (4 attempts,
    240 s: 60 s each; a quick failure leaves more to the next ones); when it has used it, its worker is
    killed and the next attempt starts. The wall clock stops an attempt only at [WALL_PER_CPU] times
    its share (see the module docstring), so a busy machine does not change which attempt succeeds.

    Args:
        pool: from :func:`worker_pool`.
        fn: a module-level function of an importable module (not ``__main__``); raise
            :class:`FinalError` to stop a job's chain.
        jobs: picklable job descriptions.
        attempts: picklable attempt names (e.g. meshing strategies), first choice first.
        budget_s: CPU seconds per job over all its attempts (default :func:`job_budget_s`).
        on_done: called as ``on_done(job index, outcome)`` when a job is finished.

    Returns:
        one :class:`JobOutcome` per job, in job order.
    """
    if not attempts:
        raise ValueError("at least one attempt is needed")
    budget = float(budget_s if budget_s is not None else job_budget_s())
    outcomes = [JobOutcome() for _ in jobs]
    running: dict[Future, tuple[int, int, float, float]] = {}

    def submit(i: int, a: int) -> None:
        # an equal share of what is left: the last fallback (BRepMesh + remeshing, slow but sure) must
        # keep a real share. pebble's timeout runs from the attempt's start in a worker, so time spent
        # queueing for a worker is free.
        cpu = max((budget - outcomes[i].cpu_seconds) / (len(attempts) - a), 0.1)
        wall = cpu * WALL_PER_CPU if _SIGXCPU is not None else cpu
        running[pool.schedule(_timed, args=(fn, jobs[i], attempts[a], cpu), timeout=wall)] = (i, a, cpu, wall)

    for i in range(len(jobs)):
        submit(i, 0)
    while running:
        done, _ = wait(list(running), return_when=FIRST_COMPLETED)
        for fut in sorted(done, key=lambda f: running[f][0]):
            i, a, cpu, wall = running.pop(fut)
            out = outcomes[i]
            try:
                out.value, seconds, cpu_seconds = fut.result()
                out.attempt = attempts[a]
                out.seconds += seconds
                out.cpu_seconds += cpu_seconds
            except Exception as exc:  # noqa: BLE001 - any failure of an attempt falls back to the next
                reason, seconds, cpu_seconds, final = _reason(exc, cpu, wall)
                out.failures.append((attempts[a], reason))
                out.seconds += seconds
                out.cpu_seconds += cpu_seconds
                if not final and a + 1 < len(attempts):
                    submit(i, a + 1)
                    continue
                out.error = reason
            if on_done is not None:
                on_done(i, out)
    return outcomes
