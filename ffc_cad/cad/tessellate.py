"""Dense, near-uniform, conformal triangle meshes of selected B-rep faces (gmsh Frontal-Delaunay).

BRepMesh has no maximum edge length (planes come out as long slivers), so the selected faces are
handed to gmsh as one BREP compound: faces that share a B-rep edge share that gmsh curve, hence the
same mesh nodes, and the result is one conformal mesh. Measured (benchmarks/tessellation.py, a
5-face boss, 23k vertices at 0.25 mm): gmsh Algorithm 6 (Frontal-Delaunay) without smoothing gives
edge cv 0.054 in ~0.6-1.1 s (load-dependent); Algorithm 5 (Delaunay) is 2x faster but cv 0.18, or
cv 0.16 at 3x the cost with smoothing; BRepMesh + pymeshlab isotropic remeshing is 3.5-6x slower,
cv 0.13, max edge 1.8-2x the target.

gmsh is one global state per process: every call runs under a lock, initialises gmsh once and clears
its model. gmsh surface tags are mapped back to ``FaceN`` by area and centre of area, never by order.

gmsh can loop for ever on some B-spline faces (seen on a generated bump: no error, no end), and this
module meshes in the calling process. The pipeline therefore runs it in spawned worker processes
under a CPU-time budget, with a chain of fallbacks (:class:`MeshStrategy`; see
:mod:`ffc_cad.featurejobs` and :mod:`ffc_cad.workers`).
"""

from __future__ import annotations

import math
import tempfile
import threading
from collections.abc import Iterable
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import OCP  # noqa: F401  # OCP before gmsh: gmsh carries its own OCCT with hidden symbols
import gmsh
import numpy as np
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepGProp import BRepGProp, BRepGProp_Face
from OCP.BRepTools import BRepTools
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
from OCP.gp import gp_Pnt, gp_Vec
from OCP.GProp import GProp_GProps
from OCP.TopAbs import TopAbs_FACE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS_Compound, TopoDS_Face, TopoDS_Shape
from scipy.optimize import linear_sum_assignment

from ffc_cad.cad._quiet import quiet_stdout
from ffc_cad.cad.occt import as_face
from ffc_cad.cad.reader import CadPart
from ffc_cad.cad.slivers import face_area, negligible_face
from ffc_cad.errors import InputError
from ffc_cad.mesh.surface import SurfaceMesh, vertex_normals

__all__ = ["tessellate_faces", "mesh_brep", "write_faces_brep", "face_area", "check_target", "MeshStrategy", "MESH_CHAIN", "GMSH_OPTIONS"]

_GMSH_LOCK = threading.Lock()
_SAMPLES_PER_FACE = 9  # triangles per face whose normal is checked against the exact surface normal

#: gmsh options of every call (sizes are set from ``target_edge_mm``). Smoothing off: measured to cost
#: 35% of the time for a cv gain of 0.004. One thread: with MaxNumThreads2D=2 (surfaces meshed in
#: parallel, ~1.5x faster on small selections) about one test run in five gave a mesh with 2 more nodes,
#: i.e. the output was not deterministic.
GMSH_OPTIONS: dict[str, float] = {
    "General.Terminal": 0,
    "General.Verbosity": 1,
    "Mesh.MeshSizeFromCurvature": 0,
    "Mesh.MeshSizeExtendFromBoundary": 1,
    "Mesh.Smoothing": 0,
    "Mesh.MaxNumThreads2D": 1,
}


class MeshStrategy(str, Enum):
    """One way of meshing a feature's faces; :data:`MESH_CHAIN` tries them in order."""

    FRONTAL_DELAUNAY = "gmsh-frontal-delaunay"  #: gmsh algorithm 6, all faces at once: conformal, uniform
    DELAUNAY = "gmsh-delaunay"  #: gmsh algorithm 5, all faces at once: another code path, 2x faster, cv 0.18
    PER_FACE = "gmsh-per-face"  #: gmsh algorithm 1 (MeshAdapt, the most robust, 4x slower) face by face;
    #: not conformal across edges (the PFH's crack fallback handles that)
    BREPMESH = "occt-brepmesh"  #: OCCT BRepMesh, then pymeshlab isotropic remeshing to the edge length


#: the fallback chain of the pipeline, first choice first
MESH_CHAIN: tuple[MeshStrategy, ...] = (MeshStrategy.FRONTAL_DELAUNAY, MeshStrategy.DELAUNAY,
                                        MeshStrategy.PER_FACE, MeshStrategy.BREPMESH)
_GMSH_ALGORITHM = {MeshStrategy.FRONTAL_DELAUNAY: 6, MeshStrategy.DELAUNAY: 5, MeshStrategy.PER_FACE: 1}


def _ensure_gmsh() -> None:
    if not gmsh.isInitialized():
        # interruptible=False: gmsh would otherwise reset Python's SIGINT handler
        gmsh.initialize(readConfigFiles=False, interruptible=False)
    gmsh.option.setNumber("General.Terminal", 0)


def _face_props(face: TopoDS_Face) -> tuple[float, np.ndarray]:
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props)
    c = props.CentreOfMass()
    return float(props.Mass()), np.array([c.X(), c.Y(), c.Z()])


def _match_surfaces(faces: list[TopoDS_Face], numbers: list[int], tags: list[int], scale: float,
                    where: object) -> dict[int, int]:
    """gmsh surface tag -> FaceN, by area and centre of area (an optimal assignment, then verified)."""
    if len(tags) != len(faces):
        raise InputError(f"gmsh imported {len(tags)} surfaces for {len(faces)} selected faces "
                         f"({_names(numbers)})", where)
    ours = [_face_props(f) for f in faces]
    a_ours = np.array([a for a, _ in ours])
    c_ours = np.array([c for _, c in ours])
    a_gm = np.array([gmsh.model.occ.getMass(2, t) for t in tags])
    c_gm = np.array([gmsh.model.occ.getCenterOfMass(2, t) for t in tags])
    cost = (np.linalg.norm(c_ours[:, None, :] - c_gm[None, :, :], axis=2) / scale
            + np.abs(a_ours[:, None] - a_gm[None, :]) / np.maximum(a_ours[:, None], 1e-12))
    rows, cols = linear_sum_assignment(cost)
    bad = cost[rows, cols] > 1e-4  # both sides compute GProp on the same geometry: agreement is ~1e-12
    if bad.any():
        raise InputError(f"cannot match gmsh surfaces to {_names(np.array(numbers)[rows[bad]])}", where)
    return {tags[c]: numbers[r] for r, c in zip(rows, cols)}


def _names(numbers: Iterable[int]) -> str:
    return ", ".join(f"Face{int(n)}" for n in numbers)


def _outward_sign(face: TopoDS_Face, v: np.ndarray, tri: np.ndarray) -> int:
    """+1 if the triangles of ``face`` point out of the solid, -1 if they point in (0: undecided).

    Compares each sampled triangle's normal with the exact surface normal at the centroid's projection;
    ``BRepGProp_Face.Normal`` already reverses the normal of a REVERSED face, i.e. it points outward.
    """
    picks = np.unique(np.linspace(0, len(tri) - 1, min(_SAMPLES_PER_FACE, len(tri))).astype(np.int64))
    p = v[tri[picks]]
    centroids = p.mean(axis=1)
    tri_n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    surface = BRep_Tool.Surface_s(face)
    gface = BRepGProp_Face(face)
    votes = 0.0
    for c, tn in zip(centroids, tri_n):  # a few samples per face, not a loop over vertices
        proj = GeomAPI_ProjectPointOnSurf(gp_Pnt(*c), surface)
        if proj.NbPoints() == 0:
            continue
        u, w = proj.LowerDistanceParameters()
        pnt, vec = gp_Pnt(), gp_Vec()
        gface.Normal(u, w, pnt, vec)
        n = np.array([vec.X(), vec.Y(), vec.Z()])
        norm = np.linalg.norm(n) * np.linalg.norm(tn)
        if norm > 0:  # singular points (apex, pole) give a zero normal: no vote
            votes += float(np.dot(n, tn) / norm)
    return int(np.sign(votes))


@dataclass
class _FaceMesh:
    """One face's share of the gmsh mesh (rows index the node array).

    Attributes:
        number: the FaceN.
        triangles: (m, 3) int node rows.
        interior: (k,) int node rows strictly inside the face.
        exact_normals: (k, 3) float exact surface normals at ``interior`` (gmsh, sign not trusted).
    """

    number: int
    triangles: np.ndarray
    interior: np.ndarray
    exact_normals: np.ndarray


def _mesh_with_gmsh(brep: Path, numbers: list[int], faces: list[TopoDS_Face], target: float,
                    where: object, algorithm: int = 6) -> tuple[np.ndarray, list[_FaceMesh]]:
    """Mesh the BREP compound; return node coordinates (k, 3) and each face's triangles and normals."""
    _ensure_gmsh()
    gmsh.clear()
    gmsh.model.add("ffc")
    try:
        with quiet_stdout():
            gmsh.model.occ.importShapes(str(brep), highestDimOnly=True)
            gmsh.model.occ.synchronize()
    except Exception as exc:  # gmsh raises a bare Exception with its last error message
        raise InputError(f"gmsh could not import {_names(numbers)}: {exc}", where) from None
    tags = sorted(t for _, t in gmsh.model.getEntities(2))
    xmin, ymin, zmin, xmax, ymax, zmax = gmsh.model.getBoundingBox(-1, -1)
    scale = max(math.dist((xmin, ymin, zmin), (xmax, ymax, zmax)), 1e-9)
    tag_face = _match_surfaces(faces, numbers, tags, scale, where)
    for key, value in GMSH_OPTIONS.items():
        gmsh.option.setNumber(key, value)
    gmsh.option.setNumber("Mesh.Algorithm", algorithm)
    gmsh.option.setNumber("Mesh.MeshSizeMax", target)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 0.8 * target)
    error = ""
    try:
        with quiet_stdout():
            gmsh.model.mesh.generate(2)
    except Exception as exc:
        error = str(exc)
    node_tags, xyz, _ = gmsh.model.mesh.getNodes()
    lut = np.full(int(node_tags.max()) + 1 if len(node_tags) else 1, -1, dtype=np.int64)
    lut[node_tags.astype(np.int64)] = np.arange(len(node_tags))
    per_face: list[_FaceMesh] = []
    failed: list[int] = []
    for tag in tags:
        types, _, enodes = gmsh.model.mesh.getElements(2, tag)
        tris = [n for t, n in zip(types, enodes) if t == 2]  # 2 = 3-node triangle
        if not tris or len(tris[0]) == 0 or len(types) != 1:
            failed.append(tag_face[tag])
            continue
        inner, _, uv = gmsh.model.mesh.getNodes(2, tag, includeBoundary=False, returnParametricCoord=True)
        normals = np.asarray(gmsh.model.getNormal(tag, uv), dtype=np.float64).reshape(-1, 3) if len(inner) else \
            np.zeros((0, 3))
        per_face.append(_FaceMesh(tag_face[tag], lut[tris[0].astype(np.int64).reshape(-1, 3)],
                                  lut[inner.astype(np.int64)], normals))
    if failed or error:
        what = _names(sorted(failed)) if failed else _names(numbers)
        raise InputError(f"gmsh could not mesh {what}{': ' + error if error else ''}", where)
    return xyz.reshape(-1, 3), per_face


def tessellate_faces(part: CadPart, face_numbers: Iterable[int], target_edge_mm: float,
                     strategy: MeshStrategy = MeshStrategy.FRONTAL_DELAUNAY) -> SurfaceMesh:
    """One conformal, near-uniform triangle mesh of the selected faces, oriented out of the solid.

    Runs in the calling process with one strategy and no time limit; the pipeline runs
    :func:`mesh_brep` in watched worker processes with the whole :data:`MESH_CHAIN` instead.

    Vertex normals: inside a face, the exact surface normal at the node (gmsh evaluates it at the node's
    (u, v) in one vectorised call per face), signed like that face's outward triangles; on the edges
    and corners shared by two faces, where the exact normal jumps, the area-weighted normal of the
    oriented triangles (:func:`ffc_cad.mesh.surface.vertex_normals`), i.e. their bisector. Measured at
    0.5 mm edges, area-weighted normals alone are off the exact ones by up to 1.5 degrees on r = 1.5-2 mm
    holes and fillets (median 0.2); exact ones cost ~1 ms per face.

    Args:
        part: the part.
        face_numbers: the 1-based ``FaceN`` to mesh (order and repeats do not matter).
        target_edge_mm: target edge length; gmsh sizes are clamped to [0.8, 1] x this.
        strategy: how to mesh (:class:`MeshStrategy`).

    Returns:
        the mesh: ``vertices (n, 3) float``, ``triangles (m, 3) int`` counter-clockwise seen from
        outside, ``normals (n, 3) float`` outward, ``vertex_face (n,) int`` the ``FaceN`` of each vertex
        (a vertex on an edge shared by two selected faces carries the smaller ``FaceN``). The same input
        gives the same output.

    Raises:
        InputError: no faces, a face number out of range, a bad target, or a face the strategy cannot
            mesh (the message names the face).
    """
    numbers = sorted({int(n) for n in face_numbers})
    check_target(target_edge_mm, part.path)
    if not numbers:
        raise InputError("no faces selected for tessellation", part.path)
    faces = [part.face(n) for n in numbers]
    with tempfile.TemporaryDirectory(prefix="ffc-tess-") as tmp:
        brep = write_faces_brep(faces, Path(tmp) / "faces.brep")
        return mesh_brep(brep, numbers, float(target_edge_mm), strategy, part.path)


def check_target(target_edge_mm: float, where: object) -> None:
    """Raise ``InputError`` unless the edge length is finite and > 0."""
    if not (math.isfinite(target_edge_mm) and target_edge_mm > 0):
        raise InputError(f"target edge length must be > 0 mm, got {target_edge_mm}", where)


def write_faces_brep(faces: list[TopoDS_Face], path: Path) -> Path:
    """Write the faces as one BREP compound (each keeps its orientation in the solid); returns ``path``."""
    builder, comp = BRep_Builder(), TopoDS_Compound()
    builder.MakeCompound(comp)
    for f in faces:
        builder.Add(comp, f)
    BRepTools.Write_s(comp, str(path))
    return path


def _read_faces_brep(path: Path) -> list[TopoDS_Face]:
    shape = TopoDS_Shape()
    BRepTools.Read_s(shape, str(path), BRep_Builder())
    out: list[TopoDS_Face] = []
    exp = TopExp_Explorer(shape, TopAbs_FACE)
    while exp.More():  # the order they were added in
        out.append(as_face(exp.Current()))
        exp.Next()
    return out


def mesh_brep(brep: Path, numbers: list[int], target_edge_mm: float, strategy: MeshStrategy,
              where: object = None) -> SurfaceMesh:
    """Mesh a compound written by :func:`write_faces_brep` (face ``i`` is ``FaceN = numbers[i]``).

    This is what a pipeline worker process runs (see :func:`tessellate_faces` for the result).

    Args:
        brep: the compound's file.
        numbers: sorted ``FaceN`` of its faces, in order.
        target_edge_mm: the edge length.
        strategy: see :class:`MeshStrategy`.
        where: the part, for messages.

    Raises:
        InputError: the strategy could not mesh a face (named).
    """
    check_target(target_edge_mm, where)
    faces = _read_faces_brep(Path(brep))
    if len(faces) != len(numbers):
        raise InputError(f"the face file holds {len(faces)} faces, not {len(numbers)}", where)
    strategy = MeshStrategy(strategy)
    if strategy is MeshStrategy.BREPMESH:
        from ffc_cad.cad.brepmesh import brepmesh_faces

        return brepmesh_faces(faces, numbers, target_edge_mm, where)
    algorithm = _GMSH_ALGORITHM[strategy]
    with _GMSH_LOCK:
        if strategy is MeshStrategy.PER_FACE:
            with tempfile.TemporaryDirectory(prefix="ffc-faces-") as tmp:  # jobs may share brep's folder
                xyz, per_face = _mesh_face_by_face(Path(tmp), numbers, faces, target_edge_mm, where, algorithm)
        else:
            xyz, per_face = _mesh_with_gmsh(Path(brep), numbers, faces, target_edge_mm, where, algorithm)
    by_number = dict(zip(numbers, faces))
    for fm in per_face:
        if _outward_sign(by_number[fm.number], xyz, fm.triangles) < 0:
            fm.triangles = fm.triangles[:, [0, 2, 1]]
    return _assemble(xyz, per_face)


def _mesh_face_by_face(tmp: Path, numbers: list[int], faces: list[TopoDS_Face], target: float, where: object,
                       algorithm: int) -> tuple[np.ndarray, list[_FaceMesh]]:
    """Each face meshed alone: nodes on shared edges are not shared (a cracked, non-conformal mesh)."""
    blocks: list[np.ndarray] = []
    per_face: list[_FaceMesh] = []
    offset = 0
    for n, face in zip(numbers, faces):
        one = write_faces_brep([face], tmp / f"face{n}.brep")
        try:
            xyz, (fm,) = _mesh_with_gmsh(one, [n], [face], target, where, algorithm)
        except InputError:
            if negligible_face(face, target) and len(numbers) > 1:
                continue
            raise
        blocks.append(xyz)
        per_face.append(_FaceMesh(n, fm.triangles + offset, fm.interior + offset, fm.exact_normals))
        offset += len(xyz)
    if not blocks:
        raise InputError(f"gmsh could not mesh {_names(numbers)}", where)
    return np.concatenate(blocks), per_face


def _assemble(xyz: np.ndarray, per_face: list[_FaceMesh]) -> SurfaceMesh:
    """Keep used nodes, merge coincident ones (a safety net: gmsh shares them already), set normals."""
    tri = np.concatenate([fm.triangles for fm in per_face])
    tri_face = np.concatenate([np.full(len(fm.triangles), fm.number, dtype=np.int64) for fm in per_face])
    used, inverse = np.unique(tri.ravel(), return_inverse=True)
    pts = xyz[used]
    scale = max(float(np.ptp(pts, axis=0).max()), 1.0)
    key = np.round(pts / (scale * 1e-9)).astype(np.int64)  # equal to ~1e-9 of the size: the same point
    _, first, merge = np.unique(key, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)  # keep gmsh's node order: deterministic and spatially coherent
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    vertices = pts[first[order]]
    node_to_vertex = np.full(len(xyz), -1, dtype=np.int64)
    node_to_vertex[used] = rank[merge.ravel()]
    tri = node_to_vertex[tri]
    keep = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 2] != tri[:, 0])
    tri, tri_face = tri[keep], tri_face[keep]
    vertex_face = np.full(len(vertices), np.iinfo(np.int64).max, dtype=np.int64)
    np.minimum.at(vertex_face, tri.ravel(), np.repeat(tri_face, 3))
    normals = vertex_normals(vertices, tri)
    for fm in per_face:  # exact normals inside each face, signed like its (outward) triangles
        idx = node_to_vertex[fm.interior]
        ok = (idx >= 0) & (np.abs(np.linalg.norm(fm.exact_normals, axis=1) - 1.0) < 1e-6)
        idx, exact = idx[ok], fm.exact_normals[ok]
        if len(idx):
            sign = 1.0 if np.einsum("ij,ij->", normals[idx], exact) >= 0 else -1.0
            normals[idx] = sign * exact
    return SurfaceMesh(
        vertices=np.ascontiguousarray(vertices, dtype=np.float64),
        triangles=np.ascontiguousarray(tri, dtype=np.int64),
        normals=normals,
        vertex_face=vertex_face,
    )
