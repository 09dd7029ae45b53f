"""Model files: a ZIP (``.npz``-compatible) of ``model.json`` and ``.npy`` arrays. Never pickle.

Members:
    ``model.json``: ``{"format": "ffc-model", "schema_version": 3, "created_with": {...},
    "params": {every field of Params, once}, "classes": [...], "n_train": n,
    "training": {"feature_ids": [...], "metadata": {...}}}``
    ``codebook.npy``: (n_words, d_pfh) float64; ``vectors.npy``: (n, d) float64 combined vectors;
    ``labels.npy``: (n,) int64 indices into ``classes``.

Schema 3 added the casting-engineer block and the learner (``casting_weight``, ``classifier`` and
its hyper-parameters in ``params``); a schema-2 file is read with ``casting_weight`` 0 and the k-NN
vote, which is what it meant. A learner other than the k-NN is not stored: it is fitted again on
the stored vectors with the stored parameters and fixed random state
(:mod:`ffc_cad.learning.learners`).

The parameters are validated on reading (:class:`ffc_cad.params.Params`), and the arrays must fit
them: a model file with ``th_sign: "bogus"`` or a codebook of the wrong size is refused.

Reading uses :mod:`zipfile` and ``np.load(allow_pickle=False)``: a stranger's model file cannot run
code. Every problem raises :class:`ffc_cad.errors.ModelError` naming the file.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import sklearn

from ffc_cad.errors import ModelError
from ffc_cad.fileio import atomic_output
from ffc_cad.learning.bof import BagOfFeatures
from ffc_cad.learning.classifier import FeatureClassifier
from ffc_cad.params import Params

__all__ = ["FORMAT", "SCHEMA_VERSION", "READABLE_SCHEMAS", "save_model", "load_model"]

FORMAT = "ffc-model"
SCHEMA_VERSION = 3
#: schema versions this code reads
READABLE_SCHEMAS = (2, 3)
#: what a schema-2 file meant by the fields schema 3 added
_SCHEMA2_MEANT = {"casting_weight": 0.0, "classifier": "knn"}
#: what any file meant by a field it does not hold (added within schema 3): models trained before
#: Params.up_switch took a feature's up from the plain normal sum, and those trained before
#: Params.casting_reach cast their thickness rays th_max_mm far; both must be applied so whatever the
#: defaults become
_ABSENT_MEANT = {"up_switch": 0.25, "casting_reach": 0.0}
_ARRAYS = ("codebook", "vectors", "labels")
_NPY_MAGIC = b"\x93NUMPY"


def _version() -> str:
    try:
        import ffc_cad

        return str(getattr(ffc_cad, "__version__", "unknown"))
    except Exception:  # pragma: no cover - the package is always importable here
        return "unknown"


def _npy_bytes(arr: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    return buf.getvalue()


def save_model(clf: FeatureClassifier, path: str | Path) -> None:
    """Write a fitted classifier atomically.

    Args:
        clf: a classifier fitted with :meth:`FeatureClassifier.fit` (it needs the codebook).
        path: target file (``.npz`` suggested).

    Raises:
        ValueError: the classifier is not fitted with a codebook.
        ffc_cad.errors.OutputError: the path cannot be written.
    """
    if not hasattr(clf, "bof_") or not hasattr(clf, "vectors_"):
        raise ValueError("only a classifier fitted on descriptors (with a codebook) can be saved")
    meta: dict[str, Any] = {
        "format": FORMAT,
        "schema_version": SCHEMA_VERSION,
        "created_with": {"ffc_cad": _version(), "numpy": np.__version__, "scikit-learn": sklearn.__version__},
        "params": clf.params_.to_dict(),
        "classes": [str(c) for c in clf.classes_],
        "n_train": int(len(clf.vectors_)),
        "training": {"feature_ids": list(clf.feature_ids_), "metadata": clf.metadata_},
    }
    arrays = {"codebook": np.asarray(clf.bof_.codebook_, np.float64), "vectors": np.asarray(clf.vectors_, np.float64),
              "labels": np.asarray(clf.labels_, np.int64)}
    text = json.dumps(meta, indent=1, sort_keys=True)
    with atomic_output(Path(path)) as tmp:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zf:
            zf.writestr(_member("model.json"), text)
            for name, arr in arrays.items():
                zf.writestr(_member(f"{name}.npy"), _npy_bytes(arr))


def _member(name: str) -> zipfile.ZipInfo:
    # a fixed timestamp: the same model gives the same bytes (the bundled model is rebuilt reproducibly)
    info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    return info


def _read_array(zf: zipfile.ZipFile, name: str, path: Path) -> np.ndarray:
    member = f"{name}.npy"
    if member not in zf.namelist():
        raise ModelError(f"damaged model file: array {member} is missing", path)
    data = zf.read(member)
    if not data.startswith(_NPY_MAGIC):
        raise ModelError(f"damaged model file: {member} is not a NumPy array", path)
    try:
        arr = np.load(io.BytesIO(data), allow_pickle=False)
    except ValueError as err:
        if "pickle" in str(err).lower() or "object" in str(err).lower():
            raise ModelError(f"refused: {member} holds pickled (object) data", path) from None
        raise ModelError(f"damaged model file: {member} cannot be read ({err})", path) from None
    except Exception as err:
        raise ModelError(f"damaged model file: {member} cannot be read ({err})", path) from None
    if arr.dtype.kind not in "fiu":
        raise ModelError(f"damaged model file: {member} has dtype {arr.dtype}", path)
    return arr


def load_model(path: str | Path) -> FeatureClassifier:
    """Read a model file written by :func:`save_model`.

    Args:
        path: the model file.

    Returns:
        The fitted :class:`FeatureClassifier` (same predictions as the saved one).

    Raises:
        ModelError: missing file, not a ZIP, no or malformed ``model.json``, foreign format, other
            schema version, missing, ill-shaped or pickled arrays.
    """
    path = Path(path)
    if path.is_dir():
        raise ModelError("is a folder, not a model file", path)
    if not path.is_file():
        raise ModelError("model file not found", path)
    if not zipfile.is_zipfile(path):
        raise ModelError("not a model file (not a ZIP/.npz archive)", path)
    try:
        with zipfile.ZipFile(path) as zf:
            if "model.json" not in zf.namelist():
                raise ModelError("not an ffc model file: model.json is missing", path)
            try:
                meta = json.loads(zf.read("model.json").decode("utf-8"))
            except (ValueError, UnicodeDecodeError) as err:
                raise ModelError(f"malformed model.json ({err})", path) from None
            except RecursionError:
                raise ModelError("malformed model.json (nested too deeply)", path) from None
            if not isinstance(meta, dict) or meta.get("format") != FORMAT:
                fmt = meta.get("format") if isinstance(meta, dict) else None
                raise ModelError(f"foreign model format {fmt!r} (expected {FORMAT!r})", path)
            if meta.get("schema_version") not in READABLE_SCHEMAS:
                raise ModelError(f"model schema version {meta.get('schema_version')!r} is not supported "
                                 f"(this ffc-cad reads {', '.join(map(str, READABLE_SCHEMAS))})", path)
            arrays = {name: _read_array(zf, name, path) for name in _ARRAYS}
    except zipfile.BadZipFile as err:
        raise ModelError(f"damaged model file ({err})", path) from None
    return _build(meta, arrays, path)


def _build(meta: dict[str, Any], arrays: dict[str, np.ndarray], path: Path) -> FeatureClassifier:
    raw, classes, training = meta.get("params"), meta.get("classes"), meta.get("training") or {}
    if not isinstance(raw, dict):
        raise ModelError("malformed model.json: no parameters", path)
    if not isinstance(classes, list) or not classes or not all(isinstance(c, str) and c for c in classes):
        raise ModelError("malformed model.json: classes must be a non-empty list of names", path)
    if not isinstance(training, dict):
        raise ModelError("malformed model.json: training must be an object", path)
    if meta.get("schema_version") == 2:
        raw = {**_SCHEMA2_MEANT, **raw}
    raw = {**_ABSENT_MEANT, **raw}
    try:
        params = Params.from_dict(raw)
    except (ValueError, TypeError) as err:
        raise ModelError(f"invalid parameters in model.json: {err}", path) from None
    try:
        return FeatureClassifier.from_arrays(params, arrays["codebook"], arrays["vectors"], arrays["labels"], classes,
                                             feature_ids=training.get("feature_ids"),
                                             metadata=training.get("metadata"))
    except (TypeError, ValueError) as err:
        raise ModelError(f"damaged model file: {err}", path) from None
