"""Batch classification of a library of parts on local processes or a Dask cluster (``ffc batch``).

Modules: :mod:`.inputs` (which parts), :mod:`.task` (one part, in a worker), :mod:`.backends` and
:mod:`.dask_backend` (where tasks run), :mod:`.resume` (the key that lets a re-run skip done parts),
:mod:`.summary` and :mod:`.progress` (what the user sees), :mod:`.runner` (the loop).
"""

from ffc_cad.batch.backends import SCHEDULER_ENV, LocalBackend, TaskOutcome, WorkerSetup, make_backend
from ffc_cad.batch.inputs import FeatureSource, find_inputs
from ffc_cad.batch.runner import DEFAULT_TIMEOUT_S, BatchSummary, run_batch
from ffc_cad.batch.summary import PartStatus, SummaryRow

__all__ = [
    "SCHEDULER_ENV",
    "DEFAULT_TIMEOUT_S",
    "BatchSummary",
    "FeatureSource",
    "LocalBackend",
    "PartStatus",
    "SummaryRow",
    "TaskOutcome",
    "WorkerSetup",
    "find_inputs",
    "make_backend",
    "run_batch",
]
