"""Measure each rule on a written mesh file (read back with meshio: what the solver gets).

* Boss circle: the nodes on the circle (radial and axial distance below a tolerance) are sorted by
  their angle about the circle's axis; every step between consecutive nodes (and across the seam of a
  full circle) must be the rule's step within ``step_tol_deg``. An arc that is not a whole number of
  steps cannot meet the rule: it is reported as ``unmeetable`` with the steps it got, not dropped.
* Rib edge: the nodes on the edge (within a tolerance of a dense polyline of the exact edge) are
  ordered along it; the largest distance between consecutive nodes must be <= the limit.

Only element corner nodes count: the mid-edge nodes of second-order elements are not mesh nodes in
the sense of the rules (they would halve every step).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from enum import Enum
from pathlib import Path

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.GCPnts import GCPnts_UniformAbscissa
from OCP.TopExp import TopExp
from ffc_cad.cad.occt import as_edge
from scipy.spatial import cKDTree

from ffc_cad.cad.femesh.targets import CircleTarget, EdgeTarget, RuleTargets, edge_table
from ffc_cad.cad.reader import CadPart
from ffc_cad.errors import InputError
from ffc_cad.fileio import atomic_write_text

__all__ = ["Status", "RuleMeasure", "CheckResult", "check_mesh", "read_corner_nodes"]

_MICRO = 0.01  #: an edge shorter than this fraction of its spacing limit may be a single node
_CORNERS = {"triangle": 3, "quad": 4, "triangle6": 3, "quad8": 4, "quad9": 4, "tetra": 4, "tetra10": 4}


class Status(str, Enum):
    OK = "ok"
    VIOLATED = "violated"  #: the mesh breaks the rule
    UNMEETABLE = "unmeetable"  #: the geometry does not allow it (an arc that is not whole steps)


@dataclass
class RuleMeasure:
    """One rule on one edge, as measured.

    Attributes:
        feature: group name.
        rule: ``nodes_around_step_deg`` or ``ridge_max_spacing_mm``.
        edge: the B-rep edge (1-based, ``MapShapes`` order).
        target: the rule's value.
        measured: the largest step (degrees) or spacing (mm).
        min_measured: the smallest step or spacing.
        nodes: nodes found on the edge.
        status: ok / violated / unmeetable.
        note: why, for anything but ok.
    """

    feature: str
    rule: str
    edge: int
    target: float
    measured: float
    min_measured: float
    nodes: int
    status: Status
    note: str = ""


@dataclass
class CheckResult:
    """All measurements of a mesh file."""

    mesh: str
    measures: list[RuleMeasure]

    @property
    def passed(self) -> bool:
        """No rule violated (unmeetable ones are reported, and do not fail the check)."""
        return all(m.status is not Status.VIOLATED for m in self.measures)

    def to_dict(self) -> dict:
        rows = []
        for m in self.measures:
            d = asdict(m)
            d["status"] = m.status.value
            d["measured"] = round(m.measured, 4)
            d["min_measured"] = round(m.min_measured, 4)
            rows.append(d)
        counts = {s.value: sum(m.status is s for m in self.measures) for s in Status}
        return {"format": "ffc-mesh-check/1", "mesh": self.mesh, "passed": self.passed, "counts": counts,
                "features": self.per_feature(), "rules": rows}

    def per_feature(self) -> list[dict]:
        """One row per (feature, rule): edges, worst value, statuses."""
        keyed: dict[tuple[str, str], list[RuleMeasure]] = {}
        for m in self.measures:
            keyed.setdefault((m.feature, m.rule), []).append(m)
        out = []
        for (feat, rule), ms in keyed.items():
            worst = max(ms, key=lambda m: abs(m.measured - m.target) if rule.endswith("deg") else m.measured)
            out.append({"feature": feat, "rule": rule, "target": ms[0].target, "edges": len(ms),
                        "worst": round(worst.measured, 4),
                        "min": round(min(m.min_measured for m in ms), 4),
                        "ok": sum(m.status is Status.OK for m in ms),
                        "violated": sum(m.status is Status.VIOLATED for m in ms),
                        "unmeetable": sum(m.status is Status.UNMEETABLE for m in ms)})
        return out

    def table(self) -> str:
        rows = [("feature", "rule", "target", "edges", "worst", "min", "ok", "violated", "unmeetable")]
        for r in self.per_feature():
            rows.append((r["feature"], r["rule"], f"{r['target']:g}", str(r["edges"]), f"{r['worst']:.3f}",
                         f"{r['min']:.3f}", str(r["ok"]), str(r["violated"]), str(r["unmeetable"])))
        widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
        lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
        lines.insert(1, "  ".join("-" * w for w in widths))
        for m in self.measures:
            if m.status is not Status.OK:
                lines.append(f"{m.status.value}: {m.feature} edge {m.edge}: {m.note}")
        lines.append(f"check: {'passed' if self.passed else 'FAILED'}")
        return "\n".join(lines)

    def write(self, path: Path) -> None:
        atomic_write_text(Path(path), json.dumps(self.to_dict(), indent=2) + "\n")


def read_corner_nodes(path: Path) -> np.ndarray:
    """(k, 3) float coordinates of the element corner nodes of a mesh file (.inp, .msh, .vtu).

    Raises:
        InputError: meshio cannot read it.
    """
    import meshio

    try:
        m = meshio.read(str(path))
    except Exception as exc:  # meshio raises ReadError, KeyError, ValueError...
        raise InputError(f"cannot read the mesh: {exc}", path) from None
    used = [c.data[:, :_CORNERS[c.type]].ravel() for c in m.cells if c.type in _CORNERS]
    if not used:
        raise InputError("the mesh holds no elements", path)
    return np.asarray(m.points[np.unique(np.concatenate(used))], dtype=np.float64)


def _measure_circle(t: CircleTarget, pts: np.ndarray, tree: cKDTree, tol: float, step_tol: float) -> RuleMeasure:
    idx = np.asarray(tree.query_ball_point(t.centre, t.radius + tol), dtype=np.int64)
    p = pts[idx] - t.centre
    h = p @ t.axis
    radial = p - np.outer(h, t.axis)
    r = np.linalg.norm(radial, axis=1)
    on = (np.abs(h) < tol) & (np.abs(r - t.radius) < tol)
    ydir = np.cross(t.axis, t.xdir)
    ang = np.arctan2(radial[on] @ ydir, radial[on] @ t.xdir)
    rel = np.mod(ang - t.first, 2 * np.pi)  # angle from the arc's start, in [0, 2 pi)
    span = t.last - t.first
    if not t.closed:
        rel = np.where(rel > span + (2 * np.pi - span) / 2, rel - 2 * np.pi, rel)  # just before the start
        rel = rel[(rel > -1e-6) & (rel < span + 1e-6)]
    rel = np.unique(np.round(np.sort(rel), 12))
    rule = "nodes_around_step_deg"
    if len(rel) < 2:
        return RuleMeasure(t.feature, rule, t.edge, t.step_deg, math.nan, math.nan, len(rel), Status.VIOLATED,
                           "fewer than 2 nodes found on the circle")
    steps = np.diff(rel)
    if t.closed:
        steps = np.append(steps, 2 * np.pi - rel[-1] + rel[0])
    steps = np.degrees(steps)
    big, small = float(steps.max()), float(steps.min())
    whole = abs(t.arc_deg / t.step_deg - round(t.arc_deg / t.step_deg)) * t.step_deg <= 1e-6 * max(t.arc_deg, 1)
    ok = abs(big - t.step_deg) <= step_tol and abs(small - t.step_deg) <= step_tol
    if ok:
        return RuleMeasure(t.feature, rule, t.edge, t.step_deg, big, small, len(rel), Status.OK)
    if not whole:
        return RuleMeasure(t.feature, rule, t.edge, t.step_deg, big, small, len(rel), Status.UNMEETABLE,
                           f"arc of {t.arc_deg:.2f} deg (r {t.radius:.2f} mm) is not a multiple of {t.step_deg:g} "
                           f"deg: {len(steps)} steps of {small:.3f}..{big:.3f} deg")
    return RuleMeasure(t.feature, rule, t.edge, t.step_deg, big, small, len(rel), Status.VIOLATED,
                       f"steps {small:.3f}..{big:.3f} deg on r {t.radius:.2f} mm")


def _edge_polyline(edge, length: float) -> tuple[np.ndarray, float]:  # noqa: ANN001 - TopoDS_Edge
    """(s, 3) points along the edge at equal arc length, and that spacing."""
    n = int(min(5000, max(200, math.ceil(length / 0.01))))
    curve = BRepAdaptor_Curve(edge)
    ua = GCPnts_UniformAbscissa(curve, n, 1e-7)
    if not ua.IsDone() or ua.NbPoints() < 2:
        ts = np.linspace(curve.FirstParameter(), curve.LastParameter(), n)
    else:
        ts = np.array([ua.Parameter(i) for i in range(1, ua.NbPoints() + 1)])
    pts = np.array([[q.X(), q.Y(), q.Z()] for q in (curve.Value(float(t)) for t in ts)])
    return pts, length / max(len(pts) - 1, 1)


def _geometric_tolerance(edge) -> float:  # noqa: ANN001 - TopoDS_Edge
    """The largest OCCT tolerance of the edge and its two vertices (mm)."""
    return max([BRep_Tool.Tolerance_s(edge)] + [BRep_Tool.Tolerance_s(v) for v in
                                                (TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge)) if not v.IsNull()])


def _measure_edge(t: EdgeTarget, emap, pts: np.ndarray, tree: cKDTree) -> RuleMeasure:  # noqa: ANN001
    edge = as_edge(emap.FindKey(t.edge))
    poly, h = _edge_polyline(edge, t.length)
    # a node within the B-rep's own tolerance of the edge is on it: gmsh puts the one node of a sliver edge
    # anywhere inside its vertices' tolerance spheres (tens of micrometres off, after a boolean)
    tol = max(0.75 * h, 1e-6, _geometric_tolerance(edge))
    lo, hi = poly.min(axis=0) - tol, poly.max(axis=0) + tol
    centre = 0.5 * (lo + hi)
    idx = np.asarray(tree.query_ball_point(centre, 0.5 * float(np.linalg.norm(hi - lo)) + tol), dtype=np.int64)
    rule = "ridge_max_spacing_mm"
    if len(idx) == 0:
        return RuleMeasure(t.feature, rule, t.edge, t.max_spacing_mm, math.nan, math.nan, 0, Status.VIOLATED,
                           "no node found on the edge")
    d, pos = cKDTree(poly).query(pts[idx])
    on = d < tol
    order = np.argsort(pos[on], kind="stable")
    nodes = pts[idx][on][order]
    if t.closed and len(nodes):
        nodes = np.vstack([nodes, nodes[:1]])
    if len(nodes) < 2:
        if len(nodes) == 1 and t.length <= _MICRO * t.max_spacing_mm:
            # a sliver edge (a few micrometres, from a boolean) that gmsh merges into one node: no
            # spacing along it can exceed its length
            return RuleMeasure(t.feature, rule, t.edge, t.max_spacing_mm, t.length, t.length, 1, Status.OK,
                               f"{t.length:.4f} mm edge meshed as one node")
        return RuleMeasure(t.feature, rule, t.edge, t.max_spacing_mm, math.nan, math.nan, len(nodes),
                           Status.VIOLATED, "fewer than 2 nodes found on the edge")
    gaps = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
    gaps = gaps[gaps > 1e-9]
    big, small = float(gaps.max()), float(gaps.min())
    status = Status.OK if big <= t.max_spacing_mm + 1e-9 else Status.VIOLATED
    note = "" if status is Status.OK else f"largest spacing {big:.3f} mm > {t.max_spacing_mm:g} mm ({t.why} edge)"
    return RuleMeasure(t.feature, rule, t.edge, t.max_spacing_mm, big, small, len(nodes) - int(t.closed), status,
                       note)


def check_mesh(path: Path, part: CadPart, targets: RuleTargets, step_tol_deg: float = 0.5) -> CheckResult:
    """Measure every rule target on the mesh file ``path``.

    Args:
        path: a written ``.inp``/``.msh``/``.vtu``.
        part: the part it was meshed from (the exact edges).
        targets: the rule targets it was meshed with.
        step_tol_deg: allowed deviation of every angular step.

    Returns:
        one :class:`RuleMeasure` per target (circles, then edges), in target order.
    """
    pts = read_corner_nodes(Path(path))
    tree = cKDTree(pts)
    scale = float(np.ptp(pts, axis=0).max()) if len(pts) else 1.0
    tol = max(1e-4, 1e-6 * scale)
    emap, _ = edge_table(part)
    measures = [_measure_circle(t, pts, tree, tol, step_tol_deg) for t in targets.circles]
    measures += [_measure_edge(t, emap, pts, tree) for t in targets.edges]
    return CheckResult(str(path), measures)
