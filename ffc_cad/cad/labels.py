"""Class labels as STEP face names and colours (XCAF), and reading them back as ``FaceN``.

Written: one STEP product holding the part's root shape; each labelled face gets an XCAF sub-shape
label with a name (``TDataStd_Name``, written as the ``ADVANCED_FACE`` name) and a surface colour
(``XCAFDoc_ColorSurf``). Colours are taken and returned as sRGB in 0..1, which is what STEP stores
(``Quantity_TOC_sRGB``; OCCT's plain ``Quantity_Color(r, g, b)`` would be linear RGB and drift).

Face names need the process-global statics ``write.stepcaf.subshapes.name`` and
``read.stepcaf.subshapes.name`` (default 0: names vanish silently); they exist only once the STEP-CAF
controller is initialised, so it is initialised first, and their previous values are restored after.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from OCP.IFSelect import IFSelect_RetDone
from OCP.Interface import Interface_Static
from OCP.Quantity import Quantity_Color, Quantity_TOC_sRGB
from OCP.STEPCAFControl import STEPCAFControl_Controller, STEPCAFControl_Reader, STEPCAFControl_Writer
from OCP.STEPControl import STEPControl_AsIs
from OCP.TCollection import TCollection_ExtendedString
from OCP.TDataStd import TDataStd_Name
from OCP.TDF import TDF_Label
from OCP.TDocStd import TDocStd_Document
from OCP.TopAbs import TopAbs_FACE
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS_Shape
from OCP.XCAFApp import XCAFApp_Application
from OCP.XCAFDoc import XCAFDoc_ColorSurf, XCAFDoc_ColorTool, XCAFDoc_DocumentTool, XCAFDoc_ShapeTool
from scipy.optimize import linear_sum_assignment

from ffc_cad.cad._quiet import quiet_stdout
from ffc_cad.cad.occt import IndexedMapOfShape, LabelSequence
from ffc_cad.cad.reader import CadPart, _compound, face_table, load_part, map_faces, set_session_unit_mm
from ffc_cad.errors import InputError, OutputError
from ffc_cad.fileio import atomic_output

__all__ = ["FaceAttributes", "read_face_labels", "write_labeled_step"]

RGB = tuple[float, float, float]


@dataclass(frozen=True)
class FaceAttributes:
    """What a STEP file says about one face.

    Attributes:
        name: the face's name, None when it has none.
        rgb: its surface colour, sRGB in 0..1, None when it has none.
    """

    name: str | None
    rgb: RGB | None


@contextlib.contextmanager
def _static(name: str, value: int | str) -> Iterator[None]:
    """Set an Interface_Static (integer or text) for the block, then restore it.

    Raises:
        RuntimeError: the static does not exist (OCCT changed).
    """
    STEPCAFControl_Controller.Init_s()  # creates the STEP statics; SetIVal fails silently before
    get, put = ((Interface_Static.IVal_s, Interface_Static.SetIVal_s) if isinstance(value, int)
                else (Interface_Static.CVal_s, Interface_Static.SetCVal_s))
    old = get(name)
    if not put(name, value):
        raise RuntimeError(f"OCCT static {name} does not exist")
    try:
        yield
    finally:
        put(name, old)


def _new_doc() -> TDocStd_Document:
    doc = TDocStd_Document(TCollection_ExtendedString("XmlXCAF"))
    XCAFApp_Application.GetApplication_s().InitDocument(doc)
    return doc


def _check_labels(face_labels: Mapping[int, tuple[str, RGB]], part: CadPart, out: Path) -> None:
    for n, value in face_labels.items():
        if not (isinstance(n, (int, np.integer)) and 1 <= n <= part.n_faces):
            raise InputError(f"no Face{n} to label: the part has {part.n_faces} faces", out)
        try:
            name, rgb = value
            ok = isinstance(name, str) and bool(name) and len(rgb) == 3
            ok = ok and all(math.isfinite(float(c)) and 0.0 <= float(c) <= 1.0 for c in rgb)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise InputError(f"label of Face{n} must be (non-empty name, (r, g, b) in 0..1), got {value!r}", out)


def _compound_of(shape: TopoDS_Shape) -> TopoDS_Shape:
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound

    comp = TopoDS_Compound()
    builder = BRep_Builder()
    builder.MakeCompound(comp)
    builder.Add(comp, shape)
    return comp


def write_labeled_step(part: CadPart, face_labels: Mapping[int, tuple[str, RGB]], out_path: str | Path) -> None:
    """Write ``part`` as STEP (AP214, mm) with names and colours on the listed faces.

    The file appears whole or not at all (:func:`ffc_cad.fileio.atomic_output`). Reading it back with
    :func:`ffc_cad.cad.reader.load_part` gives the same ``FaceN`` numbering.

    Args:
        part: the part.
        face_labels: ``{FaceN: (name, (r, g, b))}``, e.g. ``{7: ("ffc:boss:boss-1", (1.0, 0.5, 0.0))}``;
            colours sRGB in 0..1.
        out_path: the ``.step`` file to write.

    Raises:
        InputError: a face number out of range or a malformed label.
        OutputError: the file cannot be written.
    """
    out = Path(out_path)
    _check_labels(face_labels, part, out)
    doc = _new_doc()
    shapes = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    colours = XCAFDoc_DocumentTool.ColorTool_s(doc.Main())
    # one simple shape, no assembly: keeps the face order. XCAF turns a located shape into an instance
    # of an unlocated prototype, whose faces are then no sub-shapes of it: wrap it in a compound
    # (same faces, same MapShapes order) instead. FreeCAD's shapes always carry a location.
    shape = part.shape if part.shape.Location().IsIdentity() else _compound_of(part.shape)
    root = shapes.AddShape(shape, False)
    for n in sorted(face_labels):
        name, rgb = face_labels[n]
        label = shapes.AddSubShape(root, part.face(int(n)))
        if label.IsNull():
            raise InputError(f"Face{n} is not a sub-shape of the part", out)
        TDataStd_Name.Set_s(label, TCollection_ExtendedString(name))
        r, g, b = (float(c) for c in rgb)
        colours.SetColor(label, Quantity_Color(r, g, b, Quantity_TOC_sRGB), XCAFDoc_ColorSurf)
    set_session_unit_mm()
    with (atomic_output(out, suffix=".step") as tmp, _static("write.stepcaf.subshapes.name", 1),
          _static("write.step.unit", "MM"), _static("write.step.schema", "AP214IS"), quiet_stdout()):
        writer = STEPCAFControl_Writer()
        writer.SetNameMode(True)
        writer.SetColorMode(True)
        if not writer.Transfer(doc, STEPControl_AsIs) or writer.Write(str(tmp)) != IFSelect_RetDone:
            raise OutputError("OCCT could not write the STEP file", out)


def _label_attributes(label: TDF_Label) -> FaceAttributes:
    name = None
    if label.IsAttribute(TDataStd_Name.GetID_s()):  # FindAttribute segfaults when it is absent
        attr = TDataStd_Name()
        if label.FindAttribute(TDataStd_Name.GetID_s(), attr):
            name = attr.Get().ToExtString() or None
    colour = Quantity_Color()
    rgb = None
    if XCAFDoc_ColorTool.GetColor_s(label, XCAFDoc_ColorSurf, colour):
        rgb = tuple(float(c) for c in colour.Values(Quantity_TOC_sRGB))
    return FaceAttributes(name=name, rgb=rgb)  # type: ignore[arg-type]


def _labelled_faces(label: TDF_Label, loc: TopLoc_Location) -> Iterator[tuple[TopoDS_Shape, FaceAttributes]]:
    """(face located in the document's root, attributes) for every face sub-shape label under ``label``."""
    if XCAFDoc_ShapeTool.IsAssembly_s(label):
        comps = LabelSequence()
        XCAFDoc_ShapeTool.GetComponents_s(label, comps, False)
        for i in range(1, comps.Length() + 1):
            comp, ref = comps.Value(i), TDF_Label()
            if XCAFDoc_ShapeTool.GetReferredShape_s(comp, ref):
                yield from _labelled_faces(ref, loc.Multiplied(XCAFDoc_ShapeTool.GetLocation_s(comp)))
        return
    subs = LabelSequence()
    XCAFDoc_ShapeTool.GetSubShapes_s(label, subs)
    for i in range(1, subs.Length() + 1):
        sub = subs.Value(i)
        shape = XCAFDoc_ShapeTool.GetShape_s(sub)
        if not shape.IsNull() and shape.ShapeType() == TopAbs_FACE:
            yield shape.Moved(loc), _label_attributes(sub)


def _renumber(xcaf_faces: list, part: CadPart, path: Path) -> np.ndarray:
    """``result[i]`` = FaceN in ``load_part(path)`` of XCAF face i (identity whenever the readers agree)."""
    ours = face_table(CadPart.from_shape(_compound(xcaf_faces)))
    theirs = face_table(part)
    a = np.array([[r["area_mm2"], *r["centre_mm"]] for r in ours]).reshape(-1, 4)
    b = np.array([[r["area_mm2"], *r["centre_mm"]] for r in theirs]).reshape(-1, 4)
    scale = max(float(np.ptp(b[:, 1:], axis=0).max()) if len(b) else 1.0, 1.0)
    if len(a) == len(b) and np.allclose(a, b, rtol=1e-6, atol=1e-6 * scale):
        return np.arange(1, len(a) + 1)
    # the two readers built the root differently (e.g. an assembly): match faces geometrically
    cost = (np.linalg.norm(a[:, None, 1:] - b[None, :, 1:], axis=2) / scale
            + np.abs(a[:, None, 0] - b[None, :, 0]) / np.maximum(b[None, :, 0], 1e-12))
    rows, cols = linear_sum_assignment(cost)
    result = np.zeros(len(a), dtype=np.int64)
    result[rows] = cols + 1
    return result


def read_face_labels(path: str | Path) -> dict[int, FaceAttributes]:
    """Face names and surface colours of a STEP file, keyed by the ``FaceN`` of :func:`load_part`.

    Args:
        path: a STEP file (e.g. one written by :func:`write_labeled_step`).

    Returns:
        ``{FaceN: FaceAttributes(name, rgb)}`` for the faces that carry a name or a colour; faces with
        neither are absent. ``rgb`` is sRGB in 0..1 (within 1/255 of what was written, in practice 1e-8).

    Raises:
        InputError: missing, empty or unreadable file, or a file with no solid (as :func:`load_part`).
    """
    p = Path(path)
    part = load_part(p)  # validates the file and fixes the FaceN numbering
    doc = _new_doc()
    set_session_unit_mm()
    with _static("read.stepcaf.subshapes.name", 1), quiet_stdout():
        reader = STEPCAFControl_Reader()
        reader.SetNameMode(True)
        reader.SetColorMode(True)
        if reader.ReadFile(str(p)) != IFSelect_RetDone or not reader.Transfer(doc):
            raise InputError("not a readable STEP file", p)
    shapes = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    free = LabelSequence()
    shapes.GetFreeShapes(free)
    tops = [free.Value(i) for i in range(1, free.Length() + 1)]
    roots = [XCAFDoc_ShapeTool.GetShape_s(t) for t in tops]
    xcaf_faces = map_faces(_compound(roots)) if roots else []
    if not xcaf_faces:
        return {}
    index = IndexedMapOfShape()
    for f in xcaf_faces:
        index.Add(f)
    to_face_n = _renumber(xcaf_faces, part, p)
    result: dict[int, FaceAttributes] = {}
    for top in tops:
        for face, attrs in _labelled_faces(top, TopLoc_Location()):
            i = index.FindIndex(face)
            if i > 0 and (attrs.name is not None or attrs.rgb is not None) and to_face_n[i - 1] > 0:
                result[int(to_face_n[i - 1])] = attrs
    return dict(sorted(result.items()))
