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

gmsh can loop for ever on some B-spline faces (seen on a generated bump: no error, no end). So the
meshing runs in a forked child process watched by a timeout (``FFC_MESH_TIMEOUT`` seconds, default
60): a face that does not mesh in time is an ``InputError`` naming it, never a hung command.
"""

from __future__ import annotations

import math
import os
import signal
import tempfile
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass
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
from OCP.TopoDS import TopoDS_Compound, TopoDS_Face
from scipy.optimize import linear_sum_assignment

from ffc_cad.cad._quiet import quiet_stdout
from ffc_cad.cad.reader import CadPart
from ffc_cad.errors import InputError
from ffc_cad.mesh.surface import SurfaceMesh, vertex_normals

__all__ = ["tessellate_faces", "GMSH_OPTIONS"]

_GMSH_LOCK = threading.Lock()
_DEFAULT_TIMEOUT_S = 60.0
_SAMPLES_PER_FACE = 9  # triangles per face whose normal is checked against the exact surface normal

#: gmsh options of every call (sizes are set from ``target_edge_mm``). Smoothing off: measured to cost
#: 35% of the time for a cv gain of 0.004. One thread: with MaxNumThreads2D=2 (surfaces meshed in
#: parallel, ~1.5x faster on small selections) about one test run in five gave a mesh with 2 more nodes,
#: i.e. the output was not deterministic.
GMSH_OPTIONS: dict[str, float] = {
    "General.Terminal": 0,
    "General.Verbosity": 1,
    "Mesh.Algorithm": 6,
    "Mesh.MeshSizeFromCurvature": 0,
    "Mesh.MeshSizeExtendFromBoundary": 1,
    "Mesh.Smoothing": 0,
    "Mesh.MaxNumThreads2D": 1,
}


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
                    part: CadPart) -> dict[int, int]:
    """gmsh surface tag -> FaceN, by area and centre of area (an optimal assignment, then verified)."""
    if len(tags) != len(faces):
        raise InputError(f"gmsh imported {len(tags)} surfaces for {len(faces)} selected faces "
                         f"({_names(numbers)})", part.path)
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
        raise InputError(f"cannot match gmsh surfaces to {_names(np.array(numbers)[rows[bad]])}", part.path)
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
                    part: CadPart) -> tuple[np.ndarray, list[_FaceMesh]]:
    """Mesh the BREP compound; return node coordinates (k, 3) and each face's triangles and normals."""
    _ensure_gmsh()
    gmsh.clear()
    gmsh.model.add("ffc")
    try:
        with quiet_stdout():
            gmsh.model.occ.importShapes(str(brep), highestDimOnly=True)
            gmsh.model.occ.synchronize()
    except Exception as exc:  # gmsh raises a bare Exception with its last error message
        raise InputError(f"gmsh could not import {_names(numbers)}: {exc}", part.path) from None
    tags = sorted(t for _, t in gmsh.model.getEntities(2))
    xmin, ymin, zmin, xmax, ymax, zmax = gmsh.model.getBoundingBox(-1, -1)
    scale = max(math.dist((xmin, ymin, zmin), (xmax, ymax, zmax)), 1e-9)
    tag_face = _match_surfaces(faces, numbers, tags, scale, part)
    for key, value in GMSH_OPTIONS.items():
        gmsh.option.setNumber(key, value)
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
        raise InputError(f"gmsh could not mesh {what}{': ' + error if error else ''}", part.path)
    return xyz.reshape(-1, 3), per_face


def mesh_timeout_s() -> float:
    """Seconds one gmsh call may take: ``FFC_MESH_TIMEOUT`` or 60."""
    try:
        return max(1.0, float(os.environ.get("FFC_MESH_TIMEOUT", _DEFAULT_TIMEOUT_S)))
    except ValueError:
        return _DEFAULT_TIMEOUT_S


def _mesh_watched(brep: Path, numbers: list[int], faces: list[TopoDS_Face], target: float,
                  part: CadPart) -> tuple[np.ndarray, list[_FaceMesh]]:
    """:func:`_mesh_with_gmsh` in a forked child, killed after :func:`mesh_timeout_s`."""
    out = brep.with_suffix(".npz")
    err = brep.with_suffix(".err")
    pid = os.fork()
    if pid == 0:  # the child: mesh, write the arrays, leave without running any exit handler
        code = 0
        try:
            xyz, per_face = _mesh_with_gmsh(brep, numbers, faces, target, part)
            arrays: dict[str, np.ndarray] = {"xyz": xyz, "numbers": np.array([f.number for f in per_face])}
            for i, f in enumerate(per_face):
                arrays[f"t{i}"], arrays[f"i{i}"], arrays[f"n{i}"] = f.triangles, f.interior, f.exact_normals
            np.savez(out, **arrays)
        except InputError as exc:
            err.write_text(str(exc))
            code = 3
        except BaseException as exc:  # noqa: BLE001 - reported by the parent
            err.write_text(f"gmsh failed on {_names(numbers)}: {exc.__class__.__name__}: {exc}")
            code = 4
        os._exit(code)
    deadline = time.monotonic() + mesh_timeout_s()
    status = None
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        time.sleep(0.005)
    else:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        raise InputError(f"gmsh did not finish meshing {_names(numbers)} within {mesh_timeout_s():.0f} s "
                         "(set FFC_MESH_TIMEOUT to allow more)", part.path)
    if err.exists():
        raise InputError(err.read_text().split(": ", 1)[-1] if part.path else err.read_text(), part.path)
    if not out.exists() or os.WEXITSTATUS(status or 0) != 0:
        raise InputError(f"gmsh crashed while meshing {_names(numbers)}", part.path)
    with np.load(out) as z:
        per_face = [_FaceMesh(int(n), z[f"t{i}"], z[f"i{i}"], z[f"n{i}"]) for i, n in enumerate(z["numbers"])]
        return z["xyz"], per_face


def tessellate_faces(part: CadPart, face_numbers: Iterable[int], target_edge_mm: float = 0.5) -> SurfaceMesh:
    """One conformal, near-uniform triangle mesh of the selected faces, oriented out of the solid.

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

    Returns:
        the mesh: ``vertices (n, 3) float``, ``triangles (m, 3) int`` counter-clockwise seen from
        outside, ``normals (n, 3) float`` outward, ``vertex_face (n,) int`` the ``FaceN`` of each vertex
        (a vertex on an edge shared by two selected faces carries the smaller ``FaceN``). The same input
        gives the same output.

    Raises:
        InputError: no faces, a face number out of range, a bad target, or a face gmsh cannot mesh
            or does not mesh within :func:`mesh_timeout_s` (the message names the face).
    """
    numbers = sorted({int(n) for n in face_numbers})
    if not numbers:
        raise InputError("no faces selected for tessellation", part.path)
    if not (math.isfinite(target_edge_mm) and target_edge_mm > 0):
        raise InputError(f"target edge length must be > 0 mm, got {target_edge_mm}", part.path)
    faces = [part.face(n) for n in numbers]
    builder, comp = BRep_Builder(), TopoDS_Compound()
    builder.MakeCompound(comp)
    for f in faces:
        builder.Add(comp, f)  # each face keeps its orientation in the solid
    with _GMSH_LOCK, tempfile.TemporaryDirectory(prefix="ffc-tess-") as tmp:
        brep = Path(tmp) / "faces.brep"
        BRepTools.Write_s(comp, str(brep))
        xyz, per_face = _mesh_watched(brep, numbers, faces, float(target_edge_mm), part)
    by_number = dict(zip(numbers, faces))
    for fm in per_face:
        if _outward_sign(by_number[fm.number], xyz, fm.triangles) < 0:
            fm.triangles = fm.triangles[:, [0, 2, 1]]
    return _assemble(xyz, per_face)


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
