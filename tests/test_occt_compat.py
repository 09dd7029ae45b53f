"""OCP 7.9 / 8.0 names: only ffc_cad/cad/occt.py may spell the ones that differ, and its names work."""

from __future__ import annotations

import re
from pathlib import Path

from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
from OCP.TDF import TDF_Label
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
from OCP.TopExp import TopExp

from ffc_cad.cad import occt

REPO = Path(__file__).resolve().parents[1]
ALLOWED = {REPO / "ffc_cad" / "cad" / "occt.py", Path(__file__).resolve()}

# Names that exist in only one of OCP 7.9 and 8.0 (or, for the casts, whose spelling differs).
RENAMED = re.compile(
    r"OCP\.collections|\bcollections\s+import\s+\w*_TopoDS_|"
    r"\bTopTools_(?:IndexedMapOfShape|IndexedDataMapOfShapeListOfShape|ListOfShape)\b|"
    r"\bTDF_LabelSequence\b|\bSequence_TDF_Label\b|"
    r"\b(?:Indexed(?:Data)?Map|List)_TopoDS_Shape\w*|"
    r"\bTopoDS\.(?:Face|Edge|Vertex|Wire|Shell|Solid|CompSolid|Compound)(?:_s)?\b"
)


def _python_files() -> list[Path]:
    skip = {".git", "build", "dist", "out", "__pycache__"}
    return [
        p
        for p in REPO.rglob("*.py")
        if not any(part in skip or part.startswith(".venv") for part in p.relative_to(REPO).parts)
    ]


def test_pattern_catches_each_spelling():
    for line in (
        "from OCP.collections import Sequence_TDF_Label",
        "from OCP.TopTools import TopTools_IndexedMapOfShape",
        "from OCP.TDF import TDF_LabelSequence",
        "m = IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher()",
        "f = TopoDS.Face_s(s)",
        "e = TopoDS.Edge(s)",
    ):
        assert RENAMED.search(line), line
    assert not RENAMED.search("from OCP.TopoDS import TopoDS_Face, TopoDS_Shape")


def test_no_renamed_ocp_name_outside_occt_module():
    files = _python_files()
    assert REPO / "ffc_cad" / "cad" / "reader.py" in files  # the walk does see the package
    hits = [
        f"{p.relative_to(REPO)}:{i}: {line.strip()}"
        for p in files
        if p.resolve() not in ALLOWED
        for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
        if RENAMED.search(line)
    ]
    assert not hits, "import these from ffc_cad.cad.occt instead:\n" + "\n".join(hits)


def test_compat_names_map_a_box():
    box = BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape()
    faces, edges = occt.IndexedMapOfShape(), occt.IndexedMapOfShape()
    TopExp.MapShapes_s(box, TopAbs_FACE, faces)
    TopExp.MapShapes_s(box, TopAbs_EDGE, edges)
    assert (faces.Extent(), edges.Extent()) == (6, 12)
    assert occt.as_face(faces.FindKey(1)).ShapeType() == TopAbs_FACE
    assert occt.as_edge(edges.FindKey(1)).ShapeType() == TopAbs_EDGE

    anc = occt.IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndUniqueAncestors_s(box, TopAbs_VERTEX, TopAbs_EDGE, anc)
    assert anc.Extent() == 8
    assert all(anc.FindFromIndex(i).Size() == 3 for i in range(1, 9))  # a box corner joins 3 edges

    lst = occt.ListOfShape()
    lst.Append(faces.FindKey(1))
    assert lst.Size() == 1
    seq = occt.LabelSequence()
    seq.Append(TDF_Label())
    assert seq.Length() == 1
    assert occt.OCP_MAJOR in (7, 8)
