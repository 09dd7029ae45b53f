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
4. *Base*: per solid, the region of largest area, plus every region wider than ``max_size_mm``,
   plus faces lying on the same analytic surface as a base face (the floor inside a ring is the base
   surface split by the ring, not part of the ring).
5. Blend-like faces touching a protrusion's own face belong to it (foot blends, holes), and so do
   blends tangent to those (a chain of fillets round the end of a rib); all other blends are the
   body's (internal fillets, bores, the inner skin of a shell).
6. Features: connected components (any edge) of the remaining faces, split where two protrusions
   run into each other (sharp concave edges from a protruding region to another region: a rib ending
   against a boss); pieces that stick out nowhere after the cut are merged back.
   A component is kept when its extent (the diameter of its boundary points, so independent of the
   part's orientation) lies in ``[min_size_mm, max_size_mm]``, when it sticks out (a convex edge or a
   convex face: a pocket floor or a blind hole has neither) and when its area is below that of the
   body (else it is the body, e.g. the inside of a moulded shell).

Everything is deterministic: faces are visited in ``FaceN`` order and features are numbered by their
smallest face.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial.distance import pdist

from ffc_cad.cad.adjacency import CONCAVE, CONVEX, SMOOTH, FaceGraph, build_face_graph
from ffc_cad.cad.reader import CadPart
from ffc_cad.errors import InputError
from ffc_cad.featuremap import Feature

__all__ = ["ExtractionDetail", "extract_features", "extract_with_detail", "group_extent", "SHARP_SPLIT_DEG",
           "SADDLE_CONVEX_RATIO"]

#: a concave edge between two protrusions is a junction to split at only when at least this sharp
#: (degrees between the normals); shallower creases (a lofted skin's section lines) are left alone
SHARP_SPLIT_DEG = 30.0
#: a saddle face counts as convex (so its group sticks out) when its convex curvature is at least this
#: fraction of its concave one: the skin of a bump near its foot, not a hole (no convex curvature) or a
#: blend round a boss (a weak convex curvature against a strong concave one)
SADDLE_CONVEX_RATIO = 0.5


@dataclass(frozen=True)
class ExtractionDetail:
    """What :func:`extract_with_detail` decided, for diagnostics and benchmarks (0-based face indices).

    Attributes:
        features: the extracted features.
        base: (n,) True for faces taken as the base body.
        blend: (n,) True for blend-like (concave-dominant) faces.
        region: (n,) region number of each non-blend face (-1 for blend faces).
        rejected: face groups dropped, as (1-based faces, extent in mm, reason): ``"size"`` (extent
            outside the bounds), ``"depression"`` (nothing convex: a pocket floor, a blind hole) or
            ``"body"`` (more area than the base it would stand on).
        graph: the face graph.
    """

    features: list[Feature]
    base: np.ndarray
    blend: np.ndarray
    region: np.ndarray
    rejected: list[tuple[tuple[int, ...], float, str]]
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
    # per column: unit directions to 1e-4, lengths (offset, axis point, radius) to tol_mm, side exactly
    tol = np.array([1e-4, 1e-4, 1e-4, tol_mm, tol_mm, tol_mm, tol_mm, 0.5])
    same &= (np.abs(kc[:, None, :] - kb[None, :, :]) < tol).all(axis=2)
    out[cp[same.any(axis=1)]] = True
    return out


def _sticks_out(graph: FaceGraph, faces: np.ndarray, min_curv: float, blend: np.ndarray,
                strict: bool = False) -> bool:
    """Whether a face group protrudes: a convex edge between two of its non-blend faces, or a convex face
    (convex, or a saddle whose convex curvature is at least ``SADDLE_CONVEX_RATIO`` of its concave one).

    A boss, rib, pad or dome always has one (the rim of its top, its dome); the floor of a pocket, a
    blind hole or a counterbore has none: its only convex edge is the rim of the hole in its floor, and
    that edge has a hole (a blend-like face) on one side. ``strict``: a convex face counts only through a
    tangent edge to another non-blend face of the group (a rounded top); a lone convex wall cut out
    between two junctions is not a protrusion of its own.
    """
    inside = np.zeros(graph.n_faces, bool)
    inside[faces] = True
    inside &= ~blend
    e = graph.edges
    if len(e) and (inside[e[:, 0]] & inside[e[:, 1]] & (graph.kind == CONVEX)).any():
        return True
    kmin, kmax = graph.curvature[:, 0], graph.curvature[:, 1]
    convex_face = (kmax > min_curv) & (kmax >= -SADDLE_CONVEX_RATIO * kmin)
    if strict:
        # a rounded top: a tangent edge inside the group onto a convex face (a boss top and its round)
        if not len(e):
            return False
        a, b = e[:, 0], e[:, 1]
        rounded = inside[a] & inside[b] & (graph.kind == SMOOTH) & (convex_face[a] | convex_face[b])
        return bool(rounded.any())
    return bool(convex_face[faces].any())


def _split_touching(graph: FaceGraph, keep: np.ndarray, region: np.ndarray, protruding: np.ndarray,
                    blend: np.ndarray, min_curv: float) -> np.ndarray:
    """Feature components of the ``keep`` faces, split where two protrusions run into each other.

    Where one protrusion meets another (a rib ending against a boss wall), their faces meet along SHARP
    CONCAVE edges; within one protrusion, a protruding region meets its own blends tangentially or at
    convex edges. So every sharp concave edge from a protruding region to a face of another region is
    cut. Pieces without a convex edge of their own (the floor of a slot cut off from its walls, a lone
    post wall between two junctions) are merged back into the neighbouring piece they share most cut
    edges with (lowest label on a tie).

    Args:
        graph: the face graph.
        keep: faces to group.
        region: region number per face (-1 for blends).
        protruding: faces of regions that stick out on their own.
        blend: blend-like faces.
        min_curv: curvature threshold of :func:`_sticks_out`.

    Returns:
        (n,) component label per face, -1 outside ``keep``.
    """
    n, e = graph.n_faces, graph.edges
    a, b = e[:, 0], e[:, 1]
    sharp_concave = (graph.kind == CONCAVE) & (graph.angle >= SHARP_SPLIT_DEG)
    cut = sharp_concave & (protruding[a] | protruding[b]) & ((region[a] != region[b]) | (region[a] < 0))
    cut &= keep[a] & keep[b]
    whole = _components(n, e, keep)
    if not cut.any():
        return whole
    piece = _components(n, e[~cut], keep)
    labels = [c for c in dict.fromkeys(piece.tolist()) if c >= 0]
    solid_piece = {c: _sticks_out(graph, np.flatnonzero(piece == c), min_curv, blend, strict=True) for c in labels}
    # a component splits only into two or more protrusions; otherwise it stays whole
    n_solid: dict[int, int] = {}
    for c in labels:
        w = int(whole[np.flatnonzero(piece == c)[0]])
        n_solid[w] = n_solid.get(w, 0) + int(solid_piece[c])
    unsplit = set()
    for c in labels:
        w = int(whole[np.flatnonzero(piece == c)[0]])
        if n_solid[w] < 2:
            solid_piece[c] = False
            unsplit.add(c)
    parent = {c: c for c in labels}
    ce = e[cut]
    for c in labels:
        if solid_piece[c]:
            continue
        counts: dict[int, int] = {}
        for x, y in ce:
            px, py = piece[x], piece[y]
            if px == c and py != c and solid_piece[py]:
                counts[py] = counts.get(py, 0) + 1
            elif py == c and px != c and solid_piece[px]:
                counts[px] = counts.get(px, 0) + 1
        if counts:
            parent[c] = min(counts, key=lambda k: (-counts[k], k))
    out = piece.copy()
    for c, p in parent.items():
        mask = piece == c
        # a component left whole gets one label, n + its component label: distinct from piece labels
        out[mask] = n + int(whole[np.flatnonzero(mask)[0]]) if c in unsplit else p
    out[~keep] = -1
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
        graph: a face graph already built for ``part`` (built when None; ``smooth_deg`` then has no effect).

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
    # the body is the region of largest AREA (not the one holding the largest face: on a shell or a
    # housing the largest single face may be a small flange while the body is many mid-sized faces)
    region_area = np.array([g.area[fs].sum() for fs in region_faces])
    region_solid = np.array([g.solid[fs[0]] for fs in region_faces], dtype=int)
    for s in np.unique(region_solid):
        cand = np.flatnonzero(region_solid == s)
        base[region_faces[cand[np.argmax(region_area[cand])]]] = True  # argmax: first on ties
    for fs in region_faces:
        if not base[fs[0]] and group_extent(g, fs) > max_size_mm:
            base[fs] = True
    base |= _on_base_surface(g, base, solid_face & ~base, tol_mm=0.01)  # CAD precision, not feature size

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

    # split where two protrusions run into each other (a rib ending against a boss): see _split_touching
    protruding = np.zeros(n, bool)
    for fs in region_faces:
        if not base[fs[0]] and _sticks_out(g, fs, blend_min_curvature, blend):
            protruding[fs] = True
    comp = _split_touching(g, feature_side & ~base, region, protruding, blend, blend_min_curvature)
    features: list[Feature] = []
    rejected: list[tuple[tuple[int, ...], float, str]] = []
    labels = [c for c in dict.fromkeys(comp.tolist()) if c >= 0]  # first-seen order = smallest face first
    base_area = {int(s): float(g.area[base & (g.solid == s)].sum()) for s in np.unique(g.solid[in_solid])}
    for c in labels:
        fs = np.flatnonzero(comp == c)
        ext = group_extent(g, fs)
        nums = tuple(int(i) + 1 for i in fs)
        reason = None
        if not min_size_mm <= ext <= max_size_mm:
            reason = "size"
        elif not _sticks_out(g, fs, blend_min_curvature, blend):
            reason = "depression"  # a pocket floor, a blind hole: nothing convex, so nothing protrudes
        elif g.area[fs].sum() >= base_area.get(int(g.solid[fs[0]]), 0.0):
            reason = "body"  # larger than the body it would stand on: the body is what is left
        if reason is None:
            features.append(Feature(f"feature-{len(features) + 1}", nums, None))
        else:
            rejected.append((nums, ext, reason))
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
