"""The feature-map file: which faces of a part form each feature, and (for training) its label.

Format ``ffc-features/1``::

    {"format": "ffc-features/1", "part": "bracket.step", "units": "mm",
     "features": [{"id": "boss-1", "faces": ["Face7", "Face25"], "label": "boss"}]}

``part`` is relative to the JSON file. ``label`` is optional (absent: the feature is to be classified;
present: ground truth). Labels are lower case. A face belongs to at most one feature.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Sequence

from ffc_cad.errors import InputError
from ffc_cad.fileio import atomic_write_text

__all__ = ["FORMAT", "Feature", "FeatureMap", "load_feature_map", "save_feature_map", "parse_face_name"]

FORMAT = "ffc-features/1"
_FACE_RE = re.compile(r"^Face([1-9][0-9]*)$")
_LABEL_RE = re.compile(r"^[a-z][a-z0-9_\-]*$")


def parse_face_name(name: str) -> int:
    """``"Face7"`` -> 7. Raises ``ValueError`` for anything else."""
    m = _FACE_RE.match(name) if isinstance(name, str) else None
    if not m:
        raise ValueError(f"bad face name {name!r} (expected FaceN, N >= 1)")
    return int(m.group(1))


@dataclass(frozen=True)
class Feature:
    """One feature: an id, its faces (1-based ``FaceN`` numbers) and an optional label."""

    id: str
    faces: tuple[int, ...]
    label: str | None = None

    @property
    def face_names(self) -> list[str]:
        return [f"Face{n}" for n in self.faces]

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"id": self.id, "faces": self.face_names}
        if self.label is not None:
            out["label"] = self.label
        return out


@dataclass
class FeatureMap:
    """A part and its features."""

    part: str
    features: list[Feature] = field(default_factory=list)
    units: str = "mm"
    source: Path | None = None  #: the JSON file it was read from, if any

    def part_path(self) -> Path:
        """The part file, resolved relative to the feature map's own folder."""
        p = Path(self.part)
        if not p.is_absolute() and self.source is not None:
            p = self.source.parent / p
        return p

    @property
    def labelled(self) -> bool:
        return bool(self.features) and all(f.label is not None for f in self.features)

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "part": self.part,
            "units": self.units,
            "features": [f.to_dict() for f in self.features],
        }

    def validate_faces(self, n_faces: int, where: str | Path | None = None) -> None:
        """Check that every face exists in a part of ``n_faces`` faces.

        Raises:
            InputError: naming the first unknown face.
        """
        for feat in self.features:
            for n in feat.faces:
                if n > n_faces:
                    raise InputError(
                        f"feature {feat.id!r} names Face{n}, but the part has only {n_faces} faces",
                        where or self.source,
                    )


def _fail(msg: str, path: Path | None) -> InputError:
    return InputError(msg, path)


def feature_map_from_dict(data: Any, path: Path | None = None) -> FeatureMap:
    """Validate a parsed feature map. Raises ``InputError`` naming ``path`` and the problem."""
    if not isinstance(data, dict):
        raise _fail("feature map must be a JSON object", path)
    if data.get("format") != FORMAT:
        raise _fail(f"not a feature map: 'format' must be {FORMAT!r}, got {data.get('format')!r}", path)
    part = data.get("part")
    if not isinstance(part, str) or not part:
        raise _fail("'part' must be a non-empty string (the part file, relative to this JSON)", path)
    units = data.get("units", "mm")
    if units != "mm":
        raise _fail(f"'units' must be 'mm', got {units!r}", path)
    raw = data.get("features")
    if not isinstance(raw, list) or not raw:
        raise _fail("'features' must be a non-empty list", path)
    seen_ids: set[str] = set()
    owner: dict[int, str] = {}
    feats: list[Feature] = []
    for i, f in enumerate(raw):
        if not isinstance(f, dict):
            raise _fail(f"feature #{i + 1} must be an object", path)
        fid = f.get("id")
        if not isinstance(fid, str) or not fid.strip():
            raise _fail(f"feature #{i + 1} has no 'id'", path)
        if fid in seen_ids:
            raise _fail(f"duplicate feature id {fid!r}", path)
        seen_ids.add(fid)
        faces = f.get("faces")
        if not isinstance(faces, list) or not faces:
            raise _fail(f"feature {fid!r} is empty: 'faces' must be a non-empty list", path)
        nums: list[int] = []
        for name in faces:
            try:
                n = parse_face_name(name)
            except ValueError as exc:
                raise _fail(f"feature {fid!r}: {exc}", path) from None
            if n in nums:
                raise _fail(f"feature {fid!r} names Face{n} twice", path)
            if n in owner:
                raise _fail(f"Face{n} is in two features: {owner[n]!r} and {fid!r}", path)
            owner[n] = fid
            nums.append(n)
        label = f.get("label")
        if label is not None and (not isinstance(label, str) or not _LABEL_RE.match(label)):
            raise _fail(f"feature {fid!r}: label {label!r} must be a lower-case word", path)
        feats.append(Feature(fid, tuple(nums), label))
    return FeatureMap(part=part, features=feats, units=units, source=path)


def load_feature_map(path: str | Path) -> FeatureMap:
    """Read and validate a feature-map JSON file.

    Raises:
        InputError: missing, unreadable or malformed file, or an invalid map.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError("feature map not found", p)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read feature map ({exc.__class__.__name__})", p) from None
    if not text.strip():
        raise InputError("feature map is empty", p)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}", p) from None
    except RecursionError:
        raise InputError("malformed JSON: nested too deeply", p) from None
    return feature_map_from_dict(data, p)


def save_feature_map(fmap: FeatureMap, path: str | Path) -> None:
    """Write ``fmap`` atomically as pretty JSON with a stable key order."""
    atomic_write_text(Path(path), json.dumps(fmap.to_dict(), indent=2) + "\n")


def make_feature_map(part: str, features: Iterable[tuple[str, Sequence[int], str | None]]) -> FeatureMap:
    """Build a map from ``(id, face numbers, label)`` triples."""
    return FeatureMap(part=part, features=[Feature(i, tuple(int(n) for n in fs), lab) for i, fs, lab in features])
