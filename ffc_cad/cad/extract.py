"""Automatic extraction of protrusion features (bosses, ribs, pads, domes...) as face groups.

A human labels a protrusion with ALL its faces (walls, top, hole, its own fillets and the blend at its
foot) and never the base surface it stands on. The method reproduces that from the B-rep topology:

1. Face graph (:mod:`ffc_cad.cad.adjacency`): shared edges classified CONVEX / CONCAVE / SMOOTH, faces'
   signed curvatures.
2. *Blend-like* faces: faces whose concave curvature dominates (blending fillets, holes, bores). They
   separate a protrusion from its base without a sharp edge (the blend is tangent on both sides), so
   they are set aside first.
3. *Regions*: connected components of the other faces over non-concave edges. A protrusion meets its
   base along a concave loop (a sharp foot or a blend), so it never shares a region with the base,
   while a plate, block or bracket body is one region: its faces connect around its convex edges.
4. *Base*: per solid, the region holding its largest face, plus every region wider than
   ``max_size_mm``, plus planar faces lying on a base plane (the floor inside a ring is the base
   surface split by the ring, not part of the ring).
5. Blend-like faces go to the base when they touch no non-base region (internal fillets and bores of
   the body), else to the protrusion they touch.
6. Features: connected components (any edge) of the remaining faces, kept when their extent (the
   diameter of their boundary points, so independent of the part's orientation) lies in
   ``[min_size_mm, max_size_mm]``.

Everything is deterministic: faces are visited in ``FaceN`` order and features are numbered by their
smallest face.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial.distance import pdist

from ffc_cad.cad.adjacency import CONCAVE, SMOOTH, FaceGraph, build_face_graph
from ffc_cad.cad.reader import CadPart
from ffc_cad.errors import InputError
from ffc_cad.featuremap import Feature

__all__ = ["ExtractionDetail", "extract_features", "extract_with_detail", "group_extent"]


@dataclass(frozen=True)
class ExtractionDetail:
    """What :func:`extract_with_detail` decided, for diagnostics and benchmarks (0-based face indices).

    Attributes:
        features: the extracted features.
        base: (n,) True for faces taken as the base body.
        blend: (n,) True for blend-like (concave-dominant) faces.
        region: (n,) region number of each non-blend face (-1 for blend faces).
        rejected: face groups dropped by the size filter, with their extents (mm).
        graph: the face graph.
    """

    features: list[Feature]
    base: np.ndarray
    blend: np.ndarray
    region: np.ndarray
    rejected: list[tuple[tuple[int, ...], float]]
    graph: FaceGraph


def _components(n: int, edges: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Connected-component label of each node over ``edges``; nodes not in ``keep`` get -1."""
    mask = keep[edges[:, 0]] & keep[edges[:, 1]] if len(edges) else np.zeros(0, bool)
    e = edges[mask]
    adj = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    _, lab = connected_components(adj, directed=False)
    lab = lab.astype(int)
    lab[~keep] = -1
    return lab


def group_extent(graph: FaceGraph, faces: np.ndarray | list[int]) -> float:
    """Diameter (mm) of the boundary points of a face group (0-based indices); rotation-invariant.

    Args:
        graph: the face graph.
        faces: the group.

    Returns:
        the largest distance between two boundary points (0.0 for fewer than two points).
    """
    pts = [graph.points[i] for i in faces if len(graph.points[i])]
    if not pts:
        return 0.0
    p = np.unique(np.round(np.vstack(pts), 6), axis=0)
    if len(p) < 2:
        return 0.0
    if len(p) > 600:  # the diameter lies on the convex hull; a hull keeps pdist small on big groups
        from scipy.spatial import ConvexHull, QhullError

        try:
            p = p[ConvexHull(p).vertices]
        except (QhullError, ValueError):
            p = p[:: max(1, len(p) // 600)]
    return float(pdist(p).max())


def _blend_faces(graph: FaceGraph, min_curv: float) -> np.ndarray:
    """Faces whose concave curvature dominates (blends, holes, bores), and saddle patches tangent to them.

    A saddle patch (one concave, one convex direction) tangent to a blend is a blend corner: where a
    foot fillet turns round the end of a rib. Left out, it would weld the rib to its base region.
    """
    kmin, kmax = graph.curvature[:, 0], graph.curvature[:, 1]
    blend = (kmin < -min_curv) & (-kmin > np.abs(kmax))
    saddle = (kmin < -min_curv) & ~blend
    if saddle.any() and len(graph.edges):
        sm = graph.edges[graph.kind == SMOOTH]
        for a, b in ((0, 1), (1, 0)):
            s = sm[saddle[sm[:, a]] & blend[sm[:, b]], a]
            blend[s] = True
    return blend


def _on_base_surface(graph: FaceGraph, base: np.ndarray, cand: np.ndarray, tol_mm: float) -> np.ndarray:
    """Candidate faces lying on the same analytic surface (same side) as a base face of the same solid.

    Such a face is the base surface split by a feature standing around it (the floor inside a ring),
    not part of the feature.
    """
    out = np.zeros(graph.n_faces, bool)
    key = graph.geometry
    ok = ~np.isnan(key[:, 0])
    bp, cp = np.flatnonzero(base & ok), np.flatnonzero(cand & ok)
    if not len(bp) or not len(cp):
        return out
    kb, kc = key[bp], key[cp]
    kind_b = np.array([graph.surface[i] for i in bp])
    kind_c = np.array([graph.surface[i] for i in cp])
    same = (kind_c[:, None] == kind_b[None, :]) & (graph.solid[cp][:, None] == graph.solid[bp][None, :])
    same &= np.abs(kc[:, None, :] - kb[None, :, :]).max(axis=2) < tol_mm
    out[cp[same.any(axis=1)]] = True
    return out


def extract_with_detail(part: CadPart, *, min_size_mm: float = 3.0, max_size_mm: float = 150.0,
                        smooth_deg: float = 8.0, blend_min_curvature: float = 1e-3,
                        graph: FaceGraph | None = None) -> ExtractionDetail:
    """Like :func:`extract_features`, also returning the intermediate decisions.

    Args:
        part: the part.
        min_size_mm: smallest feature extent kept (smaller groups are chamfer slivers and the like).
        max_size_mm: largest feature extent kept; wider regions count as base body.
        smooth_deg: normals closer than this make an edge SMOOTH (tangent).
        blend_min_curvature: 1/mm; a face is blend-like only when more concave than this.
        graph: a face graph already built for ``part`` (built when None).

    Returns:
        the :class:`ExtractionDetail`.

    Raises:
        InputError: a size bound is not positive or ``min_size_mm > max_size_mm``.
    """
    if not (min_size_mm >= 0 and max_size_mm > 0 and min_size_mm <= max_size_mm):
        raise InputError(f"bad feature size bounds: min {min_size_mm} mm, max {max_size_mm} mm")
    g = graph if graph is not None else build_face_graph(part, smooth_deg=smooth_deg)
    n = g.n_faces
    in_solid = g.solid >= 0  # free faces (construction surfaces, PMI) are never features
    blend = _blend_faces(g, blend_min_curvature) & in_solid
    solid_face = in_solid & ~blend
    sharp_or_smooth = g.edges[g.kind != CONCAVE] if len(g.edges) else g.edges
    region = _components(n, sharp_or_smooth, solid_face)

    base = np.zeros(n, bool)
    region_faces = [np.flatnonzero(region == r) for r in np.unique(region[region >= 0])]
    for s in np.unique(g.solid[in_solid]):
        own = np.flatnonzero((g.solid == s) & solid_face)
        if len(own):
            base[region == region[own[np.argmax(g.area[own])]]] = True  # argmax: first on ties
    for fs in region_faces:
        if not base[fs[0]] and group_extent(g, fs) > max_size_mm:
            base[fs] = True
    base |= _on_base_surface(g, base, solid_face & ~base, tol_mm=1e-3 * max(max_size_mm, 1.0))

    # blends: a blend touching a feature's own (non-blend) face belongs to that feature (foot fillets,
    # holes); a blend tangent to such a blend continues it (the fillets of one feature form a tangent
    # chain, e.g. round the end of a rib); every other blend is the body's own (internal fillets, bores,
    # the inner skin of a shell, which a hole meets at a sharp edge, not a tangent one)
    feature_side = solid_face & ~base
    e = g.edges
    touch = np.zeros(n, bool)
    for a, b in ((0, 1), (1, 0)):
        touch[e[feature_side[e[:, a]], b]] = True
    side = blend & touch
    sm = e[g.kind == SMOOTH]
    while True:
        grow = np.zeros(n, bool)
        for a, b in ((0, 1), (1, 0)):
            grow[sm[side[sm[:, a]], b]] = True
        grow &= blend & ~side
        if not grow.any():
            break
        side |= grow
    feature_side |= side
    base |= blend & ~side

    comp = _components(n, g.edges, feature_side & ~base)
    features: list[Feature] = []
    rejected: list[tuple[tuple[int, ...], float]] = []
    labels = [c for c in dict.fromkeys(comp.tolist()) if c >= 0]  # first-seen order = smallest face first
    for c in labels:
        fs = np.flatnonzero(comp == c)
        ext = group_extent(g, fs)
        nums = tuple(int(i) + 1 for i in fs)
        if min_size_mm <= ext <= max_size_mm:
            features.append(Feature(f"feature-{len(features) + 1}", nums, None))
        else:
            rejected.append((nums, ext))
    return ExtractionDetail(features, base, blend, region, rejected, g)


def extract_features(part: CadPart, *, min_size_mm: float = 3.0, max_size_mm: float = 150.0,
                     smooth_deg: float = 8.0, blend_min_curvature: float = 1e-3) -> list[Feature]:
    """Propose the protrusion features of ``part`` as face groups.

    Args:
        part: the part (``FaceN`` numbering of :class:`~ffc_cad.cad.reader.CadPart`).
        min_size_mm: smallest feature extent kept, mm (diameter of the group's boundary points).
        max_size_mm: largest feature extent kept, mm; wider face regions are taken as base body.
        smooth_deg: edges whose normals differ by less than this many degrees are tangent.
        blend_min_curvature: 1/mm; faces more concave than this (and concave-dominant) are blends/holes.

    Returns:
        features ``feature-1``, ``feature-2``, ... (faces as 1-based ``FaceN`` numbers, ascending; label
        None), numbered by their smallest face; no face is in two features; the same part always gives
        the same list.

    Raises:
        InputError: bad size bounds.
    """
    return extract_with_detail(part, min_size_mm=min_size_mm, max_size_mm=max_size_mm, smooth_deg=smooth_deg,
                               blend_min_curvature=blend_min_curvature).features
