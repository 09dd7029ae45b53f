"""The Dask distributed backend: parts as tasks on an existing cluster (``ffc-cad[cluster]``).

The per-worker setup (the model file) travels once per worker inside a ``WorkerPlugin``: the
scheduler hands it to every worker, including workers that join or are restarted later. At most one
task per worker process is in flight, so a task's time starts when it starts running, and gmsh (one
global state per process) never runs twice at once in one worker.
"""

from __future__ import annotations

import os

import time
import uuid
from typing import Any, Callable, Iterator, Sequence

from ffc_cad.batch.backends import TaskOutcome, WorkerSetup, _error_text
from ffc_cad.errors import InputError

try:
    from distributed import Client, WorkerPlugin, wait
    from distributed.client import FutureCancelledError
    from distributed.scheduler import KilledWorker
except ImportError:  # pragma: no cover - the extra is part of the test install
    raise InputError(
        "--scheduler needs dask.distributed: pip install 'ffc-cad[cluster]'"
    ) from None

__all__ = ["DaskBackend", "SetupPlugin"]

CONNECT_TIMEOUT_S = 20


class SetupPlugin(WorkerPlugin):
    """Runs a :class:`WorkerSetup` once in each worker (its arguments are shipped once per worker)."""

    def __init__(self, setup: WorkerSetup) -> None:
        self.setup_call = setup

    def setup(self, worker: Any) -> None:
        # one feature process per part (ffc_cad.workers): the cluster's parallelism is its parts
        os.environ.setdefault("FFC_WORKERS", "1")
        self.setup_call.fn(*self.setup_call.args)


class DaskBackend:
    """Tasks on a ``dask.distributed`` cluster.

    Args:
        address: the scheduler, e.g. ``tcp://10.0.0.5:8786``.
        setup: run once on every worker (registered as a worker plugin).

    Raises:
        InputError: the scheduler cannot be reached.
    """

    name = "dask"

    def __init__(self, address: str, setup: WorkerSetup | None = None) -> None:
        self.address = address
        try:
            self.client = Client(address, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot connect to the Dask scheduler ({_error_text(exc)})", address) from None
        if setup is not None:
            name = f"ffc-setup-{uuid.uuid4().hex[:12]}"
            self.client.register_plugin(SetupPlugin(setup), name=name)
            self._plugin = name
        else:
            self._plugin = None

    def close(self) -> None:
        try:
            if self._plugin is not None:
                self.client.unregister_worker_plugin(self._plugin)
        except Exception:  # noqa: BLE001 - the cluster may be gone already; closing must not fail
            pass
        self.client.close()

    def _slots(self) -> int:
        return max(1, len(self.client.scheduler_info().get("workers", {})))

    def run(self, fn: Callable[[Any], Any], items: Sequence[Any], timeout: float | None = None) -> Iterator[TaskOutcome]:
        run_id = uuid.uuid4().hex[:8]
        next_i = 0
        inflight: dict[Any, tuple[int, float]] = {}  # future -> (index, submitted)
        try:
            while next_i < len(items) or inflight:
                slots = self._slots()
                while next_i < len(items) and len(inflight) < slots:
                    fut = self.client.submit(fn, items[next_i], key=f"ffc-{run_id}-{next_i}", pure=False)
                    inflight[fut] = (next_i, time.monotonic())
                    next_i += 1
                wait_s = None
                if timeout is not None:
                    wait_s = max(0.05, min(t0 for _, t0 in inflight.values()) + timeout - time.monotonic())
                try:
                    done = wait(list(inflight), timeout=wait_s, return_when="FIRST_COMPLETED").done
                except TimeoutError:
                    done = set()
                for fut in done:
                    i, _ = inflight.pop(fut)
                    yield self._outcome(i, fut)
                now = time.monotonic()
                expired = [f for f, (_, t0) in inflight.items() if timeout is not None and now - t0 >= timeout]
                if expired:
                    yield from self._stop(expired, inflight, timeout)
        finally:
            if inflight:
                self.client.cancel(list(inflight))

    @staticmethod
    def _outcome(i: int, fut: Any) -> TaskOutcome:
        if fut.status == "finished":
            return TaskOutcome(i, fut.result())
        try:
            exc = fut.exception()
        except FutureCancelledError:
            return TaskOutcome(i, error="the task was cancelled by the cluster")
        if isinstance(exc, KilledWorker):
            return TaskOutcome(i, error=f"{WORKERS_DIED}")
        return TaskOutcome(i, error=_error_text(exc), exception=exc)

    def _stop(self, expired: list, inflight: dict, timeout: float) -> Iterator[TaskOutcome]:
        """Cancel timed-out tasks and restart their workers (a running task cannot be interrupted)."""
        keys = {f.key for f in expired}
        workers = [w for w, ks in self.client.processing().items() if keys & set(ks)]
        self.client.cancel(expired)
        for fut in expired:
            i, _ = inflight.pop(fut)
            yield TaskOutcome(i, error=f"timed out after {timeout:g} s (the part was stopped)")
        if workers:
            try:
                self.client.restart_workers(workers, raise_for_error=False)
            except Exception:  # noqa: BLE001 - a worker without a nanny cannot be restarted; it finishes
                pass


WORKERS_DIED = ("the Dask workers running it died too often (a crash in OCCT/gmsh, out of memory, or killed; "
                "distributed.scheduler.allowed-failures)")
