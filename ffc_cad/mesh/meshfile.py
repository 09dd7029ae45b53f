"""STL / OBJ / PLY input: a cleaned, near-uniform, outward-oriented :class:`SurfaceMesh`.

Uses pymeshlab only (no CAD kernel). A mesh file has no B-rep faces, so ``vertex_face`` is all 0.

Orientation: a closed mesh (every edge shared by exactly two triangles) is made coherent and then
flipped if needed so that its signed volume is positive, i.e. normals point out. An open mesh has no
inside, so the file's own winding is kept as it is (counter-clockwise seen from outside, as STL says).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ffc_cad.errors import InputError
from ffc_cad.extras import Extra, require
from ffc_cad.mesh.surface import SurfaceMesh, edge_lengths, vertex_normals

__all__ = ["MESH_SUFFIXES", "load_mesh_file", "needs_remeshing", "signed_volume"]

MESH_SUFFIXES = (".stl", ".obj", ".ply")
#: remesh when the mean edge exceeds the target by this factor, or the edge cv exceeds MAX_CV
MAX_MEAN_FACTOR = 1.15
MAX_CV = 0.25

pymeshlab = require("pymeshlab", Extra.MESHES, "reading STL/OBJ/PLY meshes")


def signed_volume(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """Signed volume of a closed triangle mesh (positive when triangles wind counter-clockwise from outside).

    Args:
        vertices: (n, 3) float.
        triangles: (m, 3) int.

    Returns:
        the volume; meaningless for an open mesh.
    """
    p = np.asarray(vertices, dtype=np.float64)[np.asarray(triangles, dtype=np.int64)]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)


def _is_closed(triangles: np.ndarray) -> bool:
    e = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    e.sort(axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    return bool(len(counts)) and bool(np.all(counts == 2))


def needs_remeshing(vertices: np.ndarray, triangles: np.ndarray, target_edge_mm: float) -> bool:
    """True when the mesh is coarser than the target or less uniform than a dense remesh would be.

    Args:
        vertices: (n, 3) float.
        triangles: (m, 3) int.
        target_edge_mm: the wanted edge length.

    Returns:
        mean edge > ``MAX_MEAN_FACTOR`` x target, or edge cv > ``MAX_CV``.
    """
    lengths = edge_lengths(vertices, triangles)
    mean = float(lengths.mean())
    return mean > MAX_MEAN_FACTOR * target_edge_mm or float(lengths.std()) / mean > MAX_CV


def _clean(vertices: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop triangles with a repeated vertex or ~zero area, then unreferenced vertices."""
    tri = np.asarray(triangles, dtype=np.int64)
    v = np.asarray(vertices, dtype=np.float64)
    p = v[tri]
    area2 = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    scale = max(float(np.ptp(v, axis=0).max()), 1e-12)
    keep = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 2] != tri[:, 0])
    keep &= area2 > 1e-14 * scale * scale
    tri = tri[keep]
    used, inverse = np.unique(tri.ravel(), return_inverse=True)
    return v[used], inverse.reshape(-1, 3)


def load_mesh_file(path: str | Path, target_edge_mm: float) -> SurfaceMesh:
    """Read an STL, OBJ or PLY mesh as a dense, outward-oriented :class:`SurfaceMesh`.

    Duplicate vertices are merged and degenerate triangles dropped; the mesh is remeshed with
    pymeshlab's isotropic explicit remeshing at ``target_edge_mm`` only when
    :func:`needs_remeshing` says so. See the module docstring for the orientation rule.

    Args:
        path: the mesh file (lengths taken as mm).
        target_edge_mm: target edge length.

    Returns:
        the mesh, ``vertex_face`` all 0. The same file gives the same mesh.

    Raises:
        InputError: missing, empty, unreadable or unsupported file, or a mesh with no usable triangle.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError("file not found", p)
    if p.stat().st_size == 0:
        raise InputError("file is empty", p)
    if p.suffix.lower() not in MESH_SUFFIXES:
        raise InputError(f"unsupported mesh type {p.suffix or '(none)'} (expected .stl, .obj, .ply)", p)
    if not (math.isfinite(target_edge_mm) and target_edge_mm > 0):
        raise InputError(f"target edge length must be > 0 mm, got {target_edge_mm}", p)
    ms = pymeshlab.MeshSet()
    try:
        ms.load_new_mesh(str(p))
    except pymeshlab.PyMeshLabException as exc:
        raise InputError(f"not a readable mesh file ({exc})", p) from None
    if ms.current_mesh().face_number() == 0:
        raise InputError("the mesh has no triangles", p)
    ms.meshing_remove_duplicate_vertices()  # STL stores each triangle's corners separately
    ms.meshing_remove_duplicate_faces()
    m = ms.current_mesh()
    vertices, triangles = _clean(m.vertex_matrix(), m.face_matrix())
    if len(triangles) == 0 or not np.isfinite(vertices).all():
        raise InputError("the mesh has no usable triangles (all degenerate or non-finite)", p)
    if needs_remeshing(vertices, triangles, target_edge_mm):
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(vertex_matrix=vertices, face_matrix=triangles.astype(np.int32)))
        ms.meshing_isotropic_explicit_remeshing(targetlen=pymeshlab.PureValue(target_edge_mm), iterations=10)
        m = ms.current_mesh()
        vertices, triangles = _clean(m.vertex_matrix(), m.face_matrix())
    if _is_closed(triangles):
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(vertex_matrix=vertices, face_matrix=triangles.astype(np.int32)))
        ms.meshing_re_orient_faces_coherently()
        m = ms.current_mesh()
        vertices = np.asarray(m.vertex_matrix(), dtype=np.float64)
        triangles = np.asarray(m.face_matrix(), dtype=np.int64)
        if signed_volume(vertices, triangles) < 0:
            triangles = triangles[:, [0, 2, 1]]
    return SurfaceMesh(
        vertices=np.ascontiguousarray(vertices, dtype=np.float64),
        triangles=np.ascontiguousarray(triangles, dtype=np.int64),
        normals=vertex_normals(vertices, triangles),
        vertex_face=np.zeros(len(vertices), dtype=np.int64),
    )
