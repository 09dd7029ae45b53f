"""``ffc batch``: classify a library of parts, resumably, on local processes or a Dask cluster."""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ffc_cad.batch.backends import WorkerSetup, make_backend
from ffc_cad.batch.inputs import BatchInput, FeatureSource, find_inputs
from ffc_cad.batch.progress import BatchProgress
from ffc_cad.batch.resume import done_report, job_key, sha256
from ffc_cad.batch.summary import Journal, PartStatus, SummaryRow, write_summary
from ffc_cad.batch.task import PartJob, PartResult, classify_job, install_model, mesh_available
from ffc_cad.errors import InputError
from ffc_cad.fileio import atomic_write_bytes, atomic_write_text, prepare_output_dir

__all__ = ["DEFAULT_TIMEOUT_S", "BatchSummary", "run_batch"]

DEFAULT_TIMEOUT_S = 600.0
REPORT_SUFFIX = ".report.json"
STEP_SUFFIX = ".labeled.step"
MESH_SUFFIX = ".msh"


@dataclass
class BatchSummary:
    """What a batch did: one row per part in input order, and where the summary files are."""

    rows: list[SummaryRow]
    summary_jsonl: Path
    summary_csv: Path
    seconds: float
    backend: str

    def count(self, status: PartStatus) -> int:
        return sum(r.status is status for r in self.rows)

    @property
    def failed(self) -> int:
        return self.count(PartStatus.FAILED)

    @property
    def n_features(self) -> int:
        """Features classified in this run (not counting skipped parts)."""
        return sum(r.n_features for r in self.rows if r.status is PartStatus.OK)


class _Jobs(Sequence):
    """The jobs, read from disk only when a backend submits one (memory stays bounded)."""

    def __init__(self, make: Callable[[BatchInput], PartJob], inputs: list[BatchInput]) -> None:
        self._make, self._inputs = make, inputs

    def __len__(self) -> int:
        return len(self._inputs)

    def __getitem__(self, i):  # type: ignore[override]
        return self._make(self._inputs[i])


def run_batch(
    source: str | Path,
    out_dir: str | Path,
    *,
    features: FeatureSource | str = FeatureSource.MAP_OR_AUTO,
    model: str | Path | None = None,
    mesh: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    timeout: float | None = DEFAULT_TIMEOUT_S,
    progress: bool = True,
    task: Callable[[PartJob], PartResult] = classify_job,
) -> BatchSummary:
    """Classify every part of a folder or list file into ``out_dir``.

    Per part it writes ``<name>.report.json`` (``ffc-report/1`` plus a ``batch`` block with the
    resume key) and ``<name>.labeled.step``, exactly as ``ffc classify`` would; then
    ``summary.jsonl`` and ``summary.csv``. Parts whose report carries the same key (same input, map,
    model, parameters) are skipped. A bad part, a dead worker or a part over ``timeout`` seconds is
    that part's error; the batch goes on.

    Args:
        source: a folder of ``.step/.stp/.brep`` files or a text file listing them.
        out_dir: output folder (created).
        features: where features come from (:class:`FeatureSource`).
        model: model file (default: the bundled one).
        mesh: also write ``<name>.msh`` with the feature meshing rules (needs ``ffc mesh``).
        workers: local worker processes (default ``FFC_WORKERS`` or the CPU count).
        scheduler: Dask scheduler address (default ``$FFC_DASK_SCHEDULER``; none = local processes).
        timeout: seconds per part (None = no limit).
        progress: show progress on stderr.
        task: the per-part function (tests replace it to stand in for a hung part).

    Raises:
        InputError, ModelError, OutputError: no parts, bad model, unusable output folder, no scheduler.
    """
    from ffc_cad import api

    t_start = time.monotonic()
    features = FeatureSource(features)
    out = Path(out_dir)
    inputs = find_inputs(source, features)
    if mesh and not mesh_available():
        raise InputError("--mesh needs `ffc mesh` (ffc_cad.mesh_part), which this installation does not have")
    model_path = Path(model) if model is not None else api.default_model_path()
    clf = api.load_model(model)  # a bad model fails here, before any part
    model_bytes = model_path.read_bytes()
    model_sha = sha256(model_bytes)
    params = api.model_params(clf).to_dict()
    prepare_output_dir(out)

    def outputs(name: str) -> list[Path]:
        return [out / f"{name}{STEP_SUFFIX}"] + ([out / f"{name}{MESH_SUFFIX}"] if mesh else [])

    def make_job(inp: BatchInput) -> PartJob:
        data = inp.path.read_bytes()
        map_text = None
        if inp.map_path is not None:
            try:
                map_text = inp.map_path.read_text(encoding="utf-8")
            except FileNotFoundError:
                raise InputError("feature map not found", inp.map_path) from None
        key = job_key(sha256(data), None if map_text is None else sha256(map_text.encode()), model_sha, params, mesh)
        return PartJob(inp.name, str(inp.path), inp.path.suffix, data,
                       None if inp.map_path is None else str(inp.map_path), map_text, model_sha,
                       None if model is None else str(model), mesh, key)

    rows: dict[int, SummaryRow] = {}
    todo: list[int] = []
    for i, inp in enumerate(inputs):
        report_path = out / f"{inp.name}{REPORT_SUFFIX}"
        try:
            key = make_job(inp).key
        except (OSError, InputError) as exc:
            rows[i] = SummaryRow(str(inp.path), PartStatus.FAILED, error=_read_error(inp, exc))
            continue
        done = done_report(report_path, key, outputs(inp.name))
        if done is not None:
            rows[i] = SummaryRow.from_report(str(inp.path), PartStatus.SKIPPED, done, 0.0, report_path)
        else:
            todo.append(i)

    # largest file first (longest-processing-time order): a big part started last would run alone
    # on one worker while the others idle; rows and summary stay in input order
    todo.sort(key=lambda i: -_size(inputs[i].path))
    bar = BatchProgress(len(inputs), skipped=len(inputs) - len(todo), enabled=progress)
    journal = Journal(out)
    for i in sorted(rows):
        journal.add(rows[i])
    backend = make_backend(workers, scheduler, setup=WorkerSetup(install_model, (model_sha, model_bytes)))
    finished = False
    runs = None
    try:
        todo_inputs = [inputs[i] for i in todo]
        runs = backend.run(task, _Jobs(make_job, todo_inputs), timeout=timeout)
        for outcome in runs:
            i = todo[outcome.index]
            inp = inputs[i]
            res: PartResult | None = outcome.value
            if outcome.ok and res is not None and res.error is None and res.report is not None:
                rows[i] = _write_outputs(out, inp, res)
            else:
                err = outcome.error if not outcome.ok else (res.error if res is not None else "no result")
                seconds = res.seconds if res is not None else 0.0
                rows[i] = SummaryRow(str(inp.path), PartStatus.FAILED, seconds=seconds,
                                     error=err if err.startswith(str(inp.path)) else f"{inp.path}: {err}")
            journal.add(rows[i])
            bar.part_done(inp.name, rows[i].status.value)
        finished = True
    finally:
        if runs is not None:
            runs.close()  # stops what is still in flight (interrupt, error)
        backend.close()
        bar.close()
        journal.close(remove=finished)
    ordered = [rows[i] for i in range(len(inputs))]
    jsonl, csv_path = write_summary(out, ordered)
    return BatchSummary(ordered, jsonl, csv_path, time.monotonic() - t_start, backend.name)


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except OSError:
        return 0


def _read_error(inp: BatchInput, exc: BaseException) -> str:
    if isinstance(exc, InputError):
        return str(exc)
    return f"{inp.path}: cannot read the part ({exc.__class__.__name__}: {getattr(exc, 'strerror', '') or exc})"


def _write_outputs(out: Path, inp: BatchInput, res: PartResult) -> SummaryRow:
    """Outputs first, the report last: a report on disk means its outputs are whole (resume relies on it)."""
    report: dict[str, Any] = dict(res.report or {})
    for suffix, data in res.files.items():
        atomic_write_bytes(out / f"{inp.name}{suffix}", data)
    report["labeled_step"] = str(out / f"{inp.name}{STEP_SUFFIX}")
    report_path = out / f"{inp.name}{REPORT_SUFFIX}"
    atomic_write_text(report_path, json.dumps(report, indent=2) + "\n")
    return SummaryRow.from_report(str(inp.path), PartStatus.OK, report, res.seconds, report_path)
