"""Optional on-disk cache of per-part descriptors and meshes.

One ``.npz`` per (parameters, feature map, part file), keyed by the SHA-256 of the parameters' JSON,
both files' bytes and the source code of the stages that produce them (tessellation, descriptors):
editing that code invalidates the cache. Read with ``allow_pickle=False``. A damaged or foreign entry is ignored
(recomputed), never trusted.
"""

from __future__ import annotations

import hashlib
import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ffc_cad.params import Params

__all__ = ["CachedDescriptor", "source_hash", "code_files", "code_version", "cache_key", "save_part", "load_part_entry"]

#: Modules (relative to the ffc_cad package) whose code determines the cached meshes and descriptors:
#: reading, the feature's mesh size and meshing chain, the mesh and the descriptors. Not ``params.py``:
#: the key holds :meth:`Params.descriptor_dict`, every setting that describes, so a changed classifier
#: default (or a docstring there) does not re-describe a training set (8 minutes).
_CODE = ("pipeline.py", "featurejobs.py", "workers.py", "cad/reader.py", "cad/occt.py", "cad/tessellate.py",
         "cad/brepmesh.py", "cad/slivers.py", "mesh/surface.py", "mesh/sizing.py", "descriptors")

_SCHEMA = "ffc-eval-cache/3"
_DESCRIPTOR_ARRAYS = ("keypoints", "keypoint_xyz", "pfh", "th", "shape", "casting")


@dataclass
class CachedDescriptor:
    """A ``FeatureDescriptor`` rebuilt from the cache (same attribute names)."""

    keypoints: np.ndarray
    keypoint_xyz: np.ndarray
    pfh: np.ndarray
    th: np.ndarray
    shape: np.ndarray
    casting: np.ndarray
    timings: dict[str, float] = field(default_factory=dict)


def source_hash(*paths: Path) -> str:
    """SHA-256 of the files' bytes (in order)."""
    h = hashlib.sha256()
    for p in paths:
        h.update(Path(p).read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def code_files() -> list[Path]:
    """The source files :func:`code_version` hashes (see ``_CODE``)."""
    root = Path(__file__).resolve().parents[1]
    files: list[Path] = []
    for rel in _CODE:
        p = root / rel
        files += sorted(p.glob("*.py")) if p.is_dir() else ([p] if p.is_file() else [])
    return files


def code_version() -> str:
    """SHA-256 of the source of the tessellation and descriptor code (see ``_CODE``)."""
    root = Path(__file__).resolve().parents[1]
    files = code_files()
    h = hashlib.sha256()
    for f in files:
        h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def cache_key(params: Params, source: str) -> str:
    """Entry name for ``params`` applied to the files hashed as ``source`` by the current code."""
    h = hashlib.sha256(json.dumps(params.descriptor_dict(), sort_keys=True).encode())
    h.update(source.encode())
    h.update(code_version().encode())
    return h.hexdigest()[:32]


def save_part(cache_dir: Path, key: str, entries: list[dict[str, Any]],
              skipped: list[dict[str, str]] | None = None) -> None:
    """Store the features of one part.

    Args:
        cache_dir: cache folder (created).
        key: :func:`cache_key`.
        entries: per feature ``{"id", "label", "descriptor", "mesh", "timings"}``.
        skipped: features of the part that could not be described (``{"id", "label", "reason"}``).
    """
    from ffc_cad.fileio import atomic_write_bytes

    arrays: dict[str, np.ndarray] = {}
    meta: dict[str, Any] = {"schema": _SCHEMA, "features": [], "skipped": list(skipped or [])}
    for i, e in enumerate(entries):
        d, m = e["descriptor"], e.get("mesh")
        for name in _DESCRIPTOR_ARRAYS:
            arrays[f"{i}_{name}"] = np.asarray(getattr(d, name))
        if m is not None:
            for name in ("vertices", "triangles", "normals", "vertex_face"):
                arrays[f"{i}_mesh_{name}"] = np.asarray(getattr(m, name))
        meta["features"].append({"id": e["id"], "label": e["label"], "timings": e.get("timings", {}),
                                 "mesh": m is not None})
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    Path(cache_dir).mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(Path(cache_dir) / f"{key}.npz", buf.getvalue())


def load_part_entry(cache_dir: Path, key: str, skipped: list[dict[str, str]] | None = None) -> list[dict[str, Any]] | None:
    """The features stored under ``key``, or None (absent, damaged or of another schema).

    Args:
        cache_dir: cache folder.
        key: :func:`cache_key`.
        skipped: extended with the part's skipped features, when given and the entry is found.
    """
    from ffc_cad.mesh.surface import SurfaceMesh

    path = Path(cache_dir) / f"{key}.npz"
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(bytes(z["meta"]).decode())
            if meta.get("schema") != _SCHEMA:
                return None
            out = []
            for i, f in enumerate(meta["features"]):
                d = CachedDescriptor(*(z[f"{i}_{n}"] for n in _DESCRIPTOR_ARRAYS),
                                     timings=dict(f["timings"]))
                mesh = SurfaceMesh(*(z[f"{i}_mesh_{n}"] for n in ("vertices", "triangles", "normals", "vertex_face"))) \
                    if f["mesh"] else None
                out.append({"id": f["id"], "label": f["label"], "descriptor": d, "mesh": mesh,
                            "timings": dict(f["timings"])})
            if skipped is not None:
                skipped.extend(meta.get("skipped", []))
            return out
    except (OSError, ValueError, KeyError, TypeError):
        return None
