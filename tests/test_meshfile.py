"""ffc_cad.mesh.meshfile: STL/OBJ/PLY input cleaned, remeshed when coarse, oriented outward."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from build123d import Sphere

from ffc_cad.errors import InputError
from ffc_cad.mesh.meshfile import load_mesh_file, signed_volume
from ffc_cad.mesh.surface import SurfaceMesh

R = 5.0


def coarse_sphere() -> tuple[np.ndarray, np.ndarray]:
    """A coarse (edges ~1-2 mm), non-uniform BRepMesh of a r=5 sphere: (n, 3) float, (m, 3) int."""
    pts, tris = Sphere(R).tessellate(0.05, 0.5)
    return np.array([tuple(p) for p in pts], dtype=np.float64), np.array(tris, dtype=np.int64)


def triangular_grid(nx: int = 30, ny: int = 30, step: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """An open, flat grid of equilateral triangles (all edges ``step``), wound to face -z."""
    j, i = np.mgrid[0:ny, 0:nx]
    x = i * step + (j % 2) * step / 2
    y = j * step * np.sqrt(3) / 2
    v = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    even = (np.arange(ny - 1) % 2 == 0)[:, None]
    t1 = np.where(even[..., None], np.stack([a, c, b], -1), np.stack([a, d, b], -1))
    t2 = np.where(even[..., None], np.stack([b, c, d], -1), np.stack([a, c, d], -1))
    return v, np.concatenate([t1.reshape(-1, 3), t2.reshape(-1, 3)])


def write_stl(path: Path, v: np.ndarray, t: np.ndarray) -> Path:
    """ASCII STL: every triangle's corners written separately (as STL does), so vertices repeat."""
    p = v[t]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    rows = np.concatenate([n[:, None, :], p], axis=1).reshape(-1, 12)
    body = "".join("facet normal {} {} {}\nouter loop\nvertex {} {} {}\nvertex {} {} {}\nvertex {} {} {}\nendloop\nendfacet\n"
                   .format(*r) for r in rows.tolist())
    path.write_text(f"solid t\n{body}endsolid t\n")
    return path


def write_obj(path: Path, v: np.ndarray, t: np.ndarray) -> Path:
    lines = [f"v {x} {y} {z}" for x, y, z in v.tolist()] + [f"f {a} {b} {c}" for a, b, c in (t + 1).tolist()]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_ply(path: Path, v: np.ndarray, t: np.ndarray) -> Path:
    head = (f"ply\nformat ascii 1.0\nelement vertex {len(v)}\nproperty float x\nproperty float y\nproperty float z\n"
            f"element face {len(t)}\nproperty list uchar int vertex_indices\nend_header\n")
    body = [f"{x} {y} {z}" for x, y, z in v.tolist()] + [f"3 {a} {b} {c}" for a, b, c in t.tolist()]
    path.write_text(head + "\n".join(body) + "\n")
    return path


def inradius(v: np.ndarray, t: np.ndarray) -> float:
    """Smallest distance from the centre to a facet plane: remeshed points lie between it and R."""
    p = v[t]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 1e-12  # build123d's sphere mesh repeats its pole vertices: zero-area triangles
    return float(np.min(np.abs(np.einsum("ij,ij->i", n[ok] / norm[ok, None], p[ok, 0]))))


def assert_outward_sphere(mesh: SurfaceMesh) -> None:
    r = np.linalg.norm(mesh.vertices, axis=1)
    v, t = coarse_sphere()
    assert r.min() > inradius(v, t) - 1e-6 and r.max() < R + 1e-6  # on the input surface
    assert (np.einsum("ij,ij->i", mesh.normals, mesh.vertices / r[:, None]) > 0.8).all()  # coarse facets tilt up to ~0.5 rad
    assert signed_volume(mesh.vertices, mesh.triangles) == pytest.approx(4 / 3 * np.pi * R**3, rel=0.05)


def test_coarse_closed_stl_is_merged_remeshed_and_outward(tmp_path: Path) -> None:
    v, t = coarse_sphere()
    mesh = load_mesh_file(write_stl(tmp_path / "s.stl", v, t), 0.5)
    s = mesh.edge_stats()
    assert abs(s["mean"] - 0.5) < 0.15 * 0.5 and s["cv"] < 0.2, s
    assert len(np.unique(np.round(mesh.vertices, 6), axis=0)) == mesh.n_vertices  # duplicates merged
    assert_outward_sphere(mesh)
    assert (mesh.vertex_face == 0).all()


@pytest.mark.parametrize("writer", [write_stl, write_obj, write_ply])
def test_inward_wound_closed_mesh_is_flipped(tmp_path: Path, writer) -> None:
    v, t = coarse_sphere()
    path = writer(tmp_path / f"inward{writer.__name__[-4:].replace('_', '.')}", v, t[:, [0, 2, 1]])
    assert signed_volume(v, t[:, [0, 2, 1]]) < 0
    assert_outward_sphere(load_mesh_file(path, 0.5))


def test_fine_uniform_open_mesh_kept_as_is(tmp_path: Path) -> None:
    v, t = triangular_grid()
    mesh = load_mesh_file(write_obj(tmp_path / "grid.obj", v, t), 0.5)
    assert mesh.n_vertices == len(v) and len(mesh.triangles) == len(t)  # no remeshing needed
    assert np.allclose(mesh.normals, [0, 0, -1])  # open: the file's winding (facing -z) is kept
    flipped = load_mesh_file(write_obj(tmp_path / "up.obj", v, t[:, [0, 2, 1]]), 0.5)
    assert np.allclose(flipped.normals, [0, 0, 1])


def test_coarse_open_mesh_is_remeshed_keeping_winding(tmp_path: Path) -> None:
    v, t = triangular_grid(8, 8, 2.0)
    mesh = load_mesh_file(write_ply(tmp_path / "coarse.ply", v, t), 0.5)
    assert mesh.n_vertices > 5 * len(v)
    assert mesh.edge_stats()["mean"] == pytest.approx(0.5, rel=0.15)
    assert np.allclose(mesh.normals[:, 2], -1, atol=1e-6)


def test_degenerate_triangles_dropped(tmp_path: Path) -> None:
    v, t = triangular_grid()
    bad = np.array([[0, 0, 1], [0, 1, 2]])  # a repeated corner, and three collinear grid points
    mesh = load_mesh_file(write_obj(tmp_path / "bad.obj", v, np.concatenate([t, bad])), 0.5)
    assert len(mesh.triangles) == len(t)
    assert mesh.edge_stats()["min"] > 0.49


def test_deterministic(tmp_path: Path) -> None:
    v, t = coarse_sphere()
    path = write_stl(tmp_path / "s.stl", v, t)
    a, b = load_mesh_file(path, 0.5), load_mesh_file(path, 0.5)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)


def test_bad_files_raise_input_error_naming_the_file(tmp_path: Path) -> None:
    cases = {
        "not found": tmp_path / "missing.stl",
        "empty": tmp_path / "empty.stl",
        "no triangles": tmp_path / "points.obj",
        "not a readable mesh|no triangles": tmp_path / "junk.ply",
        "unsupported": tmp_path / "part.off",
    }
    cases["empty"].write_bytes(b"")
    cases["no triangles"].write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    cases["not a readable mesh|no triangles"].write_bytes(b"\x00\xff garbage" * 100)
    cases["unsupported"].write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    for text, path in cases.items():
        with pytest.raises(InputError, match=text) as info:
            load_mesh_file(path, 0.5)
        assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_all_degenerate_mesh_rejected(tmp_path: Path) -> None:
    path = write_obj(tmp_path / "flat.obj", np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0.0]]), np.array([[0, 1, 2]]))
    with pytest.raises(InputError, match="no usable triangles|no triangles") as info:
        load_mesh_file(path, 0.5)
    assert str(path) in str(info.value)
