"""Dense tessellation of a boss's faces: gmsh (ffc_cad.cad.tessellate) vs BRepMesh + pymeshlab.

Run: ``python benchmarks/tessellation.py [--target 0.5 0.25]``. Prints, per method and target edge
length: wall time, vertices and edge length mean/std/min/max (mm). Also prints gmsh's Algorithm 5/6
variants, and checks that two gmsh runs give identical arrays.
"""

from __future__ import annotations

import argparse
import time

import OCP  # noqa: F401  # OCP before gmsh
import gmsh
import numpy as np
import pymeshlab
from build123d import Align, Axis, Box, BuildPart, Compound, Cylinder, Face, GeomType, Hole, Locations, fillet

from ffc_cad.cad import tessellate as tess
from ffc_cad.cad.reader import CadPart, part_from_object
from ffc_cad.mesh.surface import edge_lengths

BOSS_FACES = [2, 7, 9, 10, 11]  # fillet (torus), wall (cylinder), top (plane), hole wall, hole bottom


def boss_part() -> CadPart:
    """A 60 x 60 x 5 plate with a filleted r=8, h=15 boss and a 3 mm blind hole."""
    with BuildPart() as bp:
        Box(60, 60, 5)
        with Locations((0, 0, 2.5)):
            Cylinder(8, 15, align=(Align.CENTER, Align.CENTER, Align.MIN))
        fillet(bp.edges().filter_by(GeomType.CIRCLE).sort_by(Axis.Z)[0:1], 2)
        with Locations((0, 0, 17.5)):
            Hole(3, 10)
    return part_from_object(bp.part)


def row(name: str, seconds: float, vertices: np.ndarray, triangles: np.ndarray) -> str:
    e = edge_lengths(vertices, triangles)
    return (f"{name:<44} {seconds:7.3f} s {len(vertices):7d} v   edge mean {e.mean():.3f} std {e.std():.3f} "
            f"min {e.min():.3f} max {e.max():.3f}")


def brepmesh_pymeshlab(part: CadPart, numbers: list[int], target: float) -> tuple[float, np.ndarray, np.ndarray]:
    """BRepMesh (via build123d's tessellate) of the faces, then pymeshlab isotropic remeshing."""
    t0 = time.perf_counter()
    faces = Compound([Face(part.face(n)) for n in numbers])
    pts, tris = faces.tessellate(0.01, 0.2)
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.array([tuple(p) for p in pts]), face_matrix=np.array(tris)))
    ms.meshing_remove_duplicate_vertices()
    ms.meshing_isotropic_explicit_remeshing(targetlen=pymeshlab.PureValue(target), iterations=10)
    m = ms.current_mesh()
    return time.perf_counter() - t0, m.vertex_matrix(), m.face_matrix()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--target", type=float, nargs="+", default=[0.5, 0.25])
    ap.add_argument("--skip-pymeshlab", action="store_true")
    args = ap.parse_args()
    part = boss_part()
    tess.tessellate_faces(part, BOSS_FACES, 1.0)  # warm up gmsh
    for target in args.target:
        print(f"--- boss faces {BOSS_FACES}, target edge {target} mm")
        for label, extra in [("gmsh alg 6, no smoothing (used)", {}),
                             ("gmsh alg 6, smoothing 1", {"Mesh.Smoothing": 1}),
                             ("gmsh alg 5, no smoothing", {"Mesh.Algorithm": 5}),
                             ("gmsh alg 6, 2 threads (not deterministic)", {"Mesh.MaxNumThreads2D": 2})]:
            saved = dict(tess.GMSH_OPTIONS)
            tess.GMSH_OPTIONS.update(extra)
            try:
                t0 = time.perf_counter()
                mesh = tess.tessellate_faces(part, BOSS_FACES, target)
                dt = time.perf_counter() - t0
            finally:
                tess.GMSH_OPTIONS.clear()
                tess.GMSH_OPTIONS.update(saved)
            print(row(label, dt, mesh.vertices, mesh.triangles))
        again = tess.tessellate_faces(part, BOSS_FACES, target)
        same = all(np.array_equal(getattr(mesh, k), getattr(again, k))
                   for k in ("vertices", "triangles", "normals", "vertex_face"))
        print(f"{'same arrays, 1 vs 2 threads (this run)':<44} {same}")
        if not args.skip_pymeshlab:
            dt, v, t = brepmesh_pymeshlab(part, BOSS_FACES, target)
            print(row("BRepMesh + pymeshlab remesh", dt, v, t))
    if gmsh.isInitialized():
        gmsh.finalize()


if __name__ == "__main__":
    main()
