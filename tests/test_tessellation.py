"""ffc_cad.cad.tessellate: uniform, conformal, outward, correctly labelled gmsh meshes of B-rep faces."""

from __future__ import annotations

from pathlib import Path

import gmsh
import numpy as np
import pytest
from build123d import (Align, Axis, Box, BuildPart, Cylinder, GeomType, Hole, Locations, Pos, Solid, Sphere,
                       Torus, Wire, export_step, fillet)
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.gp import gp_Pnt
from OCP.TopAbs import TopAbs_IN, TopAbs_OUT
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ffc_cad.cad.reader import CadPart, face_table, load_part, part_from_object
from ffc_cad.cad.tessellate import MeshStrategy, mesh_brep, tessellate_faces
from ffc_cad.errors import InputError
from ffc_cad.mesh.surface import SurfaceMesh, unique_edges

TARGET = 0.5


def boss_solid():
    """60 x 60 x 5 plate, r=8 h=15 boss with a r=2 fillet at its base, 3 mm blind hole on top."""
    with BuildPart() as bp:
        Box(60, 60, 5)
        with Locations((0, 0, 2.5)):
            Cylinder(8, 15, align=(Align.CENTER, Align.CENTER, Align.MIN))
        fillet(bp.edges().filter_by(GeomType.CIRCLE).sort_by(Axis.Z)[0:1], 2)
        with Locations((0, 0, 17.5)):
            Hole(3, 10)
    return bp.part


def faces_of(part: CadPart, surface: str) -> list[int]:
    return [i for i, r in enumerate(face_table(part), start=1) if r["surface"] == surface]


def tri_normals(mesh: SurfaceMesh) -> tuple[np.ndarray, np.ndarray]:
    """Triangle centroids (m, 3) and unit normals (m, 3)."""
    p = mesh.vertices[mesh.triangles]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return p.mean(axis=1), n / np.linalg.norm(n, axis=1, keepdims=True)


def assert_uniform(mesh: SurfaceMesh, target: float = TARGET) -> None:
    s = mesh.edge_stats()
    assert abs(s["mean"] - target) < 0.15 * target, s
    assert s["cv"] < 0.15, s
    assert s["max"] < 1.6 * target, s


def assert_outward_by_classifier(part: CadPart, mesh: SurfaceMesh, d: float = 0.1, n: int = 150) -> None:
    """Stepping d along a triangle's normal leaves the solid; stepping back enters it (OCP classifier)."""
    c, nrm = tri_normals(mesh)
    picks = np.linspace(0, len(c) - 1, min(n, len(c))).astype(int)
    for i in picks:
        out = BRepClass3d_SolidClassifier(part.shape, gp_Pnt(*(c[i] + d * nrm[i])), 1e-7).State()
        inside = BRepClass3d_SolidClassifier(part.shape, gp_Pnt(*(c[i] - d * nrm[i])), 1e-7).State()
        assert out == TopAbs_OUT and inside == TopAbs_IN, (i, c[i], nrm[i])


def n_components(mesh: SurfaceMesh) -> int:
    e = unique_edges(mesh.triangles)
    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(mesh.n_vertices,) * 2)
    return int(connected_components(g, directed=False)[0])


def assert_no_duplicate_vertices(mesh: SurfaceMesh) -> None:
    assert len(np.unique(np.round(mesh.vertices, 6), axis=0)) == mesh.n_vertices


def test_plane_box_face() -> None:
    part = part_from_object(Box(10, 10, 10))
    top = next(i for i, r in enumerate(face_table(part), 1) if r["centre_mm"][2] == pytest.approx(5))
    mesh = tessellate_faces(part, [top], TARGET)
    assert_uniform(mesh)
    assert np.allclose(mesh.vertices[:, 2], 5.0)
    assert np.allclose(mesh.normals, [0, 0, 1])  # analytic outward normal of the top face
    _, tn = tri_normals(mesh)
    assert np.allclose(tn, [0, 0, 1])
    assert (mesh.vertex_face == top).all()
    assert mesh.triangles.dtype == np.int64 and mesh.vertices.dtype == np.float64


def test_whole_box_is_closed_conformal_and_outward() -> None:
    part = part_from_object(Box(10, 10, 10))
    mesh = tessellate_faces(part, range(1, 7), TARGET)
    e = np.sort(np.concatenate([mesh.triangles[:, [0, 1]], mesh.triangles[:, [1, 2]], mesh.triangles[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    assert (counts == 2).all()  # watertight: faces share their edge nodes
    assert mesh.n_vertices - len(counts) + len(mesh.triangles) == 2  # Euler characteristic of a sphere
    p = mesh.vertices[mesh.triangles]
    volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6
    assert volume == pytest.approx(1000.0, rel=1e-9)  # positive: every face points out
    # vertices on the 12 box edges carry the smaller of their two FaceN
    rows = face_table(part)
    for f in range(1, 7):
        normal_axis = int(np.argmax(np.abs(rows[f - 1]["centre_mm"])))
        level = rows[f - 1]["centre_mm"][normal_axis]
        on_face = np.isclose(mesh.vertices[:, normal_axis], level)
        assert (mesh.vertex_face[on_face] <= f).all()
        assert (mesh.vertex_face == f).sum() > 0


def test_cylinder_wall_and_hole() -> None:
    part = part_from_object(Cylinder(10, 20) - Cylinder(4, 20))  # z from -10 to 10
    outer = next(i for i in faces_of(part, "cylinder") if face_table(part)[i - 1]["area_mm2"] > 1000)
    hole = next(i for i in faces_of(part, "cylinder") if i != outer)
    top = next(i for i, r in enumerate(face_table(part), 1) if r["centre_mm"][2] == pytest.approx(10))
    mesh = tessellate_faces(part, [outer, hole, top], TARGET)
    assert_uniform(mesh)
    assert n_components(mesh) == 1
    assert_no_duplicate_vertices(mesh)
    v, vf = mesh.vertices, mesh.vertex_face
    r = np.linalg.norm(v[:, :2], axis=1)
    radial = v[:, :2] / r[:, None]
    assert np.allclose(r[vf == outer], 10, atol=1e-6)
    assert np.allclose(r[vf == hole], 4, atol=1e-6)
    assert np.allclose(v[vf == top, 2], 10)
    inner_rows = (np.abs(v[:, 2]) < 9)  # away from the rims, where normals average two faces
    out_n = (mesh.normals[:, :2] * radial).sum(axis=1)
    # face-interior normals are the exact surface normals; only the seam's nodes are chord-averaged
    wall, bore = out_n[(vf == outer) & inner_rows], out_n[(vf == hole) & inner_rows]
    assert wall.min() > 0.9999 and (wall > 1 - 1e-9).mean() > 0.97
    assert bore.max() < -0.999 and (bore < -1 + 1e-9).mean() > 0.95  # hole normals point to the axis
    rim = np.isclose(v[:, 2], 10) & np.isclose(r, 10)  # outer wall / top edge: between the two normals
    rim_radial, rim_z = out_n[rim], mesh.normals[rim, 2]
    assert rim.sum() > 100 and (rim_radial > 0.5).all() and (rim_z > 0.5).all()  # within 30-60 degrees
    assert np.abs(mesh.normals[(vf == outer) & inner_rows, 2]).max() < 0.01
    c, tn = tri_normals(mesh)
    rc = np.linalg.norm(c[:, :2], axis=1)
    on_hole = (rc < 5) & (c[:, 2] < 9.9)
    assert ((tn[on_hole, :2] * c[on_hole, :2]).sum(axis=1) < 0).all()
    assert_outward_by_classifier(part, mesh)


def test_torus_and_sphere_analytic_normals() -> None:
    torus = part_from_object(Torus(10, 3))
    mesh = tessellate_faces(torus, [1], TARGET)
    assert_uniform(mesh)
    ring = np.column_stack([mesh.vertices[:, :2] / np.linalg.norm(mesh.vertices[:, :2], axis=1, keepdims=True) * 10,
                            np.zeros(mesh.n_vertices)])
    analytic = (mesh.vertices - ring) / 3.0
    assert np.allclose(np.linalg.norm(mesh.vertices - ring, axis=1), 3.0, atol=1e-6)
    assert (np.einsum("ij,ij->i", mesh.normals, analytic) > 0.995).all()  # seam nodes: area-weighted
    assert np.median(np.einsum("ij,ij->i", mesh.normals, analytic)) > 1 - 1e-9
    assert n_components(mesh) == 1 and (mesh.vertex_face == 1).all()

    sphere = part_from_object(Sphere(5))
    mesh = tessellate_faces(sphere, [1], TARGET)
    assert_uniform(mesh)
    r = np.linalg.norm(mesh.vertices, axis=1)
    assert np.allclose(r, 5.0, atol=1e-6)
    assert (np.einsum("ij,ij->i", mesh.normals, mesh.vertices / r[:, None]) > 0.995).all()
    assert_no_duplicate_vertices(mesh)  # no doubled nodes on the seam or at the poles
    assert n_components(mesh) == 1


def test_bspline_face_outward_and_on_surface() -> None:
    solid = Solid.make_loft([Wire.make_circle(5), Pos(0, 0, 10) * Wire.make_ellipse(7, 3)])
    part = part_from_object(solid)
    (side,) = faces_of(part, "bspline")
    mesh = tessellate_faces(part, [side], TARGET)
    assert_uniform(mesh)
    assert (mesh.vertex_face == side).all()
    assert_outward_by_classifier(part, mesh)
    # normals point away from the axis (the loft is star-shaped around z), not up or down
    radial = mesh.vertices[:, :2] / np.linalg.norm(mesh.vertices[:, :2], axis=1, keepdims=True)
    middle = (mesh.vertices[:, 2] > 1) & (mesh.vertices[:, 2] < 9)
    assert ((mesh.normals[middle, :2] * radial[middle]).sum(axis=1) > 0.5).all()


def test_boss_with_fillet_conformal_and_labelled(tmp_path: Path) -> None:
    path = tmp_path / "boss.step"
    assert export_step(boss_solid(), str(path))
    part = load_part(path)
    rows = face_table(part)
    boss = [i for i, r in enumerate(rows, 1) if r["surface"] in ("torus", "cylinder")
            or (r["surface"] == "plane" and r["centre_mm"][2] > 5)]
    assert len(boss) == 5
    mesh = tessellate_faces(part, boss, TARGET)
    assert_uniform(mesh)
    assert n_components(mesh) == 1
    assert_no_duplicate_vertices(mesh)
    assert set(np.unique(mesh.vertex_face)) == set(boss)
    assert_outward_by_classifier(part, mesh)
    (fillet_face,) = [i for i in boss if rows[i - 1]["surface"] == "torus"]
    fv = mesh.vertices[mesh.vertex_face == fillet_face]
    # the fillet (r=2) joins the plate top (z=2.5) to the boss wall (r=8): it spans r 8..10, z 2.5..4.5
    rr = np.linalg.norm(fv[:, :2], axis=1)
    assert rr.min() > 8 - 1e-6 and rr.max() < 10 + 1e-6 and fv[:, 2].min() > 2.5 - 1e-6 and fv[:, 2].max() < 4.5 + 1e-6
    # the mesh covers exactly the selected faces: its area matches their B-rep area
    p = mesh.vertices[mesh.triangles]
    tri_area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
    assert tri_area == pytest.approx(sum(rows[i - 1]["area_mm2"] for i in boss), rel=0.01)


def test_deterministic_and_order_independent() -> None:
    part = part_from_object(boss_solid())
    a = tessellate_faces(part, [2, 7, 9], TARGET)
    tessellate_faces(part_from_object(Torus(10, 3)), [1], 0.3)  # history must not matter
    b = tessellate_faces(part_from_object(boss_solid()), [9, 7, 2, 7], TARGET)
    for k in ("vertices", "triangles", "normals", "vertex_face"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k


def test_target_edge_scales_mesh() -> None:
    part = part_from_object(Sphere(5))
    coarse = tessellate_faces(part, [1], 1.0)
    assert_uniform(coarse, 1.0)
    assert 3 < tessellate_faces(part, [1], 0.5).n_vertices / coarse.n_vertices < 5


def test_bad_selection_raises_with_path(tmp_path: Path) -> None:
    path = tmp_path / "box.step"
    assert export_step(Box(1, 1, 1), str(path))
    part = load_part(path)
    for faces, target, text in [([], 0.5, "no faces"), ([7], 0.5, "no Face7"), ([1], 0.0, "target edge"),
                                ([1], float("nan"), "target edge")]:
        with pytest.raises(InputError, match=text) as info:
            tessellate_faces(part, faces, target)
        assert str(path) in str(info.value)


def test_gmsh_failure_names_the_faces(monkeypatch: pytest.MonkeyPatch) -> None:
    part = part_from_object(Box(2, 2, 2))

    def broken(dim: int = 3) -> None:
        raise Exception("simulated meshing failure")

    monkeypatch.setattr(gmsh.model.mesh, "generate", broken)
    with pytest.raises(InputError, match="Face1, Face2.*simulated"):
        tessellate_faces(part, [1, 2], TARGET)
    monkeypatch.undo()
    assert tessellate_faces(part, [1, 2], TARGET).n_vertices > 0  # gmsh state is usable again


def test_wrongly_wound_gmsh_faces_are_flipped_outward(monkeypatch: pytest.MonkeyPatch) -> None:
    """gmsh happens to follow face orientation; if it did not, the exact-normal check must repair it."""
    from ffc_cad.cad import tessellate as tess

    part = part_from_object(Cylinder(10, 20) - Cylinder(4, 20))
    reference = tessellate_faces(part, [1, 2, 4], TARGET)
    real = tess._mesh_with_gmsh

    def reversed_winding(*args, **kwargs):
        xyz, per_face = real(*args, **kwargs)
        for fm in per_face:
            fm.triangles = fm.triangles[:, [1, 0, 2]]  # every face wound inward
        return xyz, per_face

    monkeypatch.setattr(tess, "_mesh_with_gmsh", reversed_winding)
    repaired = tessellate_faces(part, [1, 2, 4], TARGET)
    assert np.allclose(repaired.normals, reference.normals)
    _, a = tri_normals(repaired)
    _, b = tri_normals(reference)
    assert np.allclose(a, b)
    assert_outward_by_classifier(part, repaired)


SLIVER_RIB = [16, 17, 18, 19, 55, 56, 57, 58, 59, 60, 77, 78, 79, 80, 90]  # FaceN of the faces in the file


@pytest.mark.parametrize("strategy", [MeshStrategy.PER_FACE, MeshStrategy.BREPMESH])
def test_a_sliver_face_no_mesher_can_mesh_is_left_out_not_the_feature(tmp_path: Path, strategy: MeshStrategy) -> None:
    """tests/data/sliver_fillet_rib.brep: a generated arc rib (training set part 108, seed 2026) whose 15
    faces include a 0.1 mm2 torus patch where its fillets meet (Face58). gmsh cannot mesh that patch
    ("Impossible to mesh periodic surface") and BRepMesh gives it no triangle, which used to lose the
    whole rib. The face-by-face meshers now leave out a face smaller than two target triangles."""
    import shutil

    from ffc_cad.cad.slivers import negligible_face
    from ffc_cad.cad.tessellate import _read_faces_brep, face_area

    brep = tmp_path / "rib.brep"
    shutil.copy(Path(__file__).parent / "data" / "sliver_fillet_rib.brep", brep)
    faces = _read_faces_brep(brep)
    areas = dict(zip(SLIVER_RIB, (face_area(f) for f in faces)))
    assert areas[58] < 0.25 and negligible_face(faces[SLIVER_RIB.index(58)], 0.5)
    assert sum(a for n, a in areas.items() if n != 58) > 400
    mesh = mesh_brep(brep, SLIVER_RIB, 0.5, strategy, "rib")
    owners = set(np.unique(mesh.vertex_face).tolist())
    assert 58 not in owners and owners <= set(SLIVER_RIB)
    assert owners >= {n for n in SLIVER_RIB if areas[n] > 5.0}  # every face that matters is in the mesh
    p = mesh.vertices[mesh.triangles]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
    assert area == pytest.approx(sum(areas.values()), rel=0.03)
    assert 0.35 < mesh.edge_stats()["mean"] < 0.65


def test_a_sliver_does_not_excuse_a_face_that_matters(tmp_path: Path) -> None:
    """Only faces smaller than two target triangles may be left out: at a 0.1 mm edge the same patch is
    a face the mesh must hold, and the face-by-face gmsh mesher fails on it, naming it."""
    import shutil

    brep = tmp_path / "rib.brep"
    shutil.copy(Path(__file__).parent / "data" / "sliver_fillet_rib.brep", brep)
    with pytest.raises(InputError, match="Face58"):
        mesh_brep(brep, SLIVER_RIB, 0.2, MeshStrategy.PER_FACE, "rib")


GAPPY_PAD = [46, 53, 56]  # FaceN of the faces in the file


def test_a_face_with_gaps_between_its_edges_is_healed_not_lost(tmp_path: Path) -> None:
    """tests/data/gappy_fillet_pad.brep: a generated round pad (training set part 12, seed 2026, the ninth
    model's generator) whose B-spline base fillet (Face46) has gaps between its edges in the written STEP.
    No gmsh strategy meshes it ("not forming a closed loop") and BRepMesh gives it no triangle, which lost
    the feature. The BRepMesh fallback now heals such a face (ShapeFix_Face within a tenth of the edge
    length) and meshes it alone; the file is not changed."""
    import hashlib
    import shutil

    from OCP.BRep import BRep_Tool
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.BRepTools import BRepTools
    from OCP.ShapeAnalysis import ShapeAnalysis_Wire
    from OCP.TopLoc import TopLoc_Location

    from ffc_cad.cad.tessellate import _read_faces_brep, face_area

    brep = tmp_path / "pad.brep"
    shutil.copy(Path(__file__).parent / "data" / "gappy_fillet_pad.brep", brep)
    before = hashlib.sha256(brep.read_bytes()).hexdigest()
    faces = _read_faces_brep(brep)
    fillet = faces[GAPPY_PAD.index(46)]
    # the fixture still has the fault: gaps in the fillet's wire, and no triangle from BRepMesh
    assert ShapeAnalysis_Wire(BRepTools.OuterWire_s(fillet), fillet, 1e-4).CheckGaps3d()
    BRepMesh_IncrementalMesh(fillet, 0.05, False, 0.35, False)
    assert BRep_Tool.Triangulation_s(fillet, TopLoc_Location()) is None
    for strategy in (MeshStrategy.FRONTAL_DELAUNAY, MeshStrategy.PER_FACE):
        with pytest.raises(InputError, match="Face46"):
            mesh_brep(brep, GAPPY_PAD, 0.5, strategy, "pad")
    mesh = mesh_brep(brep, GAPPY_PAD, 0.5, MeshStrategy.BREPMESH, "pad")
    owners, counts = np.unique(mesh.vertex_face, return_counts=True)
    assert owners.tolist() == GAPPY_PAD and counts.min() > 500
    p = mesh.vertices[mesh.triangles]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
    areas = {n: face_area(f) for n, f in zip(GAPPY_PAD, _read_faces_brep(brep))}
    assert area == pytest.approx(sum(areas.values()), rel=0.02)
    # the healed fillet's own triangles cover its area (not a patch of it)
    fil = np.all(mesh.vertex_face[mesh.triangles] == 46, axis=1)
    assert 0.5 * np.linalg.norm(np.cross(p[fil, 1] - p[fil, 0], p[fil, 2] - p[fil, 0]), axis=1).sum() == \
        pytest.approx(areas[46], rel=0.05)
    assert 0.4 < mesh.edge_stats()["mean"] < 0.65
    assert hashlib.sha256(brep.read_bytes()).hexdigest() == before


def test_triangles_crowded_at_an_apex_are_merged_before_the_remeshing(tmp_path: Path) -> None:
    """tests/data/apex_bump.brep: the lofted top of a generated bump (training set part 12, seed 2026, the
    tenth model's generator; 1,784 mm2) whose parametrisation collapses at its apex. Every gmsh strategy
    ran out of its CPU-time share on it, and BRepMesh crowds most of its triangles there with edges of no
    size, which pymeshlab's remeshing took minutes over, so the feature was lost. Vertices closer than a
    tenth of the edge length are now merged first."""
    import hashlib
    import shutil

    from OCP.BRepMesh import BRepMesh_IncrementalMesh

    from ffc_cad.cad.brepmesh import MERGE_FRACTION, _merged, _triangulation
    from ffc_cad.cad.tessellate import _read_faces_brep, face_area
    from ffc_cad.mesh.sizing import expected_vertices

    brep = tmp_path / "bump.brep"
    shutil.copy(Path(__file__).parent / "data" / "apex_bump.brep", brep)
    before = hashlib.sha256(brep.read_bytes()).hexdigest()
    face = _read_faces_brep(brep)[0]
    area = face_area(face)
    target = 0.5
    BRepMesh_IncrementalMesh(face, 0.1 * target, False, 0.35, False)
    v, t = _triangulation(face)
    edges = np.linalg.norm(v[t] - v[np.roll(t, 1, axis=1)], axis=2)
    tol = MERGE_FRACTION * target
    # the fixture still crowds: most BRepMesh edges are shorter than the merge distance
    assert (edges < tol).mean() > 0.5 and len(t) > 3 * 2 * expected_vertices(area, target)
    ms = _merged(v, t, tol)  # kept: the mesh below belongs to it
    m = ms.current_mesh()
    vm, tm = m.vertex_matrix(), m.face_matrix()
    merged_edges = np.linalg.norm(vm[tm] - vm[np.roll(tm, 1, axis=1)], axis=2)
    assert merged_edges.min() >= tol * (1 - 1e-6) and len(tm) < len(t) / 3
    p = vm[tm]
    assert 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum() == \
        pytest.approx(area, rel=0.02)
    mesh = mesh_brep(brep, [1], target, MeshStrategy.BREPMESH, "bump")
    p = mesh.vertices[mesh.triangles]
    assert 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum() == \
        pytest.approx(area, rel=0.02)
    assert 0.5 < len(mesh.vertices) / expected_vertices(area, target) < 2.0
    assert 0.4 < mesh.edge_stats()["mean"] < 0.65
    assert hashlib.sha256(brep.read_bytes()).hexdigest() == before
