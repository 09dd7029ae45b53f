"""Face adjacency graph of a part, with edge convexity and face curvature, for feature extraction.

Conventions (checked on a box and a drilled box in ``tests/test_extract.py``):

* a face's outward normal is its surface normal, reversed when the face is ``REVERSED`` in the part;
* an edge shared by faces ``a`` and ``b`` is *convex* when the material angle across it is below 180
  degrees (box edges), *concave* above (the foot of a boss), *smooth* when the two normals differ by
  less than ``smooth_deg`` (tangent fillets);
* a face's principal curvatures are signed so that POSITIVE means convex (a sphere seen from outside)
  and negative means concave (a hole, a blending fillet).

Everything here is measured at a few sample points, not assumed from the surface type, so B-spline
faces are handled like analytic ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
from OCP.BRepGProp import BRepGProp
from OCP.BRepLProp import BRepLProp_SLProps
from OCP.BRepTools import BRepTools
from OCP.GProp import GProp_GProps
from OCP.IntTools import IntTools_FClass2d
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_IN, TopAbs_REVERSED, TopAbs_SHELL, TopAbs_SOLID
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS_Face
from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec

from ffc_cad.cad.occt import IndexedMapOfShape as _ShapeMap
from ffc_cad.cad.occt import as_edge
from ffc_cad.cad.reader import CadPart, surface_type

__all__ = ["CONVEX", "CONCAVE", "SMOOTH", "FaceGraph", "build_face_graph"]

CONVEX, CONCAVE, SMOOTH = 1, -1, 0

_EDGE_SAMPLES = (0.25, 0.5, 0.75)  #: edge parameters (fractions of the range) where convexity is measured
_POINTS_PER_EDGE = 5
_GRID = (0.1, 0.3, 0.5, 0.7, 0.9)  #: fractions of a face's parameter box where curvature is sampled  #: points per edge for face extents (rotation-invariant diameters)


@dataclass(frozen=True)
class FaceGraph:
    """The faces of a part as a graph (0-based face indices: index ``i`` is ``Face{i+1}``).

    Attributes:
        n_faces: number of faces.
        area: (n,) face areas, mm^2.
        curvature: (n, 2) signed principal curvatures (min, max), 1/mm, positive = convex.
        surface: (n,) surface type names (see :func:`ffc_cad.cad.reader.surface_type`).
        plane: (n, 4) unit outward normal and offset ``d`` (``n . x = d``) of planar faces, NaN otherwise.
        geometry: (n, 8) the underlying analytic surface, for "same surface" tests (NaN when not analytic):
            plane ``[nx, ny, nz, d, 0, 0, 0, 0]`` (outward normal); cylinder / cone / sphere / torus
            ``[ax, ay, az, px, py, pz, r, s]``: axis direction (sign made canonical), the axis point nearest
            the origin (sphere: centre; torus: centre), radius (cone: semi-angle; torus: major radius),
            ``s`` = +1 convex side outward, -1 inside.
        solid: (n,) index of the solid each face belongs to (-1: a free face); in a part without a solid
            (a surface model) the index of its shell.
        points: per face, (k, 3) points on its boundary (for extents).
        edges: (m, 2) the two faces of each shared manifold edge (a < b).
        kind: (m,) CONVEX, CONCAVE or SMOOTH.
        angle: (m,) angle between the two outward normals, degrees (0 = tangent).
    """

    n_faces: int
    area: np.ndarray
    curvature: np.ndarray
    surface: tuple[str, ...]
    plane: np.ndarray
    geometry: np.ndarray
    solid: np.ndarray
    points: tuple[np.ndarray, ...]
    edges: np.ndarray
    kind: np.ndarray
    angle: np.ndarray


def _outward_normal(face: TopoDS_Face, surf: BRepAdaptor_Surface, u: float, v: float) -> np.ndarray | None:
    props = BRepLProp_SLProps(surf, u, v, 1, 1e-9)
    if not props.IsNormalDefined():
        return None
    n = props.Normal()
    out = np.array([n.X(), n.Y(), n.Z()])
    return -out if face.Orientation() == TopAbs_REVERSED else out


def _face_curvature(face: TopoDS_Face, surf: BRepAdaptor_Surface) -> tuple[float, float]:
    """Median signed (min, max) principal curvature at grid points of the face's parameter box that lie
    INSIDE the face (all grid points when none does).

    Only inside points count because a trimmed face may cover a small part of its surface: the visible
    top of a B-spline bump is convex while the buried flare of the same surface is concave. The median
    keeps one odd sample (a pole) from deciding.
    """
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    sign = 1.0 if face.Orientation() == TopAbs_REVERSED else -1.0  # OCCT: convex = negative w.r.t. normal
    classifier = IntTools_FClass2d(face, 1e-7)
    samples: list[tuple[float, float, bool]] = []
    for fu in _GRID:
        for fv in _GRID:
            u, v = u0 + fu * (u1 - u0), v0 + fv * (v1 - v0)
            samples.append((u, v, classifier.Perform(gp_Pnt2d(u, v)) == TopAbs_IN))
    inside = [(u, v) for u, v, ok in samples if ok] or [(u, v) for u, v, _ in samples]
    kmins, kmaxs = [], []
    for u, v in inside:
        props = BRepLProp_SLProps(surf, u, v, 2, 1e-9)
        if not props.IsCurvatureDefined():
            continue
        a, b = sign * props.MinCurvature(), sign * props.MaxCurvature()
        kmins.append(min(a, b))
        kmaxs.append(max(a, b))
    if not kmins:
        return 0.0, 0.0
    return float(np.median(kmins)), float(np.median(kmaxs))


def _axial_key(surf: BRepAdaptor_Surface, kind: str, reversed_: bool) -> np.ndarray:
    """``[axis dir, axis point nearest the origin (sphere: centre), radius or semi-angle, side]``."""
    if kind == "torus":
        tor = surf.Torus()
        ax = tor.Axis()
        d = np.array([ax.Direction().X(), ax.Direction().Y(), ax.Direction().Z()])
        c = np.array([ax.Location().X(), ax.Location().Y(), ax.Location().Z()])
        k = int(np.argmax(np.abs(d)))
        if d[k] < 0:
            d = -d
        return np.array([*d, *c, tor.MajorRadius(), -1.0 if reversed_ else 1.0])
    if kind == "sphere":
        sp = surf.Sphere()
        c = sp.Location()
        return np.array([0.0, 0.0, 0.0, c.X(), c.Y(), c.Z(), sp.Radius(), -1.0 if reversed_ else 1.0])
    if kind == "cylinder":
        g = surf.Cylinder()
        size = g.Radius()
    else:
        g = surf.Cone()
        size = g.SemiAngle()
    ax = g.Axis()
    d = np.array([ax.Direction().X(), ax.Direction().Y(), ax.Direction().Z()])
    loc = np.array([ax.Location().X(), ax.Location().Y(), ax.Location().Z()])
    if kind == "cone":  # a cone's apex pins it down; keep the direction's sign (the cone opens one way)
        ap = g.Apex()
        loc = np.array([ap.X(), ap.Y(), ap.Z()])
    else:
        k = int(np.argmax(np.abs(d)))
        if d[k] < 0:
            d = -d  # a cylinder is the same whichever way its axis points
        loc = loc - (loc @ d) * d
    return np.array([*d, *loc, size, -1.0 if reversed_ else 1.0])


def _edge_points(edge, n: int) -> list[np.ndarray]:  # noqa: ANN001 - TopoDS_Edge
    if BRep_Tool.Degenerated_s(edge):
        return []
    curve = BRepAdaptor_Curve(edge)
    t0, t1 = curve.FirstParameter(), curve.LastParameter()
    out = []
    for i in range(n):
        p = curve.Value(t0 + (t1 - t0) * i / max(n - 1, 1))
        out.append(np.array([p.X(), p.Y(), p.Z()]))
    return out


def _edge_convexity(edge, fa: TopoDS_Face, fb: TopoDS_Face, ori_a, smooth_deg: float  # noqa: ANN001
                    ) -> tuple[int, float] | None:
    """Convexity of ``edge`` between ``fa`` and ``fb``: (kind, angle in degrees), or None if unmeasurable.

    With ``t`` the edge tangent oriented as the edge runs in ``fa`` (material on the left of ``t`` seen
    from outside ``fa``), the edge is convex when ``(n_a x n_b) . t > 0``.
    """
    curve = BRepAdaptor_Curve(edge)
    t0, t1 = curve.FirstParameter(), curve.LastParameter()
    ca, cb = BRepAdaptor_Curve2d(edge, fa), BRepAdaptor_Curve2d(edge, fb)
    sa, sb = BRepAdaptor_Surface(fa), BRepAdaptor_Surface(fb)
    score, angles = 0.0, []
    for frac in _EDGE_SAMPLES:
        t = t0 + frac * (t1 - t0)
        p, d1 = gp_Pnt(), gp_Vec()
        curve.D1(t, p, d1)
        tan = np.array([d1.X(), d1.Y(), d1.Z()])
        norm = np.linalg.norm(tan)
        if norm < 1e-12:
            continue
        tan /= norm
        if ori_a == TopAbs_REVERSED:
            tan = -tan
        uva, uvb = ca.Value(t), cb.Value(t)
        na = _outward_normal(fa, sa, uva.X(), uva.Y())
        nb = _outward_normal(fb, sb, uvb.X(), uvb.Y())
        if na is None or nb is None:
            continue
        cross = np.cross(na, nb)
        angles.append(math.degrees(math.atan2(np.linalg.norm(cross), float(na @ nb))))
        score += float(cross @ tan)
    if not angles:
        return None
    angle = float(np.median(angles))
    if angle < smooth_deg:
        return SMOOTH, angle
    return (CONVEX if score > 0 else CONCAVE), angle


def build_face_graph(part: CadPart, smooth_deg: float = 8.0) -> FaceGraph:
    """Measure the faces and shared edges of ``part``.

    Args:
        part: the part (faces numbered as in :class:`~ffc_cad.cad.reader.CadPart`).
        smooth_deg: edges whose two normals differ by less than this are SMOOTH (tangent).

    Returns:
        the :class:`FaceGraph`. Seam edges (one face on both sides), free edges and non-manifold edges
        (three or more faces) carry no graph edge, except that a non-manifold edge links its faces
        pairwise as SMOOTH so that connectivity is kept.
    """
    faces = part.faces
    n = len(faces)
    fmap = _ShapeMap()
    for f in faces:
        fmap.Add(f)
    solid_of = np.full(n, -1, dtype=int)
    smap = _ShapeMap()
    TopExp.MapShapes_s(part.shape, TopAbs_SOLID, smap)
    if smap.Extent() == 0:
        # a surface model (no solid): each shell is the body its faces belong to, as a solid's would be;
        # faces outside every shell stay free
        TopExp.MapShapes_s(part.shape, TopAbs_SHELL, smap)
    for s in range(1, smap.Extent() + 1):
        exp = TopExp_Explorer(smap.FindKey(s), TopAbs_FACE)
        while exp.More():
            i = fmap.FindIndex(exp.Current()) - 1
            if i >= 0 and solid_of[i] < 0:
                solid_of[i] = s - 1
            exp.Next()

    area = np.zeros(n)
    curv = np.zeros((n, 2))
    plane = np.full((n, 4), np.nan)
    geom = np.full((n, 8), np.nan)
    kinds: list[str] = []
    for i, f in enumerate(faces):
        props = GProp_GProps()
        BRepGProp.SurfaceProperties_s(f, props)
        area[i] = props.Mass()
        surf = BRepAdaptor_Surface(f)
        kinds.append(surface_type(f))
        curv[i] = _face_curvature(f, surf)
        if kinds[-1] == "plane":
            pl = surf.Plane()
            ax = pl.Axis().Direction()
            nrm = np.array([ax.X(), ax.Y(), ax.Z()])
            if f.Orientation() == TopAbs_REVERSED:
                nrm = -nrm
            loc = pl.Location()
            plane[i] = [*nrm, float(nrm @ np.array([loc.X(), loc.Y(), loc.Z()]))]
            geom[i, :4] = plane[i]
            geom[i, 4:] = 0.0
        elif kinds[-1] in ("cylinder", "cone", "sphere", "torus"):
            geom[i] = _axial_key(surf, kinds[-1], f.Orientation() == TopAbs_REVERSED)

    # edge -> its faces, and each face's own orientation of the edge (needed for the tangent's sense)
    emap = _ShapeMap()
    edge_faces: dict[int, list[tuple[int, object]]] = {}
    points: list[list[np.ndarray]] = [[] for _ in range(n)]
    for i, f in enumerate(faces):
        exp = TopExp_Explorer(f, TopAbs_EDGE)
        while exp.More():
            e = exp.Current()
            k = emap.Add(e)
            lst = edge_faces.setdefault(k, [])
            if all(j != i for j, _ in lst):
                lst.append((i, e.Orientation()))
            else:  # a seam: the face meets itself; keep nothing for the graph
                lst.append((i, None))
            exp.Next()
    edge_rows, edge_kind, edge_angle = [], [], []
    for k in range(1, emap.Extent() + 1):
        e = as_edge(emap.FindKey(k))
        own = edge_faces.get(k, [])
        pts = _edge_points(e, _POINTS_PER_EDGE)
        for i in {j for j, _ in own}:
            points[i].extend(pts)
        distinct = [(j, o) for j, o in own if o is not None]
        if BRep_Tool.Degenerated_s(e) or len(distinct) < 2:
            continue
        if len(distinct) > 2:
            ids = sorted({j for j, _ in distinct})
            for a in range(len(ids)):
                for b in range(a + 1, len(ids)):
                    edge_rows.append((ids[a], ids[b]))
                    edge_kind.append(SMOOTH)
                    edge_angle.append(0.0)
            continue
        (ia, oa), (ib, _ob) = distinct
        res = _edge_convexity(e, faces[ia], faces[ib], oa, smooth_deg)
        if res is None:
            res = (SMOOTH, 0.0)
        edge_rows.append((min(ia, ib), max(ia, ib)))
        edge_kind.append(res[0])
        edge_angle.append(res[1])
    pts_arr = tuple(np.array(p) if p else np.zeros((0, 3)) for p in points)
    return FaceGraph(
        n_faces=n,
        area=area,
        curvature=curv,
        surface=tuple(kinds),
        plane=plane,
        geometry=geom,
        solid=solid_of,
        points=pts_arr,
        edges=np.array(edge_rows, dtype=int).reshape(-1, 2),
        kind=np.array(edge_kind, dtype=int),
        angle=np.array(edge_angle, dtype=float),
    )
