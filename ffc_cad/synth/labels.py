"""An independent geometric check of written labels.

Rule: every face named by feature F lies on F's own solid (its protrusion plus its hole tool), grown by
twice F's base-fillet radius (a rolling-ball blend of radius r stays within 2r of the surfaces it joins)
and a small tolerance; no unlabelled face lies wholly on any feature's solid.
Faces are sampled at triangle centroids of a fine OCP tessellation of the STEP as re-read.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.gp import gp_Pnt
from OCP.TopoDS import TopoDS_Shape

from ffc_cad.cad.reader import load_part
from ffc_cad.featuremap import load_feature_map
from ffc_cad.synth.gallery import face_triangles
from ffc_cad.synth.stepio import quiet_stdout

__all__ = ["Envelope", "check_labels", "face_samples"]

TOL = 0.15  #: mm: tessellation deflection plus slack


@dataclass
class Envelope:
    """A feature's own solids (world coordinates) and its base-fillet radius ``grow``: its faces may lie
    up to ``2 * grow`` (+ tolerance) outside the solids."""

    solids: list[TopoDS_Shape]
    grow: float


def face_samples(face, n: int, rng: np.random.Generator) -> np.ndarray:  # noqa: ANN001 - TopoDS_Face
    """Up to ``n`` triangle centroids of a meshed face (largest triangles first, then random)."""
    tri = face_triangles(face, 0.05)
    if not len(tri):
        return np.zeros((0, 3))
    cents = tri.mean(axis=1)
    if len(cents) <= n:
        return cents
    return cents[rng.choice(len(cents), size=n, replace=False)]


def _distance(p: np.ndarray, solids: list[TopoDS_Shape]) -> float:
    v = BRepBuilderAPI_MakeVertex(gp_Pnt(*map(float, p))).Vertex()
    best = np.inf
    for s in solids:
        d = BRepExtrema_DistShapeShape(v, s)
        if d.IsDone():
            best = min(best, 0.0 if d.InnerSolution() else float(d.Value()))
    return best


def check_labels(step_path: Path, fmap_path: Path, envelopes: dict[str, Envelope], samples: int = 6,
                 seed: int = 0) -> list[str]:
    """Check a written part against its features' solids.

    Args:
        step_path, fmap_path: the written part and its feature map.
        envelopes: feature id -> :class:`Envelope` (from rebuilding the part in memory).
        samples: points per face.
        seed: sampling seed.

    Returns:
        Problems found, one line each (empty when the labels pass).
    """
    rng = np.random.default_rng(seed)
    with quiet_stdout():
        part = load_part(step_path)
    fmap = load_feature_map(fmap_path)
    BRepMesh_IncrementalMesh(part.shape, 0.05, False, 0.3, False)
    owner = {n: f.id for f in fmap.features for n in f.faces}
    problems: list[str] = []
    if set(envelopes) != {f.id for f in fmap.features}:
        problems.append(f"feature ids differ: map {sorted(f.id for f in fmap.features)} vs {sorted(envelopes)}")
        return problems
    for i, face in enumerate(part.faces, start=1):
        pts = face_samples(face, samples, rng)
        if not len(pts):
            continue
        fid = owner.get(i)
        if fid is not None:
            env = envelopes[fid]
            worst = max(_distance(p, env.solids) for p in pts)
            if worst > 2.0 * env.grow + TOL:
                problems.append(f"Face{i} ({fid}) lies {worst:.2f} mm off its feature")
        else:
            for eid, env in envelopes.items():
                if all(_distance(p, env.solids) <= TOL for p in pts):
                    problems.append(f"unlabelled Face{i} lies on feature {eid}")
                    break
    return problems
