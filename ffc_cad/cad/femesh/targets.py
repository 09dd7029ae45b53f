"""Which B-rep edges each meshing rule applies to, and their exact geometry (for sizing and the check).

* ``nodes_around_step_deg``: every circular edge (``GeomAbs_Circle``) of the feature's faces. The OCC
  parameter of a circle is its angle, so the arc is ``last - first`` and the circle's frame gives the
  angle of any point about its axis.
* ``ridge_max_spacing_mm``: every CONVEX edge of the feature's faces (measured by
  :mod:`ffc_cad.cad.adjacency`'s edge convexity, not assumed), and, for a round crest (a convex-curved
  face of the feature bounded by tangent edges, which has no ridge edge), every edge bounding that
  crest face; the crest face itself gets an element size of at most the spacing.

Edges are numbered like gmsh curves: ``TopExp::MapShapes(root, EDGE)`` order, 1-based.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepGProp import BRepGProp
from OCP.GeomAbs import GeomAbs_CurveType
from OCP.GProp import GProp_GProps
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS_Edge

from ffc_cad.cad.occt import IndexedMapOfShape as _ShapeMap
from ffc_cad.cad.occt import as_edge

from ffc_cad.cad.adjacency import CONVEX, SMOOTH, _edge_convexity, _face_curvature
from ffc_cad.cad.femesh.features import LabelledFeature, group_name
from ffc_cad.cad.femesh.rules import MeshRules
from ffc_cad.cad.reader import CadPart

__all__ = ["CircleTarget", "EdgeTarget", "RuleTargets", "find_targets", "edge_table"]

_CURVED = 1e-4  #: |curvature| (1/mm) above which a face counts as curved (r < 10 m)


@dataclass(frozen=True)
class CircleTarget:
    """A circular edge under an angular-step rule.

    Attributes:
        feature: group name of the feature (``BOSS_1``).
        edge: 1-based edge number (= gmsh curve tag).
        step_deg: the rule's step.
        centre, axis, xdir: (3,) float circle frame (axis unit, xdir unit at angle 0).
        radius: mm.
        first, last: the arc's angles, radians (``last - first`` = arc).
        n_nodes: nodes to put on the edge (end points included; a full circle's end points coincide).
    """

    feature: str
    edge: int
    step_deg: float
    centre: np.ndarray
    axis: np.ndarray
    xdir: np.ndarray
    radius: float
    first: float
    last: float
    n_nodes: int

    @property
    def arc_deg(self) -> float:
        return math.degrees(self.last - self.first)

    @property
    def closed(self) -> bool:
        return abs(self.arc_deg - 360.0) < 1e-6

    @property
    def segment_mm(self) -> float:
        return self.radius * (self.last - self.first) / (self.n_nodes - 1)


@dataclass(frozen=True)
class EdgeTarget:
    """An edge under a spacing rule.

    Attributes:
        feature: group name.
        edge: 1-based edge number.
        max_spacing_mm: the rule's limit.
        length: mm.
        n_nodes: nodes to put on the edge.
        why: ``convex`` or ``crest`` (bounds a round crest).
        closed: the edge starts where it ends.
    """

    feature: str
    edge: int
    max_spacing_mm: float
    length: float
    n_nodes: int
    why: str
    closed: bool

    @property
    def segment_mm(self) -> float:
        return self.length / (self.n_nodes - 1)


@dataclass
class RuleTargets:
    """Everything the rules ask of the part's edges and faces.

    Attributes:
        circles: angular-step targets.
        edges: spacing targets (an edge already under a step rule is not repeated here; the check
            still measures its spacing).
        face_sizes: ``{FaceN: size}`` from ``size_mm`` rules and round crests (the smallest wins).
    """

    circles: list[CircleTarget] = field(default_factory=list)
    edges: list[EdgeTarget] = field(default_factory=list)
    face_sizes: dict[int, float] = field(default_factory=dict)

    @property
    def curve_nodes(self) -> dict[int, int]:
        """``{edge: n_nodes}``: a circle's step wins over a spacing on the same edge."""
        out = {t.edge: t.n_nodes for t in self.edges}
        out.update({t.edge: t.n_nodes for t in self.circles})
        return out


def edge_table(part: CadPart) -> tuple[_ShapeMap, dict[int, list[tuple[int, object, TopoDS_Edge]]]]:
    """The part's edges in gmsh order, and per edge its faces: ``[(FaceN, orientation, edge)]``."""
    emap = _ShapeMap()
    TopExp.MapShapes_s(part.shape, TopAbs_EDGE, emap)
    faces_of: dict[int, list[tuple[int, object, TopoDS_Edge]]] = {}
    for n, face in enumerate(part.faces, start=1):
        exp = TopExp_Explorer(face, TopAbs_EDGE)
        while exp.More():
            e = as_edge(exp.Current())
            faces_of.setdefault(emap.FindIndex(e), []).append((n, e.Orientation(), e))
            exp.Next()
    return emap, faces_of


def _edge_length(edge: TopoDS_Edge) -> float:
    props = GProp_GProps()
    BRepGProp.LinearProperties_s(edge, props)
    return float(props.Mass())


def _vec(d) -> np.ndarray:  # noqa: ANN001 - gp_Dir / gp_Pnt
    return np.array([d.X(), d.Y(), d.Z()], dtype=np.float64)


def _circle(feature: str, k: int, edge: TopoDS_Edge, step: float) -> CircleTarget | None:
    curve = BRepAdaptor_Curve(edge)
    if curve.GetType() != GeomAbs_CurveType.GeomAbs_Circle:
        return None
    circ = curve.Circle()
    pos = circ.Position()
    first, last = curve.FirstParameter(), curve.LastParameter()
    arc = math.degrees(last - first)
    n_seg = max(1, round(arc / step))
    return CircleTarget(feature, k, step, _vec(circ.Location()), _vec(pos.Direction()), _vec(pos.XDirection()),
                        float(circ.Radius()), float(first), float(last), n_seg + 1)


def _convexity(own: list[tuple[int, object, TopoDS_Edge]], part: CadPart) -> int | None:
    distinct = {n: (o, e) for n, o, e in own}
    if len(distinct) != 2:
        return None  # a seam, a free or a non-manifold edge
    (na, (oa, ea)), (nb, _) = distinct.items()
    res = _edge_convexity(ea, part.face(na), part.face(nb), oa, 8.0)
    return None if res is None else res[0]


def _is_round_crest(part: CadPart, n: int) -> bool:
    face = part.face(n)
    kmin, kmax = _face_curvature(face, BRepAdaptor_Surface(face))
    return kmax > _CURVED and kmin > -_CURVED


def find_targets(part: CadPart, features: list[LabelledFeature], rules: MeshRules) -> RuleTargets:
    """Apply the rules of each feature's class to its faces' edges.

    Args:
        part: the part.
        features: labelled features (checked face numbers).
        rules: the rules.

    Returns:
        the targets, in feature order then edge order (deterministic).
    """
    emap, faces_of = edge_table(part)
    out = RuleTargets()
    for feat in features:
        cls = rules.for_class(feat.label)
        name = group_name(feat.label, feat.id)
        mine = set(feat.faces)
        edges = sorted({k for k, own in faces_of.items() if any(n in mine for n, _, _ in own)})
        edges = [k for k in edges if not BRep_Tool.Degenerated_s(as_edge(emap.FindKey(k)))]
        if cls.size_mm is not None:
            for n in feat.faces:
                out.face_sizes[n] = min(out.face_sizes.get(n, math.inf), cls.size_mm)
        if cls.nodes_around_step_deg is not None:
            for k in edges:
                t = _circle(name, k, as_edge(emap.FindKey(k)), cls.nodes_around_step_deg)
                if t is not None:
                    out.circles.append(t)
        if cls.ridge_max_spacing_mm is not None:
            limit = cls.ridge_max_spacing_mm
            conv = {k: _convexity(faces_of[k], part) for k in edges}
            smooth_faces: set[int] = set()
            for k in edges:
                fs = {m for m, _, _ in faces_of[k]}
                if len(fs) == 2 and fs <= mine and conv[k] == SMOOTH:
                    smooth_faces |= fs
            crest_faces = {n for n in sorted(smooth_faces) if _is_round_crest(part, n)}
            target = min(limit, cls.size_mm or rules.size_mm, rules.size_mm)  # never coarser than around it
            for n in crest_faces:
                out.face_sizes[n] = min(out.face_sizes.get(n, math.inf), target)
            for k in edges:
                own = faces_of[k]
                why = "convex" if conv[k] == CONVEX else (
                    "crest" if any(n in crest_faces for n, _, _ in own) else "")
                if not why:
                    continue
                e = as_edge(emap.FindKey(k))
                length = _edge_length(e)
                v0, v1 = TopExp.FirstVertex_s(e), TopExp.LastVertex_s(e)
                closed = v0.IsSame(v1)
                n_seg = max(2 if closed else 1, math.ceil(length / target - 1e-9))
                out.edges.append(EdgeTarget(name, k, limit, length, n_seg + 1, why, closed))
    return out
