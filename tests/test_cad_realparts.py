"""Real public STEP files (../shared/realparts): load, tessellate a few faces, label round trip."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.gp import gp_Pnt
from OCP.ShapeAnalysis import ShapeAnalysis_Shell
from OCP.TopAbs import TopAbs_IN, TopAbs_OUT

from ffc_cad.cad.labels import read_face_labels, write_labeled_step
from ffc_cad.cad.reader import face_table, load_part
from ffc_cad.cad.tessellate import tessellate_faces

pytestmark = pytest.mark.realparts


def pick_faces(rows: list[dict]) -> list[int]:
    """Up to three mid-sized faces (10..500 mm2): a few thousand vertices at 0.5 mm."""
    area = np.array([r["area_mm2"] for r in rows])
    return [int(i) + 1 for i in np.flatnonzero((area > 10) & (area < 500))[:3]]


def test_every_real_part_loads_tessellates_and_keeps_labels(realparts_dir: Path, tmp_path: Path) -> None:
    files = sorted(realparts_dir.glob("*.st*p"))
    assert files
    for path in files:
        part = load_part(path)
        rows = face_table(part)
        assert (part.n_solids >= 1 or part.surface_model) and part.n_faces == len(rows) > 0, path.name
        assert all(r["area_mm2"] > 0 for r in rows), path.name
        faces = pick_faces(rows)
        assert faces, path.name
        mesh = tessellate_faces(part, faces, 0.5)
        assert set(np.unique(mesh.vertex_face)) == set(faces), path.name
        assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0), path.name
        s = mesh.edge_stats()
        assert 0.3 < s["mean"] < 0.6 and s["max"] < 1.0, (path.name, s)
        # label round trip: the labelled faces come back under the same FaceN
        out = tmp_path / f"{path.stem}.step"
        write_labeled_step(part, {f: (f"ffc:boss:f{f}", (1.0, 0.5, 0.0)) for f in faces}, out)
        got = read_face_labels(out)
        assert {f: a.name for f, a in got.items()} == {f: f"ffc:boss:f{f}" for f in faces}, path.name
        p = mesh.vertices[mesh.triangles]
        if part.n_solids == 0:
            # a surface model: sewn into consistently oriented shells, so normals follow the faces
            analysis = ShapeAnalysis_Shell()
            analysis.LoadShells(part.shape)
            assert not analysis.CheckOrientedShells(part.shape, True), path.name
            continue
        # outward: stepping 0.05 mm along a triangle normal leaves the material, stepping back enters it
        n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        c = p.mean(axis=1)
        picks = np.linspace(0, len(c) - 1, 30).astype(int)
        ok = [BRepClass3d_SolidClassifier(part.shape, gp_Pnt(*(c[i] + 0.05 * n[i])), 1e-7).State() == TopAbs_OUT
              and BRepClass3d_SolidClassifier(part.shape, gp_Pnt(*(c[i] - 0.05 * n[i])), 1e-7).State() == TopAbs_IN
              for i in picks]
        assert np.mean(ok) >= 0.9, path.name
