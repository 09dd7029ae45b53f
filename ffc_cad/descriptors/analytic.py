"""Analytic triangle meshes in NumPy (plane grid, surfaces of revolution) with exact normals.

Used by the descriptor tests and benchmarks: they need no CAD kernel and their normals, curvatures
and thicknesses are known in closed form.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plane_grid", "revolve", "cylinder_shell", "sphere", "orient_triangles"]


def orient_triangles(vertices: np.ndarray, triangles: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Flip triangles whose winding disagrees with the vertex normals.

    Args:
        vertices: (n, 3) float.
        triangles: (m, 3) int.
        normals: (n, 3) float, the wanted outward normals.

    Returns:
        (m, 3) int64 triangles, counter-clockwise seen from the side the normals point to.
    """
    tri = np.asarray(triangles, dtype=np.int64).copy()
    v = np.asarray(vertices, dtype=np.float64)
    fn = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
    want = normals[tri].sum(axis=1)
    flip = np.einsum("ij,ij->i", fn, want) < 0
    tri[flip] = tri[flip][:, ::-1]
    return tri


def plane_grid(nx: int, ny: int, spacing: float = 0.5, z: float = 0.0,
               up: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A flat rectangular grid in the plane ``z``.

    Args:
        nx, ny: vertices along x and y.
        spacing: grid step in mm.
        z: height of the plane.
        up: normals +z (else -z, with the winding flipped to match).

    Returns:
        vertices (nx*ny, 3) float, triangles (2(nx-1)(ny-1), 3) int64, normals (nx*ny, 3) float.
    """
    x, y = np.meshgrid(np.arange(nx) * spacing, np.arange(ny) * spacing, indexing="ij")
    vertices = np.column_stack([x.ravel(), y.ravel(), np.full(nx * ny, float(z))])
    idx = np.arange(nx * ny).reshape(nx, ny)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tri = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    normals = np.zeros_like(vertices)
    normals[:, 2] = 1.0 if up else -1.0
    return vertices, orient_triangles(vertices, tri, normals), normals


def _strip(ia: np.ndarray, ib: np.ndarray) -> np.ndarray:
    """Triangles between two closed rings of vertex indices (each ordered by angle from 0)."""
    a, b = len(ia), len(ib)
    if a == 1 or b == 1:
        centre, ring = (ia[0], ib) if a == 1 else (ib[0], ia)
        return np.column_stack([np.full(len(ring), centre), ring, np.roll(ring, -1)])
    t = np.concatenate([(np.arange(a) + 0.5) / a, (np.arange(b) + 0.5) / b])
    is_a = np.concatenate([np.ones(a, bool), np.zeros(b, bool)])
    order = np.argsort(t, kind="stable")
    is_a = is_a[order]
    ca = np.cumsum(is_a) - is_a  # A events before this one
    cb = np.cumsum(~is_a) - (~is_a)
    tri_a = np.column_stack([ia[ca % a], ia[(ca + 1) % a], ib[cb % b]])
    tri_b = np.column_stack([ia[ca % a], ib[(cb + 1) % b], ib[cb % b]])
    return np.where(is_a[:, None], tri_a, tri_b)


def revolve(r: np.ndarray, z: np.ndarray, spacing: float,
            profile_normals: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Surface of revolution about the z axis of a polyline profile (r_i, z_i).

    Each profile point becomes a ring of about ``2 pi r_i / spacing`` vertices (one vertex when
    ``r_i == 0``); consecutive rings are joined by triangle strips, so the mesh is conformal.

    Args:
        r, z: (p,) profile radii and heights.
        spacing: target vertex spacing along the rings.
        profile_normals: (p, 2) outward normal (n_r, n_z) of the profile at each point.

    Returns:
        vertices (n, 3), triangles (m, 3) int64, normals (n, 3) unit.
    """
    verts, norms, rings = [], [], []
    start = 0
    for ri, zi, (nr, nz) in zip(np.asarray(r, float), np.asarray(z, float), np.asarray(profile_normals, float)):
        count = 1 if ri <= 1e-12 else max(6, int(round(2 * np.pi * ri / spacing)))
        phi = 2 * np.pi * np.arange(count) / count
        verts.append(np.column_stack([ri * np.cos(phi), ri * np.sin(phi), np.full(count, zi)]))
        nrm = np.column_stack([nr * np.cos(phi), nr * np.sin(phi), np.full(count, nz)])
        norms.append(nrm / np.linalg.norm(nrm, axis=1, keepdims=True))
        rings.append(np.arange(start, start + count))
        start += count
    vertices, normals = np.concatenate(verts), np.concatenate(norms)
    tri = np.concatenate([_strip(rings[i], rings[i + 1]) for i in range(len(rings) - 1)])
    return vertices, orient_triangles(vertices, tri, normals), normals


def cylinder_shell(radius: float, height: float, spacing: float = 0.5,
                   caps: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A cylinder about z from 0 to ``height``, outward normals, closed by flat caps when ``caps``.

    Rim vertices get the normalised mean of the side and cap normals.

    Returns:
        vertices (n, 3), triangles (m, 3) int64, normals (n, 3).
    """
    n_side = max(2, int(round(height / spacing)) + 1)
    zs = np.linspace(0.0, height, n_side)
    r_side = np.full(n_side, float(radius))
    n_side_normals = np.tile([1.0, 0.0], (n_side, 1))
    if not caps:
        return revolve(r_side, zs, spacing, n_side_normals)
    n_cap = max(2, int(round(radius / spacing)) + 1)
    rc = np.linspace(0.0, radius, n_cap)[:-1]
    r = np.concatenate([rc, r_side, rc[::-1]])
    z = np.concatenate([np.zeros(n_cap - 1), zs, np.full(n_cap - 1, float(height))])
    nrm = np.concatenate([np.tile([0.0, -1.0], (n_cap - 1, 1)), n_side_normals, np.tile([0.0, 1.0], (n_cap - 1, 1))])
    nrm[n_cap - 1] = [1.0, -1.0]
    nrm[n_cap - 2 + n_side] = [1.0, 1.0]
    return revolve(r, z, spacing, nrm)


def sphere(radius: float, spacing: float = 0.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A closed sphere about the origin with exact outward normals ``p / radius``."""
    n = max(3, int(round(np.pi * radius / spacing)) + 1)
    polar = np.linspace(0.0, np.pi, n)
    r, z = radius * np.sin(polar), -radius * np.cos(polar)
    r[[0, -1]] = 0.0
    return revolve(r, z, spacing, np.column_stack([np.sin(polar), -np.cos(polar)]))
