"""The labelled features a mesh is built for: read from an ``ffc-report/1`` or a labelled
``ffc-features/1`` file, or taken from an in-memory report or feature map."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ffc_cad.errors import InputError
from ffc_cad.featuremap import FeatureMap, feature_map_from_dict, parse_face_name

__all__ = ["LabelledFeature", "load_labels", "labels_from_object", "group_name", "PART_GROUP"]

PART_GROUP = "PART"  #: the physical group (ELSET/NSET) of the whole part
_REPORT = "ffc-report/1"
_SAFE = re.compile(r"[^A-Za-z0-9]+")


@dataclass(frozen=True)
class LabelledFeature:
    """One feature to mesh: id, class label and 1-based ``FaceN`` numbers."""

    id: str
    label: str
    faces: tuple[int, ...]


def group_name(label: str, feature_id: str) -> str:
    """``<LABEL>_<id>`` made solver-safe (letters, digits, ``_``): ``boss``/``boss-1`` -> ``BOSS_1``,
    ``other``/``dome-1`` -> ``OTHER_dome_1`` (an id that repeats the label is not repeated)."""
    lab = _SAFE.sub("_", label).strip("_").upper()
    fid = _SAFE.sub("_", feature_id).strip("_")
    if fid.lower().startswith(label.lower() + "_"):
        fid = fid[len(label) + 1:]
    return f"{lab}_{fid}" if fid else lab


def _from_report(data: dict[str, Any], path: Path | None) -> list[LabelledFeature]:
    feats = data.get("features")
    if not isinstance(feats, list) or not feats:
        raise InputError("the report has no features", path)
    out = []
    for i, f in enumerate(feats):
        if not isinstance(f, dict) or not isinstance(f.get("id"), str) or not isinstance(f.get("label"), str):
            raise InputError(f"report feature #{i + 1} has no 'id' or 'label'", path)
        faces = f.get("faces")
        if not isinstance(faces, list) or not faces:
            raise InputError(f"report feature {f['id']!r} has no faces (a mesh-file report cannot be meshed)", path)
        try:
            nums = tuple(parse_face_name(n) for n in faces)
        except ValueError as exc:
            raise InputError(f"report feature {f['id']!r}: {exc}", path) from None
        out.append(LabelledFeature(f["id"], f["label"], nums))
    return out


def _from_map(fmap: FeatureMap, path: Path | None) -> list[LabelledFeature]:
    missing = [f.id for f in fmap.features if f.label is None]
    if missing:
        raise InputError(f"feature {missing[0]!r} has no label (classify it first, or label the map)", path)
    return [LabelledFeature(f.id, str(f.label), tuple(f.faces)) for f in fmap.features]


def _check(feats: list[LabelledFeature], n_faces: int, path: Path | None) -> list[LabelledFeature]:
    owner: dict[int, str] = {}
    names: dict[str, str] = {}
    for f in feats:
        g = group_name(f.label, f.id)
        if g in names or g == PART_GROUP:
            raise InputError(f"features {names.get(g, PART_GROUP)!r} and {f.id!r} give the same group name {g}",
                             path)
        names[g] = f.id
        for n in f.faces:
            if not 1 <= n <= n_faces:
                raise InputError(f"feature {f.id!r} names Face{n}, but the part has only {n_faces} faces", path)
            if n in owner and owner[n] != f.id:
                raise InputError(f"Face{n} is in two features: {owner[n]!r} and {f.id!r}", path)
            owner[n] = f.id
    return feats


def load_labels(path: str | Path, n_faces: int) -> list[LabelledFeature]:
    """Read ``LABELS.json``: a classification report or a labelled feature map.

    Args:
        path: the file.
        n_faces: faces of the part, to check the face numbers.

    Raises:
        InputError: unreadable, another format, unlabelled features, unknown faces.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError("file not found", p)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"not JSON: {exc}", p) from None
    fmt = data.get("format") if isinstance(data, dict) else None
    if fmt == _REPORT:
        return _check(_from_report(data, p), n_faces, p)
    if fmt == "ffc-features/1":
        return _check(_from_map(feature_map_from_dict(data, p), p), n_faces, p)
    raise InputError(f"not a labels file: 'format' must be {_REPORT!r} or 'ffc-features/1', got {fmt!r}", p)


def labels_from_object(obj: Any, n_faces: int) -> list[LabelledFeature]:
    """Labels from a path, a ``ClassificationReport``, a labelled ``FeatureMap`` or ``LabelledFeature``s.

    Raises:
        InputError: as :func:`load_labels`, or an object of another kind.
    """
    if isinstance(obj, (str, Path)):
        return load_labels(obj, n_faces)
    if isinstance(obj, FeatureMap):
        return _check(_from_map(obj, obj.source), n_faces, obj.source)
    if hasattr(obj, "to_dict") and hasattr(obj, "features"):  # a ClassificationReport
        return _check(_from_report(obj.to_dict(), None), n_faces, None)
    if isinstance(obj, (list, tuple)) and all(isinstance(f, LabelledFeature) for f in obj):
        return _check(list(obj), n_faces, None)
    raise InputError(f"cannot use a {type(obj).__name__} as labels (a report, a labelled map or its JSON path)")
