"""Read STEP and BREP parts with OCP and name their faces ``FaceN``.

``root`` is the file's single free shape, or, for several free shapes (STEP roots), their compound in
reader order (``STEPControl_Reader.Shape(1..NbShapes)``). ``N`` is the 1-based index of the face in
``TopExp::MapShapes`` order over the solids of ``root`` first (in ``MapShapes(root, SOLID)`` order),
then over the faces that belong to no solid (free shells and faces, e.g. PMI or construction
surfaces), in ``MapShapes(root, FACE)`` order. When ``root`` holds only solids (the usual part) this
is plain ``MapShapes(root, FACE)`` order, i.e. the names FreeCAD shows for a single-solid STEP.
Solids come first because OCCT's STEP writer writes solids before shells: so the numbering survives
a write and re-read (:mod:`ffc_cad.cad.labels`) even for files mixing solids and free faces.
The numbering depends only on the file's topology, so reading a file twice gives the same ``FaceN``.

Lengths: OCCT's STEP reader scales to ``xstep.cascade.unit``; it is set to ``MM`` before every read, so
an inch (or metre) file comes back in millimetres whatever another caller left in that static.
BREP files carry no unit and are taken as millimetres.

Surface models (a STEP of shells or faces with no solid, everyday input for CAE) load too: their faces
are sewn (``BRepBuilderAPI_Sewing``, tolerance :data:`SEW_TOLERANCE_MM`) so that neighbouring faces share
edges (conformal meshes, edge convexity) and carry one consistent orientation, and normals then follow
the faces' orientation. The sewn faces are gathered into one shell in the file's own ``FaceN`` order,
so the numbering is that of the file as read (and as FreeCAD shows it), and a labelled STEP written from
the part reads back under the same numbers. A sewn shell that closes becomes a solid. ``CadPart.surface_model``
says that the part came without a solid; the report states it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from collections.abc import Iterable
from typing import Any

from OCP.BRep import BRep_Builder
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing
from OCP.BRepGProp import BRepGProp
from OCP.BRepTools import BRepTools
from OCP.GeomAbs import GeomAbs_SurfaceType
from OCP.GProp import GProp_GProps
from OCP.Interface import Interface_Static
from OCP.IFSelect import IFSelect_RetDone
from OCP.STEPControl import STEPControl_Controller, STEPControl_Reader
from OCP.ShapeFix import ShapeFix_Solid
from OCP.TopAbs import TopAbs_FACE, TopAbs_SOLID
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS_Compound, TopoDS_Face, TopoDS_Shape, TopoDS_Shell

from ffc_cad.cad._quiet import quiet_stdout
from ffc_cad.cad.occt import IndexedMapOfShape as _ShapeMap
from ffc_cad.cad.occt import as_face
from ffc_cad.errors import InputError

__all__ = ["CadPart", "SEW_TOLERANCE_MM", "face_table", "load_part", "map_faces", "part_from_object"]

#: Sewing tolerance for surface models: STEP exporters leave gaps of ~1e-3..1e-2 mm between the edges
#: of adjacent faces; 0.01 mm closes those without merging any edges a feature of a casting really has.
SEW_TOLERANCE_MM = 0.01

STEP_SUFFIXES = (".step", ".stp")
BREP_SUFFIXES = (".brep", ".brp")


def map_faces(root: TopoDS_Shape) -> list[TopoDS_Face]:
    """Faces of ``root`` in ``FaceN`` order (see the module docstring): solids' faces first.

    Args:
        root: any shape.

    Returns:
        the distinct faces, ``result[i]`` being ``Face{i+1}`` (each with its orientation in ``root``).
    """
    solids, fmap = _ShapeMap(), _ShapeMap()
    TopExp.MapShapes_s(root, TopAbs_SOLID, solids)
    for i in range(1, solids.Extent() + 1):
        TopExp.MapShapes_s(solids.FindKey(i), TopAbs_FACE, fmap)  # Add skips faces already mapped
    TopExp.MapShapes_s(root, TopAbs_FACE, fmap)  # then the faces of no solid, in their own order
    return [as_face(fmap.FindKey(i)) for i in range(1, fmap.Extent() + 1)]


def count_solids(root: TopoDS_Shape) -> int:
    """Number of distinct solids under ``root``."""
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
        surface_model: the input had faces but no solid (its faces were sewn, see the module docstring).
        original_faces: for a surface model, the faces before sewing (``FaceN`` order), so that face
            objects of the caller's shape still name faces of the part.
    """

    path: Path | None
    shape: TopoDS_Shape
    faces: list[TopoDS_Face]
    n_solids: int
    surface_model: bool = False
    original_faces: list[TopoDS_Face] | None = None

    @property
    def source_faces(self) -> list[TopoDS_Face]:
        """The faces as the caller gave them, ``FaceN`` order: before sewing, for a surface model."""
        return self.original_faces if self.original_faces is not None else self.faces

    @classmethod
    def from_shape(cls, shape: TopoDS_Shape, path: Path | None = None) -> "CadPart":
        """Wrap an in-memory shape, numbering its faces ``FaceN`` (no check for solids)."""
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
    """The single shape itself, or the compound of several in the given order."""
    if len(shapes) == 1:
        return shapes[0]
    builder = BRep_Builder()
    comp = TopoDS_Compound()
    builder.MakeCompound(comp)
    for s in shapes:
        builder.Add(comp, s)
    return comp


def sew_surface_model(root: TopoDS_Shape, tolerance_mm: float = SEW_TOLERANCE_MM) -> TopoDS_Shape:
    """Sew the faces of a shape with no solid into one shell (or a solid, if the shell closes).

    Args:
        root: a shell, face or compound of them.
        tolerance_mm: the sewing tolerance.

    Returns:
        one shell holding the sewn faces in ``map_faces(root)`` order (so ``FaceN`` stays that of
        ``root``), or a solid bounded by it when sewing left no free edge.
    """
    original = map_faces(root)
    sewing = BRepBuilderAPI_Sewing(tolerance_mm)
    for face in original:
        sewing.Add(face)
    with quiet_stdout():
        sewing.Perform()
    builder = BRep_Builder()
    shell = TopoDS_Shell()
    builder.MakeShell(shell)
    seen = _ShapeMap()
    for face in original:
        sewn = sewing.Modified(face) if sewing.IsModified(face) else face
        sewn_face = as_face(sewn)
        if seen.Contains(sewn_face):
            continue  # a duplicate face: sewing merged it with an earlier one
        seen.Add(sewn_face)
        builder.Add(shell, sewn_face)
    # a shell whose every edge is shared by two faces encloses a volume: make it a solid, oriented
    # outward by ShapeFix (an inward shell would give a solid of negative volume)
    if sewing.NbFreeEdges() == 0 and sewing.NbMultipleEdges() == 0 and seen.Extent() > 1:
        shell.Closed(True)
        maker = BRepBuilderAPI_MakeSolid(shell)
        if maker.IsDone():
            fix = ShapeFix_Solid(maker.Solid())
            fix.Perform()
            solid = fix.Solid()
            if not solid.IsNull() and count_solids(solid) == 1:
                return solid
    return shell


def set_session_unit_mm() -> None:
    """Make OCCT's data exchange convert lengths to millimetres (process-global static).

    Raises:
        RuntimeError: the static does not exist (OCCT changed).
    """
    STEPControl_Controller.Init_s()  # the static exists only once the STEP controller is initialised
    if not Interface_Static.SetCVal_s("xstep.cascade.unit", "MM"):
        raise RuntimeError("OCCT static xstep.cascade.unit does not exist")


def _read_step(path: Path) -> TopoDS_Shape:
    set_session_unit_mm()
    reader = STEPControl_Reader()
    with quiet_stdout():
        status = reader.ReadFile(str(path))
        if status != IFSelect_RetDone:
            raise InputError("not a readable STEP file (syntax error, truncated or not STEP)", path)
        reader.TransferRoots()
    shapes = [reader.Shape(i) for i in range(1, reader.NbShapes() + 1)]
    shapes = [s for s in shapes if not s.IsNull()]
    if not shapes:
        raise InputError("the STEP file holds no shape", path)
    return _compound(shapes)


def _read_brep(path: Path) -> TopoDS_Shape:
    shape = TopoDS_Shape()
    with quiet_stdout():
        ok = BRepTools.Read_s(shape, str(path), BRep_Builder())
    if not ok or shape.IsNull():
        raise InputError("not a readable BREP file", path)
    return shape


def load_part(path: str | Path) -> CadPart:
    """Read a STEP (AP203/214/242) or BREP file; lengths in millimetres.

    OCCT's transfer statistics are kept off stdout.

    Args:
        path: a ``.step``/``.stp`` or ``.brep``/``.brp`` file.

    Returns:
        the part; several STEP roots become their compound in reader order.

    Raises:
        InputError: missing, empty, unreadable or non-STEP/BREP file, or a file with neither a solid nor
            a face.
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
    return _solid_or_sewn(shape, p, "the file")


def _solid_or_sewn(shape: TopoDS_Shape, path: Path | None, what: str) -> CadPart:
    """The part of ``shape``; a shape with faces but no solid is sewn into a surface model."""
    part = CadPart.from_shape(shape, path)
    if part.n_solids > 0:
        return part
    if part.n_faces == 0:
        raise InputError(f"{what} holds neither a solid nor a face", path)
    sewn = CadPart.from_shape(sew_surface_model(shape), path)
    if sewn.n_faces != part.n_faces:
        raise InputError(f"{what} is a surface model whose faces could not be sewn "
                         f"({part.n_faces} faces, {sewn.n_faces} after sewing)", path)
    sewn.surface_model = True
    sewn.original_faces = part.faces
    return sewn


_SURFACE_NAMES = {
    GeomAbs_SurfaceType.GeomAbs_Plane: "plane",
    GeomAbs_SurfaceType.GeomAbs_Cylinder: "cylinder",
    GeomAbs_SurfaceType.GeomAbs_Cone: "cone",
    GeomAbs_SurfaceType.GeomAbs_Sphere: "sphere",
    GeomAbs_SurfaceType.GeomAbs_Torus: "torus",
    GeomAbs_SurfaceType.GeomAbs_BezierSurface: "bezier",
    GeomAbs_SurfaceType.GeomAbs_BSplineSurface: "bspline",
    GeomAbs_SurfaceType.GeomAbs_SurfaceOfRevolution: "revolution",
    GeomAbs_SurfaceType.GeomAbs_SurfaceOfExtrusion: "extrusion",
    GeomAbs_SurfaceType.GeomAbs_OffsetSurface: "offset",
    GeomAbs_SurfaceType.GeomAbs_OtherSurface: "other",
}


def surface_type(face: TopoDS_Face) -> str:
    """``plane``, ``cylinder``, ``cone``, ``sphere``, ``torus``, ``bspline``, ``bezier``, ``revolution``,
    ``extrusion``, ``offset`` or ``other``."""
    return _SURFACE_NAMES.get(BRepAdaptor_Surface(face).GetType(), "other")


def face_table(part: CadPart) -> list[dict[str, Any]]:
    """One row per face, in ``FaceN`` order.

    Args:
        part: the part.

    Returns:
        dicts with ``name`` (``"FaceN"``), ``surface`` (see :func:`surface_type`), ``area_mm2`` (float)
        and ``centre_mm`` (``[x, y, z]``, the face's centre of area).
    """
    rows = []
    for i, face in enumerate(part.faces, start=1):
        props = GProp_GProps()
        BRepGProp.SurfaceProperties_s(face, props)
        c = props.CentreOfMass()
        rows.append(
            {
                "name": f"Face{i}",
                "surface": surface_type(face),
                "area_mm2": float(props.Mass()),
                "centre_mm": [float(c.X()), float(c.Y()), float(c.Z())],
            }
        )
    return rows


def _as_topods(obj: Any) -> TopoDS_Shape | None:
    """The OCP shape behind ``obj`` (a TopoDS_Shape or anything with a ``.wrapped`` one), else None."""
    if isinstance(obj, TopoDS_Shape):
        return obj
    wrapped = getattr(obj, "wrapped", None)
    return wrapped if isinstance(wrapped, TopoDS_Shape) else None


def part_from_object(obj: Any) -> CadPart:
    """A part from an in-memory object, duck-typed (cadquery is never imported).

    Accepted: an OCP ``TopoDS_Shape``; a build123d or cadquery ``Shape`` (its ``.wrapped``); a cadquery
    ``Workplane`` (its ``.vals()``: one value is used as is, several become their compound in order);
    a list/tuple of any of these (their compound in order).

    Args:
        obj: the object.

    Returns:
        the part, ``path`` None.

    Raises:
        InputError: an unsupported object, an empty or null shape, or a shape with neither a solid nor a
            face.
    """
    kind = type(obj).__name__
    shape = _as_topods(obj)
    if shape is None:
        items: Iterable[Any] | None = None
        if callable(getattr(obj, "vals", None)):
            items = obj.vals()
        elif isinstance(obj, (list, tuple)):
            items = obj
        if items is not None:
            shapes = [_as_topods(o) for o in items]
            if not shapes or any(s is None for s in shapes):
                raise InputError(f"cannot use a {kind} as a part: it holds no shape or a non-shape value")
            shape = _compound(shapes)  # type: ignore[arg-type]
    if shape is None:
        raise InputError(f"cannot use a {kind} as a part (expected a TopoDS_Shape, a Shape or a Workplane)")
    if shape.IsNull():
        raise InputError(f"the {kind} is a null shape")
    return _solid_or_sewn(shape, None, f"the {kind}")
