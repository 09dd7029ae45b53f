"""The last fallback of the meshing chain: OCCT BRepMesh, then pymeshlab isotropic remeshing.

BRepMesh has no maximum edge length (planes come out as long slivers), so its mesh is remeshed to the
wanted edge length. It is 3.5-6x slower than gmsh and less uniform (benchmarks/tessellation.py), and
its normals are those of the triangles, not the exact surface normals; it is used only when every
gmsh strategy failed or ran out of time.

A face that BRepMesh gives no triangle is healed once (``ShapeFix_Face``: gaps between its edges closed
within a tenth of the edge length, the usual fault of a face written by another CAD system, which no
mesher accepts) and meshed alone; the input file is never changed, and the healed face's mesh is not
conformal with its neighbours (the PFH's crack fallback handles that, as for the face-by-face gmsh
mesher).

Before the remeshing, vertices closer than a tenth of the edge length are merged (``MERGE_FRACTION``):
BRepMesh crowds triangles of no size where a face's parametrisation collapses, which the remeshing
otherwise takes minutes over.
"""

from __future__ import annotations

import numpy as np
import pymeshlab
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.ShapeFix import ShapeFix_Face
from OCP.TopAbs import TopAbs_REVERSED
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS_Compound, TopoDS_Face
from scipy.spatial import cKDTree

from ffc_cad.cad.slivers import negligible_face
from ffc_cad.errors import InputError
from ffc_cad.mesh.surface import SurfaceMesh, vertex_normals

__all__ = ["brepmesh_faces"]

_ANGULAR_DEFLECTION = 0.35  # radians; the remeshing sets the edge length, this only keeps curvature
#: BRepMesh vertices closer than this share of the edge length are merged before the remeshing. Where a
#: face's parametrisation collapses (a lofted bump's apex) BRepMesh crowds tens of thousands of triangles
#: with edges of 1e-6 to 1e-2 mm, and pymeshlab's remeshing of those ran for minutes (a generated bump of
#: 1,780 mm2: no result in 5 min of CPU time; merged, 4.5k vertices and 3 s, area within 0.7 %)
MERGE_FRACTION = 0.1


def _triangulation(face: TopoDS_Face) -> tuple[np.ndarray, np.ndarray]:
    """(nodes (k, 3) world coordinates, triangles (m, 3) outward) of an already meshed face."""
    loc = TopLoc_Location()
    tri = BRep_Tool.Triangulation_s(face, loc)
    if tri is None or tri.NbTriangles() == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), np.int64)
    trsf = loc.Transformation()
    nodes = np.array([tri.Node(i).Transformed(trsf).Coord() for i in range(1, tri.NbNodes() + 1)])
    tris = np.array([tri.Triangle(i).Get() for i in range(1, tri.NbTriangles() + 1)], np.int64) - 1
    if face.Orientation() == TopAbs_REVERSED:
        tris = tris[:, ::-1]
    return nodes, tris


def _healed_triangulation(face: TopoDS_Face, target_edge_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """(nodes, triangles) of ``face`` healed by ``ShapeFix_Face`` and meshed alone; empty if that fails.

    The precision is 1 µm and the tolerance may grow to a tenth of the edge length: a gap wider than
    that is a hole in the model, not a fault to paper over.
    """
    fix = ShapeFix_Face(face)
    fix.SetPrecision(1e-3)
    fix.SetMaxTolerance(0.1 * target_edge_mm)
    fix.Perform()
    healed = fix.Face()
    healed.Orientation(face.Orientation())
    BRepMesh_IncrementalMesh(healed, 0.1 * target_edge_mm, False, _ANGULAR_DEFLECTION, False)
    return _triangulation(healed)


def _merged(v: np.ndarray, t: np.ndarray, tol_mm: float) -> pymeshlab.MeshSet:
    """The triangulation in a MeshSet with its vertices closer than ``tol_mm`` merged and the triangles
    that leaves degenerate or doubled removed.

    Args:
        v: (n, 3) float vertices (faces meshed together repeat their shared edge nodes).
        t: (m, 3) int triangles.
        tol_mm: merge distance.
    """
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=v, face_matrix=t.astype(np.int32)))
    ms.meshing_remove_duplicate_vertices()  # faces meshed together share their edge nodes
    ms.meshing_merge_close_vertices(threshold=pymeshlab.PureValue(tol_mm))
    ms.meshing_remove_null_faces()
    ms.meshing_remove_duplicate_faces()
    return ms


def brepmesh_faces(faces: list[TopoDS_Face], numbers: list[int], target_edge_mm: float,
                   where: object = None) -> SurfaceMesh:
    """One outward mesh of the faces at about ``target_edge_mm``, see the module docstring.

    Args:
        faces: the faces, in one compound's order.
        numbers: their ``FaceN``.
        target_edge_mm: the edge length of the remeshing.
        where: the part, for messages.

    Returns:
        the mesh; ``vertex_face`` is the ``FaceN`` of the BRepMesh vertex nearest each vertex.

    Raises:
        InputError: BRepMesh gave no triangle for a face, before or after healing (a face smaller than
            two triangles of the wanted mesh is left out instead, see
            :func:`ffc_cad.cad.slivers.negligible_face`).
    """
    builder, comp = BRep_Builder(), TopoDS_Compound()
    builder.MakeCompound(comp)
    for f in faces:
        builder.Add(comp, f)
    BRepMesh_IncrementalMesh(comp, 0.1 * target_edge_mm, False, _ANGULAR_DEFLECTION, False)
    pts, tris, owner = [], [], []
    offset = 0
    for n, face in zip(numbers, faces):
        nodes, t = _triangulation(face)
        if len(t) == 0:
            if negligible_face(face, target_edge_mm):
                continue  # a sliver smaller than two target triangles: nothing to describe
            nodes, t = _healed_triangulation(face, target_edge_mm)
        if len(t) == 0:
            raise InputError(f"BRepMesh could not mesh Face{n}, even healed", where)
        pts.append(nodes)
        tris.append(t + offset)
        owner.append(np.full(len(nodes), n, np.int64))
        offset += len(nodes)
    if not tris:
        raise InputError(f"BRepMesh could not mesh Face{numbers[0]}", where)
    v, t, own = np.concatenate(pts), np.concatenate(tris), np.concatenate(owner)
    ms = _merged(v, t, MERGE_FRACTION * target_edge_mm)
    ms.meshing_isotropic_explicit_remeshing(targetlen=pymeshlab.PureValue(target_edge_mm), iterations=5)
    m = ms.current_mesh()
    vertices = np.ascontiguousarray(m.vertex_matrix(), dtype=np.float64)
    triangles = np.ascontiguousarray(m.face_matrix(), dtype=np.int64)
    _, nearest = cKDTree(v).query(vertices)
    return SurfaceMesh(vertices=vertices, triangles=triangles, normals=vertex_normals(vertices, triangles),
                       vertex_face=own[nearest])
