"""What a worker does with one part: exactly ``ffc classify``, on bytes shipped to it.

The worker needs no shared file system: the part (and its feature map) arrive as bytes, are written
to a private temporary folder, classified by :func:`ffc_cad.api.classify` (the code path of
``ffc classify``), and the report and labeled STEP go back as bytes for the caller to write
atomically. The model arrives once per worker process (:func:`install_model`).
"""

from __future__ import annotations

import json
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ffc_cad.errors import FFCError

__all__ = ["PartJob", "PartResult", "install_model", "classify_job", "mesh_available"]

_MODELS: dict[str, Any] = {}  # model sha256 -> FeatureClassifier, per worker process
# gmsh and the OCCT reader keep one global state per process: one part at a time per process
_PROCESS_LOCK = threading.Lock()


@dataclass(frozen=True)
class PartJob:
    """One part to classify (picklable, self-contained).

    Attributes:
        name: output base name (``DIR/<name>.report.json``).
        source: the part's path as the user named it (for the report and messages).
        suffix: the part's file suffix (``.step``).
        data: the part file's bytes.
        map_source: path of its feature map, or None for automatic extraction.
        map_text: the feature map's text, or None.
        model_sha: the model's sha256 (the key of :func:`install_model`).
        model_source: what the report names as the model (``bundled`` or the model path).
        mesh: also mesh it with the feature rules (``ffc mesh``).
        key: the resume hash (see :mod:`ffc_cad.batch.resume`).
    """

    name: str
    source: str
    suffix: str
    data: bytes
    map_source: str | None
    map_text: str | None
    model_sha: str
    model_source: str | None
    mesh: bool
    key: str


@dataclass
class PartResult:
    """What comes back: the report (a dict), the output files' bytes, or the error."""

    report: dict[str, Any] | None
    files: dict[str, bytes]  # output suffix (".labeled.step") -> bytes
    error: str | None
    seconds: float


def install_model(sha: str, data: bytes) -> None:
    """Load a model file's bytes once in this process (a worker setup; model files are never pickle)."""
    if sha in _MODELS:
        return
    from ffc_cad.learning.modelio import load_model

    with tempfile.TemporaryDirectory(prefix="ffc-model-") as tmp:
        path = Path(tmp) / "model.npz"
        path.write_bytes(data)
        _MODELS[sha] = load_model(path)


def _mesher() -> Any:
    """``ffc_cad.mesh_part(part, labels, out=...)`` of ``ffc mesh`` (issue 12), or None when absent."""
    import importlib

    import ffc_cad

    fn = getattr(ffc_cad, "mesh_part", None)
    if fn is None:
        try:
            fn = importlib.import_module("ffc_cad.mesh_part")
        except ImportError:
            return None
    if not callable(fn):  # the module: its function of the same name
        fn = getattr(fn, "mesh_part", None)
    return fn if callable(fn) else None


def mesh_available() -> bool:
    """Whether this installation has ``ffc mesh`` (:func:`ffc_cad.mesh_part`)."""
    return _mesher() is not None


def _mesh(part: Path, report_path: Path, out: Path) -> None:
    _mesher()(part, report_path, out=out)


def classify_job(job: PartJob) -> PartResult:
    """Classify one part as ``ffc classify PART --features MAP|auto --report R --out S`` would.

    Bad input becomes the result's ``error`` (one line naming the user's file); it never raises.
    """
    from ffc_cad import api

    t0 = time.perf_counter()
    with _PROCESS_LOCK, tempfile.TemporaryDirectory(prefix="ffc-batch-") as tmp:
        part = Path(tmp) / f"{job.name}{job.suffix}"
        part.write_bytes(job.data)
        features: Any = "auto"
        map_path = Path(tmp) / f"{job.name}.features.json"
        if job.map_text is not None:
            map_path.write_text(job.map_text, encoding="utf-8")
            features = map_path
        step = Path(tmp) / f"{job.name}.labeled.step"

        def user_paths(text: str) -> str:  # messages name the user's files, not the worker's copies
            text = text.replace(str(part), job.source)
            return text.replace(str(map_path), job.map_source or str(map_path))

        try:
            report = api.classify(part, features, model=_MODELS[job.model_sha], out_step=step)
            files = {".labeled.step": step.read_bytes()}
            if job.mesh:
                rep_path = Path(tmp) / "report.json"
                report.write(rep_path)
                mesh_out = Path(tmp) / "mesh.msh"
                _mesh(part, rep_path, mesh_out)
                files[".msh"] = mesh_out.read_bytes()
        except FFCError as exc:
            return PartResult(None, {}, user_paths(str(exc)), time.perf_counter() - t0)
        except Exception as exc:  # noqa: BLE001 - one part's bug must not stop the batch
            msg = " ".join(str(exc).split()) or exc.__class__.__name__
            return PartResult(None, {}, f"internal error ({exc.__class__.__name__}): {user_paths(msg)}",
                              time.perf_counter() - t0)
    out = report.to_dict()
    out["part"] = job.source
    out["model"]["source"] = "bundled" if job.model_source is None else job.model_source
    out["batch"] = {"key": job.key, "features": job.map_source or "auto"}
    json.dumps(out)  # a report that cannot be serialised is a bug here, not in the caller
    return PartResult(out, files, None, time.perf_counter() - t0)
