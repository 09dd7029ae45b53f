"""Face labels stored on a FreeCAD object, their colours, and the renumbering guard.

Two string-list properties (group ``FFC``) are saved with the ``.FCStd``:

* ``FFCLabels``: ``["Face7=boss", "Face25=boss", ...]``, one entry per labelled face;
* ``FFCFaceSignatures``: ``["Face7=plane|600|0,10,15", ...]``, the surface type, area (mm²) and
  area centre (mm, in the object's own coordinates: moving the object keeps labels valid) that face
  had when it was labelled.

FreeCAD names faces by position (``FaceN`` = ``Shape.Faces[N-1]``), and a recompute or re-import can
renumber them. :func:`check_labels` compares every stored signature with the face that now carries
that number; a label whose face no longer matches is *reported* and left out (no colour, no export),
never silently moved onto another face.
"""

from __future__ import annotations

import colorsys
import hashlib
import math
import re
from dataclasses import dataclass, field

LABELS_PROP = "FFCLabels"
SIGNATURES_PROP = "FFCFaceSignatures"
GROUP = "FFC"

CLASS_COLOURS = {
    "boss": (0.90, 0.30, 0.20),
    "rib": (0.20, 0.55, 0.90),
    "other": (0.95, 0.75, 0.20),
    "uncertain": (0.55, 0.55, 0.55),  # below the model's abstain threshold: shown grey, not guessed
}
DEFAULT_FACE_COLOUR = (0.80, 0.80, 0.80)

_ENTRY_RE = re.compile(r"^\s*Face([1-9][0-9]*)\s*=\s*(.*?)\s*$")
_LABEL_RE = re.compile(r"^[a-z][a-z0-9_\-]*$")

# Surface class names in FreeCAD (Part.<Surface>) -> the lower-case names of `ffc faces`.
SURFACE_NAMES = {
    "Plane": "plane",
    "Cylinder": "cylinder",
    "Cone": "cone",
    "Sphere": "sphere",
    "Toroid": "torus",
    "BSplineSurface": "bspline",
    "BezierSurface": "bezier",
    "SurfaceOfRevolution": "revolution",
    "SurfaceOfExtrusion": "extrusion",
    "OffsetSurface": "offset",
}

AREA_REL_TOL = 1e-4
AREA_ABS_TOL = 1e-6
CENTRE_ABS_TOL = 1e-3  # mm, plus CENTRE_REL_TOL * the part's bounding-box diagonal
CENTRE_REL_TOL = 1e-5


def colour_for(label: str) -> tuple[float, float, float]:
    """RGB (0..1) of a class: the fixed project colours, else a hue hashed from the name. The same
    algorithm as ``ffc_cad.classes.colour_for`` (the CLI's STEP colours), copied because the
    workbench never imports the project's package."""
    if label in CLASS_COLOURS:
        return CLASS_COLOURS[label]
    h = int.from_bytes(hashlib.sha256(label.encode("utf-8")).digest()[:2], "big") / 65535.0
    r, g, b = colorsys.hsv_to_rgb(h, 0.65, 0.85)
    return (round(r, 4), round(g, 4), round(b, 4))


def normalise_label(label: str) -> str:
    lab = str(label).strip().lower()
    if not _LABEL_RE.match(lab):
        raise ValueError(f"bad class label {label!r} (expected a lower-case word)")
    return lab


# --------------------------------------------------------------------------- signatures


@dataclass(frozen=True)
class FaceSignature:
    surface: str
    area: float
    centre: tuple[float, float, float]

    def to_text(self) -> str:
        c = ",".join(f"{v:.6f}" for v in self.centre)
        return f"{self.surface}|{self.area:.9g}|{c}"

    @classmethod
    def from_text(cls, text: str) -> "FaceSignature":
        surface, area, centre = text.split("|")
        xyz = tuple(float(v) for v in centre.split(","))
        if len(xyz) != 3:
            raise ValueError("centre needs 3 values")
        return cls(surface, float(area), xyz)  # type: ignore[arg-type]

    def matches(self, other: "FaceSignature", diag: float = 0.0) -> bool:
        if self.surface != other.surface:
            return False
        if abs(self.area - other.area) > max(AREA_ABS_TOL, AREA_REL_TOL * max(abs(self.area), abs(other.area))):
            return False
        return math.dist(self.centre, other.centre) <= CENTRE_ABS_TOL + CENTRE_REL_TOL * diag

    def describe(self) -> str:
        c = ", ".join(f"{v:.3f}" for v in self.centre)
        return f"{self.surface}, {self.area:.3f} mm², centre ({c})"


def surface_name(face) -> str:
    """The surface type in the names of ``ffc faces`` (``plane``, ``cylinder``, ... or ``other``)."""
    try:
        surf = face.Surface
        name = type(surf).__name__
        if name == "RectangularTrimmedSurface" and hasattr(surf, "BasisSurface"):
            name = type(surf.BasisSurface).__name__
    except Exception:  # noqa: BLE001 - a face without a usable surface
        return "other"
    return SURFACE_NAMES.get(name, "other")


def face_signature(face) -> FaceSignature:
    c = face.CenterOfMass
    return FaceSignature(surface_name(face), float(face.Area), (float(c.x), float(c.y), float(c.z)))


def shape_diagonal(shape) -> float:
    try:
        return float(shape.BoundBox.DiagonalLength)
    except Exception:  # noqa: BLE001
        return 0.0


def local_shape(obj):
    """``obj.Shape`` in the object's own coordinates (its Placement removed): signatures do not change
    when the object is only moved. Same faces, same order."""
    shape = obj.Shape.copy()
    try:
        import FreeCAD

        shape.Placement = FreeCAD.Placement()
    except Exception:  # noqa: BLE001
        pass
    return shape


# --------------------------------------------------------------------------- properties


def parse_entries(entries) -> dict[int, str]:
    """``["Face3=boss", ...]`` -> ``{3: "boss"}``; malformed entries are ignored."""
    out: dict[int, str] = {}
    for e in entries or []:
        m = _ENTRY_RE.match(str(e))
        if m:
            out[int(m.group(1))] = m.group(2)
    return out


def format_entries(mapping: dict[int, str]) -> list[str]:
    return [f"Face{n}={mapping[n]}" for n in sorted(mapping)]


def has_labels(obj) -> bool:
    return bool(getattr(obj, LABELS_PROP, None))


def ensure_properties(obj) -> None:
    if LABELS_PROP not in obj.PropertiesList:
        obj.addProperty("App::PropertyStringList", LABELS_PROP, GROUP,
                        "FFC class of each labelled face: FaceN=<label>")
    if SIGNATURES_PROP not in obj.PropertiesList:
        obj.addProperty("App::PropertyStringList", SIGNATURES_PROP, GROUP,
                        "Surface type|area|centre of each labelled face when it was labelled "
                        "(guards against face renumbering)")


def stored_labels(obj) -> dict[int, str]:
    return parse_entries(getattr(obj, LABELS_PROP, []) or [])


def stored_signatures(obj) -> dict[int, FaceSignature]:
    out: dict[int, FaceSignature] = {}
    for n, text in parse_entries(getattr(obj, SIGNATURES_PROP, []) or []).items():
        try:
            out[n] = FaceSignature.from_text(text)
        except ValueError:
            pass
    return out


def set_face_labels(obj, face_labels: dict[int, str]) -> None:
    """Label faces (1-based numbers) of ``obj``, replacing their old labels; records each face's
    current signature. Raises ``ValueError`` for a face number outside the shape."""
    faces = local_shape(obj).Faces
    labels = stored_labels(obj)
    sigs = parse_entries(getattr(obj, SIGNATURES_PROP, []) or [])
    for n, lab in face_labels.items():
        if not 1 <= int(n) <= len(faces):
            raise ValueError(f"{obj.Label} has no Face{n} (it has {len(faces)} faces)")
        labels[int(n)] = normalise_label(lab)
        sigs[int(n)] = face_signature(faces[int(n) - 1]).to_text()
    ensure_properties(obj)
    setattr(obj, LABELS_PROP, format_entries(labels))
    setattr(obj, SIGNATURES_PROP, format_entries({n: sigs[n] for n in labels if n in sigs}))


def clear_face_labels(obj, faces=None) -> int:
    """Remove the labels of ``faces`` (all when None). Returns how many were removed."""
    if LABELS_PROP not in obj.PropertiesList:
        return 0
    labels = stored_labels(obj)
    sigs = parse_entries(getattr(obj, SIGNATURES_PROP, []) or [])
    drop = set(labels) if faces is None else {int(n) for n in faces} & set(labels)
    for n in drop:
        labels.pop(n, None)
        sigs.pop(n, None)
    setattr(obj, LABELS_PROP, format_entries(labels))
    setattr(obj, SIGNATURES_PROP, format_entries(sigs))
    return len(drop)


@dataclass
class LabelCheck:
    """The result of :func:`check_labels`: labels safe to use, and the ones that are not."""

    valid: dict[int, str] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    stale: dict[int, str] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.problems


def check_labels(obj) -> LabelCheck:
    """Compare each stored label's signature with the face that now has its number."""
    res = LabelCheck()
    labels = stored_labels(obj)
    if not labels:
        return res
    sigs = stored_signatures(obj)
    shape = local_shape(obj)
    faces = shape.Faces
    diag = shape_diagonal(shape)
    for n, lab in sorted(labels.items()):
        if n > len(faces):
            res.stale[n] = lab
            res.problems.append(f"{obj.Label}: Face{n}={lab} not applied: the shape now has only "
                                f"{len(faces)} faces (faces were renumbered?)")
            continue
        want = sigs.get(n)
        if want is None:
            res.stale[n] = lab
            res.problems.append(f"{obj.Label}: Face{n}={lab} not applied: no stored face signature")
            continue
        have = face_signature(faces[n - 1])
        if not want.matches(have, diag):
            res.stale[n] = lab
            res.problems.append(
                f"{obj.Label}: Face{n}={lab} not applied: the face changed (labelled: {want.describe()}; "
                f"now: {have.describe()}), faces were renumbered or the shape was edited")
            continue
        res.valid[n] = lab
    return res


def find_moved_faces(obj, check: LabelCheck) -> dict[int, int]:
    """For stale labels, the face (new number) whose signature matches the stored one, if exactly one
    does: ``{old N: new N}``. Only a suggestion; nothing is changed."""
    sigs = stored_signatures(obj)
    shape = local_shape(obj)
    faces = shape.Faces
    diag = shape_diagonal(shape)
    now = [face_signature(f) for f in faces]
    out: dict[int, int] = {}
    for n in check.stale:
        want = sigs.get(n)
        if want is None:
            continue
        hits = [i + 1 for i, s in enumerate(now) if want.matches(s, diag)]
        if len(hits) == 1:
            out[n] = hits[0]
    return out


# --------------------------------------------------------------------------- colours


def face_colours(obj, valid: dict[int, str] | None = None, base=None) -> list[tuple[float, float, float, float]]:
    """One (r, g, b, transparency) per face of ``obj.Shape``: class colours on labelled faces (only the
    labels that passed :func:`check_labels`), ``base`` elsewhere."""
    if valid is None:
        valid = check_labels(obj).valid
    n_faces = len(obj.Shape.Faces)
    if base is None:
        base = DEFAULT_FACE_COLOUR
    base4 = (float(base[0]), float(base[1]), float(base[2]), 0.0)
    out = [base4] * n_faces
    for n, lab in valid.items():
        if 1 <= n <= n_faces:
            r, g, b = colour_for(lab)
            out[n - 1] = (r, g, b, 0.0)
    return out


def base_colour(obj):
    vo = getattr(obj, "ViewObject", None)
    try:
        c = vo.ShapeColor if vo is not None else None
    except Exception:  # noqa: BLE001
        c = None
    return tuple(c[:3]) if c else DEFAULT_FACE_COLOUR


def apply_colours(obj, valid: dict[int, str] | None = None) -> list | None:
    """Set ``ViewObject.DiffuseColor`` (one entry per face, FreeCAD 0.20). Returns the list, or None
    when there is no GUI (``freecadcmd``)."""
    cols = face_colours(obj, valid, base_colour(obj))
    vo = getattr(obj, "ViewObject", None)
    if vo is None or not hasattr(vo, "DiffuseColor"):
        return None
    vo.DiffuseColor = cols
    return cols


def reset_colours(obj) -> None:
    vo = getattr(obj, "ViewObject", None)
    if vo is not None and hasattr(vo, "DiffuseColor"):
        c = base_colour(obj)
        vo.DiffuseColor = [(c[0], c[1], c[2], 0.0)] * len(obj.Shape.Faces)


def label_counts(valid: dict[int, str]) -> dict[str, int]:
    out: dict[str, int] = {}
    for lab in valid.values():
        out[lab] = out.get(lab, 0) + 1
    return out
