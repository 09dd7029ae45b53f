"""The dense triangle mesh of one feature."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SurfaceMesh", "unique_edges", "edge_lengths", "vertex_normals"]


def unique_edges(triangles: np.ndarray) -> np.ndarray:
    """Undirected edges of a triangle list.

    Args:
        triangles: (m, 3) int vertex indices.

    Returns:
        (e, 2) int, each edge once, smaller index first, sorted.
    """
    tri = np.asarray(triangles, dtype=np.int64)
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    e.sort(axis=1)
    return np.unique(e, axis=0)


def edge_lengths(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Lengths of the unique edges: (e,) float."""
    e = unique_edges(triangles)
    v = np.asarray(vertices, dtype=np.float64)
    return np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1)


def vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals of consistently oriented triangles.

    Args:
        vertices: (n, 3) float.
        triangles: (m, 3) int, counter-clockwise seen from outside.

    Returns:
        (n, 3) float unit normals (zero rows for vertices in no triangle).
    """
    v = np.asarray(vertices, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    fn = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])  # length = 2 * area
    vn = np.zeros_like(v)
    for k in range(3):
        np.add.at(vn, tri[:, k], fn)
    norm = np.linalg.norm(vn, axis=1, keepdims=True)
    return np.divide(vn, norm, out=np.zeros_like(vn), where=norm > 0)


@dataclass(frozen=True)
class SurfaceMesh:
    """A triangle mesh with outward vertex normals and per-vertex source faces.

    Attributes:
        vertices: (n, 3) float64, millimetres.
        triangles: (m, 3) int64, counter-clockwise seen from outside the solid.
        normals: (n, 3) float64 unit vertex normals pointing out of the solid.
        vertex_face: (n,) int64, the 1-based B-rep face number (``FaceN``) each vertex came from;
            a vertex on an edge shared by two faces carries one of them; 0 for mesh input.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    normals: np.ndarray
    vertex_face: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.vertices)
        if self.vertices.shape != (n, 3) or self.normals.shape != (n, 3):
            raise ValueError("vertices and normals must both be (n, 3)")
        if self.triangles.ndim != 2 or self.triangles.shape[1] != 3:
            raise ValueError("triangles must be (m, 3)")
        if self.vertex_face.shape != (n,):
            raise ValueError("vertex_face must be (n,)")

    @property
    def n_vertices(self) -> int:
        return int(len(self.vertices))

    def edge_stats(self) -> dict[str, float]:
        """Edge-length statistics in mm: mean, std, min, max, p05, p95 and cv (std / mean)."""
        lengths = edge_lengths(self.vertices, self.triangles)
        if lengths.size == 0:
            return {k: 0.0 for k in ("mean", "std", "min", "max", "p05", "p95", "cv")}
        mean = float(lengths.mean())
        std = float(lengths.std())
        return {
            "mean": mean,
            "std": std,
            "min": float(lengths.min()),
            "max": float(lengths.max()),
            "p05": float(np.percentile(lengths, 5)),
            "p95": float(np.percentile(lengths, 95)),
            "cv": std / mean if mean > 0 else 0.0,
        }
