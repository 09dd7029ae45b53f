"""Read STEP and BREP parts with OCP and name their faces ``FaceN``.

``N`` is the 1-based index of the face in ``TopExp::MapShapes(root, TopAbs_FACE)`` order, ``root`` being
the file's single free shape, or, for several free shapes, their compound in reader order. For a
single-solid STEP these are the names FreeCAD shows.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from OCP.BRep import BRep_Builder
from OCP.BRepTools import BRepTools
from OCP.collections import IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher as _ShapeMap
from OCP.IFSelect import IFSelect_RetDone
from OCP.STEPControl import STEPControl_Reader
from OCP.TopAbs import TopAbs_FACE, TopAbs_SOLID
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Compound, TopoDS_Face, TopoDS_Shape

from ffc_cad.errors import InputError

__all__ = ["CadPart", "load_part", "map_faces"]

STEP_SUFFIXES = (".step", ".stp")
BREP_SUFFIXES = (".brep", ".brp")


def map_faces(root: TopoDS_Shape) -> list[TopoDS_Face]:
    """Faces of ``root`` in ``TopExp::MapShapes`` order: ``result[i]`` is ``Face{i+1}``."""
    fmap = _ShapeMap()
    TopExp.MapShapes_s(root, TopAbs_FACE, fmap)
    return [TopoDS.Face(fmap.FindKey(i)) for i in range(1, fmap.Extent() + 1)]


def count_solids(root: TopoDS_Shape) -> int:
    smap = _ShapeMap()
    TopExp.MapShapes_s(root, TopAbs_SOLID, smap)
    return int(smap.Extent())


@dataclass
class CadPart:
    """A part read from a file.

    Attributes:
        path: the file it came from (None for an in-memory shape).
        shape: the root shape (the single free shape, or the compound of all of them).
        faces: ``faces[i]`` is ``Face{i+1}``.
        n_solids: number of solids under ``shape``.
    """

    path: Path | None
    shape: TopoDS_Shape
    faces: list[TopoDS_Face]
    n_solids: int

    @classmethod
    def from_shape(cls, shape: TopoDS_Shape, path: Path | None = None) -> "CadPart":
        return cls(path=path, shape=shape, faces=map_faces(shape), n_solids=count_solids(shape))

    @property
    def n_faces(self) -> int:
        return len(self.faces)

    def face(self, number: int) -> TopoDS_Face:
        """``Face{number}`` (1-based)."""
        if not 1 <= number <= len(self.faces):
            raise InputError(f"no Face{number}: the part has {len(self.faces)} faces", self.path)
        return self.faces[number - 1]


def _compound(shapes: list[TopoDS_Shape]) -> TopoDS_Shape:
    if len(shapes) == 1:
        return shapes[0]
    builder = BRep_Builder()
    comp = TopoDS_Compound()
    builder.MakeCompound(comp)
    for s in shapes:
        builder.Add(comp, s)
    return comp


def _read_step(path: Path) -> TopoDS_Shape:
    reader = STEPControl_Reader()
    if reader.ReadFile(str(path)) != IFSelect_RetDone:
        raise InputError("not a readable STEP file", path)
    reader.TransferRoots()
    shapes = [reader.Shape(i) for i in range(1, reader.NbShapes() + 1)]
    shapes = [s for s in shapes if not s.IsNull()]
    if not shapes:
        raise InputError("the STEP file holds no shape", path)
    return _compound(shapes)


def _read_brep(path: Path) -> TopoDS_Shape:
    shape = TopoDS_Shape()
    ok = BRepTools.Read_s(shape, str(path), BRep_Builder())
    if not ok or shape.IsNull():
        raise InputError("not a readable BREP file", path)
    return shape


def load_part(path: str | Path) -> CadPart:
    """Read a STEP (AP203/214/242) or BREP file; lengths in millimetres.

    Raises:
        InputError: missing, empty, unreadable or non-STEP/BREP file, or a file with no solid.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError("file not found", p)
    if p.stat().st_size == 0:
        raise InputError("file is empty", p)
    suffix = p.suffix.lower()
    if suffix in STEP_SUFFIXES:
        shape = _read_step(p)
    elif suffix in BREP_SUFFIXES:
        shape = _read_brep(p)
    else:
        raise InputError(f"unsupported file type {suffix or '(none)'} (expected .step, .stp, .brep)", p)
    part = CadPart.from_shape(shape, p)
    if part.n_solids == 0:
        raise InputError("the file holds no solid", p)
    return part
