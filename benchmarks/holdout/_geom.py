"""Shared OCP helpers for the hold-out benchmark: face sample points, distances, coarse renders.

Written independently of ffc_cad/synth (which the hold-out author did not read).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.gp import gp_Pnt
from OCP.TopLoc import TopLoc_Location
from OCP.TopAbs import TopAbs_REVERSED


def mesh_shape(shape, deflection: float = 0.3, angle: float = 0.35) -> None:
    BRepMesh_IncrementalMesh(shape, deflection, False, angle, True)


def face_triangles(face):
    """(V (n,3), T (m,3)) of a meshed face in global coordinates (empty arrays if none)."""
    loc = TopLoc_Location()
    tri = BRep_Tool.Triangulation_s(face, loc)
    if tri is None:
        return np.zeros((0, 3)), np.zeros((0, 3), int)
    trsf = loc.Transformation()
    V = []
    for i in range(1, tri.NbNodes() + 1):
        p = tri.Node(i).Transformed(trsf)
        V.append((p.X(), p.Y(), p.Z()))
    T = []
    rev = face.Orientation() == TopAbs_REVERSED
    for i in range(1, tri.NbTriangles() + 1):
        a, b, c = tri.Triangle(i).Get()
        T.append((a - 1, c - 1, b - 1) if rev else (a - 1, b - 1, c - 1))
    return np.asarray(V, float), np.asarray(T, int)


def face_sample_points(face, k: int = 3) -> list[tuple[float, float, float]]:
    """Points exactly on ``face``: surface points at the UV centroids of its k largest triangles."""
    loc = TopLoc_Location()
    tri = BRep_Tool.Triangulation_s(face, loc)
    surf = BRepAdaptor_Surface(face)
    if tri is None or not tri.HasUVNodes():
        c = surf.Value((surf.FirstUParameter() + surf.LastUParameter()) / 2,
                       (surf.FirstVParameter() + surf.LastVParameter()) / 2)
        return [(c.X(), c.Y(), c.Z())]
    V, T = face_triangles(face)
    if len(T) == 0:
        return []
    areas = np.linalg.norm(np.cross(V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]]), axis=1)
    out = []
    for ti in np.argsort(-areas)[:k]:
        a, b, c = tri.Triangle(int(ti) + 1).Get()
        uv = [tri.UVNode(j) for j in (a, b, c)]
        u = sum(p.X() for p in uv) / 3
        v = sum(p.Y() for p in uv) / 3
        p = surf.Value(u, v)
        out.append((p.X(), p.Y(), p.Z()))
    return out


def dist_point_shape(pt, shape) -> float:
    v = BRepBuilderAPI_MakeVertex(gp_Pnt(*pt)).Vertex()
    d = BRepExtrema_DistShapeShape(v, shape)
    d.Perform()
    return float(d.Value()) if d.IsDone() else float("inf")


COLOURS = {"boss": (0.9, 0.15, 0.1), "rib": (0.15, 0.35, 0.95), "other": (1.0, 0.7, 0.1)}
BASE = (0.78, 0.78, 0.78)


def render(faces, labels: dict[int, str], out_png: Path | str, title: str = "", views=((25, -60), (-35, 120)),
           deflection: float | None = None) -> None:
    """PNG of ``faces`` (list of TopoDS_Face, index 0 = Face1) coloured by ``labels`` (FaceN -> class)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    from OCP.TopoDS import TopoDS_Compound
    from OCP.BRep import BRep_Builder

    comp = TopoDS_Compound()
    bb = BRep_Builder()
    bb.MakeCompound(comp)
    for f in faces:
        bb.Add(comp, f)
    allv = []
    polys, cols = [], []
    # mesh with a deflection relative to the size
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    box = Bnd_Box()
    BRepBndLib.Add_s(comp, box)
    lo, hi = box.CornerMin(), box.CornerMax()
    x0, y0, z0, x1, y1, z1 = lo.X(), lo.Y(), lo.Z(), hi.X(), hi.Y(), hi.Z()
    size = max(x1 - x0, y1 - y0, z1 - z0)
    mesh_shape(comp, deflection or size / 150, 0.4)
    light = np.array([0.3, -0.4, 0.85])
    light /= np.linalg.norm(light)
    for i, f in enumerate(faces, 1):
        V, T = face_triangles(f)
        if len(T) == 0:
            continue
        base = np.array(COLOURS.get(labels.get(i), (0.3, 0.8, 0.3)) if i in labels else BASE)
        tri = V[T]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-12
        shade = 0.45 + 0.55 * np.abs(n @ light)
        for t, s in zip(tri, shade):
            polys.append(t)
            cols.append(tuple(np.clip(base * s, 0, 1)))
        allv.append(V)
    allv = np.vstack(allv)
    c = (allv.max(0) + allv.min(0)) / 2
    r = (allv.max(0) - allv.min(0)).max() / 2
    fig = plt.figure(figsize=(6 * len(views), 6))
    for k, (el, az) in enumerate(views):
        ax = fig.add_subplot(1, len(views), k + 1, projection="3d")
        pc = Poly3DCollection(polys, facecolors=cols, edgecolors="none", linewidths=0)
        ax.add_collection3d(pc)
        ax.set_xlim(c[0] - r, c[0] + r)
        ax.set_ylim(c[1] - r, c[1] + r)
        ax.set_zlim(c[2] - r, c[2] + r)
        ax.view_init(el, az)
        ax.set_box_aspect((1, 1, 1))
        ax.set_axis_off()
    fig.suptitle(title + "   red=boss blue=rib amber=other", fontsize=9)
    fig.tight_layout()
    fig.savefig(out_png, dpi=80)
    plt.close(fig)
