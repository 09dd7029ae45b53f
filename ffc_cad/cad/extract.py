"""Automatic extraction of protrusion features (bosses, ribs, pads, lugs, domes...) as face groups.

A human labels a protrusion with ALL its faces (walls, top, hole, its own fillets and the blend at its
foot) and never the base surface it stands on. The method reproduces that from the B-rep topology and
geometry; every setting is a field of :class:`ExtractParams` (named in brackets below).

1. Face graph (:mod:`ffc_cad.cad.adjacency`): shared edges CONVEX / CONCAVE / SMOOTH (normals closer
   than [smooth_deg]), signed principal curvatures, analytic surface keys (plane, cylinder, cone,
   sphere, torus: axis, radius, side).
2. *Blends*: concave-dominant faces (more concave than [blend_min_curvature]) whose curvature turns
   the normal by at least [blend_min_turn_deg] across the face (curvature x extent): fillets, holes,
   bores; not the gently curved floor of a moulded shell. Saddle patches tangent to a blend are blend
   corners. Blends separate a protrusion from its base without a sharp edge, so they are set aside.
3. *Regions*: connected components of the other faces over convex and tangent edges, except a seam
   between two faces of one plane (a lug fused flush with a wall keeps that seam). A protrusion meets
   its base along a concave loop, so it never shares a region with it.
   3b. *Thin walls*: in a fully blended casting a rib's top rounds run tangentially into the flange or
   the boss it ends against, so the rib would share their region. Two opposite planar faces (outward
   normals antiparallel, the material between them) closer than [rib_max_thickness_ratio] of the
   smaller one's extent, whose outlines overlap across the wall and which both stand on one floor (a
   face, or one analytic surface split by the rib, met at a concave edge or through a foot blend from
   each wall; a housing wall meets its floor from the inside only), are the walls of a rib. The rib is
   them and the faces connected to them that lie within the slab between their planes (top, rounds,
   end); narrower than [body_extent_fraction] of its solid (a plate or a flange is a slab as wide as its
   part), and the walls must be joined within the slab and own their sharp rims (a wall pair whose top
   runs on beyond the slab is one stretch of a kinked rib, not a rib). It is cut out of its region and
   owns the blends along its foot before any other region.
4. *Body*: the regions holding more than [body_area_fraction] of their solid's area (or wider than
   [max_size_mm], when set), plus faces on the same analytic surface as a body face unless their
   region protrudes (the floor inside a ring is the body split by the ring); a solid without such a
   region starts from the region that touches most others (the shell that carries the features, not
   the largest region: a fully blended bracket's hub outweighs each sector of its plate), then the
   largest. A surface model (no solid) is handled per shell, as a solid would be.
5. Blends touching a feature's face across a tangent or convex edge are feature blends (feet, holes;
   a curved surface met at a sharp concave edge is what the feature stands on), and so are tangent
   chains of them and the rest of a hole they open: concave cylinders and cones on one axis met at any
   edge, going in narrower or closing on the axis (a tapped hole's countersink, wall and drill point; a
   bore as wide beyond, such as a funnel's skin, is not the hole's). A blend between two protrusions
   belongs to the narrower one (smaller extent: a boss's foot blend on a pad is the boss's, a port's foot blend on the wide plate under it the port's; a region that sticks out nowhere, such as the floor of a blind hole, owns a
   blend only when no protruding region touches it) and joins only its owner. A blend touching a
   region keeps that owner; only blends touching none inherit one along a tangent chain (in a fully
   blended casting every blend is tangent to another) or from the mouth of their hole in. All other blends are the body's.
6. *Features*: connected components of the remaining faces, split where two protrusions run into each
   other (concave edges sharper than [sharp_split_deg] between protruding regions; pieces that stick
   out nowhere are merged back), and joined again where the split cut one feature apart: a
   protrusion touching nothing but another one and rising above the face it stands on by at most
   [terrace_max_height_ratio] of its extent is a step of it (a stepped pad; merged from the top down);
   one touching one other protrusion (and maybe the body), meeting it other than through a hole, and
   sharing the axis of its convex cylinder or cone side is a step of it too (a stepped boss; the coaxial
   pieces of a turned body, joined, are then dropped as the body they are; pads on the two sides of a
   wall that one bore goes through are not steps of each other);
   one touching only a boss and the body, within [boss_reach_other] radii of the boss's axis, whose
   height falls away from the axis (outer third at most [gusset_max_end_height] of its height) is a
   gusset of the boss (a rib running into a boss keeps its height and stays a feature); touching
   protrusions that one pin bore runs across are one feature (the lugs and hub of a hinge, a clevis: a
   hole of one meets a face of the other that is normal to its axis, the hole going on, or its mouth's
   round or chamfer), when the bore runs along the body they stand on (within [pin_along_body_deg] of
   its surface; a bore into the body leaves the pads it goes through apart). A component
   is kept when its extent (diameter of its boundary points: orientation-free) lies in [min_size_mm, max_size_mm] (the lower bound scaled by the part's extent
   over [small_part_mm] on a smaller part: a file whose unit was lost) and its area is at least
   [min_area_factor] squares of [min_size_mm] (not a corner sliver), when it sticks out (a convex
   edge, or a convex face: a saddle counts when its convex curvature is [saddle_convex_ratio] of its
   concave one; a pocket floor or a blind hole has neither) and when it is smaller than the body.
   *Peeling*:
   a component of several regions that holds more than [body_area_fraction] of its solid's area or
   spans more than [body_extent_fraction] of its extent is the body of a shell cut into regions by
   concave edges: the region touching most others joins the body and rules 5-6 are redone.
7. *Axial bosses*, among the faces left in the body (bosses against walls, at the junction of walls,
   merged into a shell's skin, the eyes of forged levers): a convex cylinder or cone face seeds a boss,
   smallest radius first; it grows over faces within [boss_reach] radii of its axis that are on the axis
   (split sides, rounds, bores, tops normal to the axis that the side lies below, hole floors; its
   surfaces of revolution beside it along the axis even where a flush flange top cuts them apart round
   the axis; the coaxial foot fillets that a rib running into it holds, across a tangent edge, but not
   those of a feature with a convex side of its own on that axis: a spout on a collar keeps its foot
   fillet and the round of its bore's mouth), or tangent or blend faces within [boss_reach_other] radii
   (the flats that run it into a wall, its foot blends), never beyond one of its tops. It is a boss when
   cored (a hole parallel to the axis whose pieces go at least [boss_min_sweep_deg] round it: not the
   quarter inner skin of a shell's rounded corner) or when its convex sides go that far round, when it
   has a top (a convex rim or a round) and a foot (a concave edge out of it, or a concave fillet that is
   not its own bore: a plate's rounded corner round a screw hole has only the hole and its rim rounds,
   and stands on nothing), and when it is within the size bounds, smaller than the body left without it
   (not bounded by [body_area_fraction]: the hub of a crank arm holds a third of it; a cored boss at
   most [eye_max_extent_fraction] of its solid's extent wide may outweigh it: a link rod's eye and its
   slender arm) and narrower than [body_extent_fraction] of its solid (a funnel is a skin of revolution,
   not a boss). Bosses that share a top merge (a lug with two eyes). Coaxiality uses [axis_tol_mm] (CAD
   precision).

Cost: the graph is built once (a few OCCT evaluations per face and edge); the rules are sparse-graph
components (SciPy) and array operations over faces and edges; peeling repeats them at most once per
region and the axial growth visits each face's neighbours once per seed, seeds being the convex
cylinders and cones. Parts of 500 faces take a few seconds (docs/benchmarks/extraction.md).

Everything is deterministic: faces are visited in ``FaceN`` order and features are numbered by their
smallest face.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial.distance import pdist

from ffc_cad.cad.adjacency import CONCAVE, CONVEX, SMOOTH, FaceGraph, build_face_graph
from ffc_cad.cad.reader import CadPart
from ffc_cad.errors import InputError
from ffc_cad.featuremap import Feature

__all__ = ["ExtractParams", "ExtractionDetail", "extract_features", "extract_with_detail", "face_extents",
           "group_extent", "SHARP_SPLIT_DEG", "SADDLE_CONVEX_RATIO"]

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


def _solid_extents(g: FaceGraph) -> dict[int, float]:
    """Extent (:func:`group_extent`) of every solid (or shell of a surface model) by its index."""
    return {int(s): group_extent(g, np.flatnonzero(g.solid == s)) for s in np.unique(g.solid[g.solid >= 0])}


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


def _blend_faces(graph: FaceGraph, min_curv: float, extent: np.ndarray, min_turn_deg: float,
                 saddle_ratio: float = SADDLE_CONVEX_RATIO) -> np.ndarray:
    """Faces whose concave curvature dominates (blends, holes, bores), and saddle patches tangent to them.

    A saddle patch (one concave, one convex direction) tangent to a blend is a blend corner: where a
    foot fillet turns round the end of a rib. Left out, it would weld the rib to its base region.
    """
    kmin, kmax = graph.curvature[:, 0], graph.curvature[:, 1]
    turns = -kmin * extent >= np.radians(min_turn_deg)
    blend = (kmin < -min_curv) & (-kmin > np.abs(kmax)) & turns
    saddle = (kmin < -min_curv) & turns & ~blend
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


def _split_surfaces(graph: FaceGraph, region: np.ndarray, cand: np.ndarray, tol_mm: float) -> list[list[int]]:
    """Sets of two or more regions (of ``cand`` faces) with faces on one analytic surface (same kind,
    side and solid; directions to 1e-4, lengths to ``tol_mm``), as region numbers.

    Surfaces are matched by their rounded keys (one sort, not a comparison of every pair of faces), so
    the cost stays near-linear in the number of faces.
    """
    key = graph.geometry
    idx = np.flatnonzero(cand & ~np.isnan(key[:, 0]) & (region >= 0))
    if len(idx) < 2:
        return []
    kinds = {k: i for i, k in enumerate(sorted(set(graph.surface)))}
    scale = np.array([1e4, 1e4, 1e4, 1 / tol_mm, 1 / tol_mm, 1 / tol_mm, 1 / tol_mm, 1.0])
    rows = np.column_stack([np.round(key[idx] * scale), [kinds[graph.surface[i]] for i in idx], graph.solid[idx]])
    _, surf = np.unique(rows, axis=0, return_inverse=True)
    surf = surf.ravel()
    # regions joined by a shared surface: components of the bipartite graph region - surface
    ids, reg = np.unique(region[idx], return_inverse=True)
    reg = reg.ravel()
    n_r = len(ids)
    adj = coo_matrix((np.ones(len(idx)), (reg, n_r + surf)), shape=(n_r + surf.max() + 1,) * 2)
    _, lab = connected_components(adj, directed=False)
    out = []
    for c in np.unique(lab[:n_r]):
        members = ids[lab[:n_r] == c]
        if len(members) > 1:
            out.append([int(r) for r in members])
    return out

def _sticks_out(graph: FaceGraph, faces: np.ndarray, min_curv: float, blend: np.ndarray,
                strict: bool = False, ratio: float = SADDLE_CONVEX_RATIO) -> bool:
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
    convex_face = (kmax > min_curv) & (kmax >= -ratio * kmin)
    if strict:
        # a rounded top: a tangent edge inside the group onto a convex face (a boss top and its round)
        if not len(e):
            return False
        a, b = e[:, 0], e[:, 1]
        rounded = inside[a] & inside[b] & (graph.kind == SMOOTH) & (convex_face[a] | convex_face[b])
        return bool(rounded.any())
    return bool(convex_face[faces].any())


def _split_touching(graph: FaceGraph, keep: np.ndarray, region: np.ndarray, protruding: np.ndarray,
                    blend: np.ndarray, p: "ExtractParams", linkable: np.ndarray | None = None,
                    body: np.ndarray | None = None) -> np.ndarray:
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
        p: the settings (``sharp_split_deg``, and the thresholds of :func:`_sticks_out`).
        linkable: (m,) edges that may join two faces into one feature (all when None).
        body: (n,) the body's faces, which pieces pierced by one pin bore stand on
            (:func:`_merge_shared_bores`; not merged when None).

    Returns:
        (n,) component label per face, -1 outside ``keep``.
    """
    n, e = graph.n_faces, graph.edges
    a, b = e[:, 0], e[:, 1]
    sharp_concave = (graph.kind == CONCAVE) & (graph.angle >= p.sharp_split_deg)
    cut = sharp_concave & (protruding[a] | protruding[b]) & ((region[a] != region[b]) | (region[a] < 0))
    link = np.ones(len(e), bool) if linkable is None else linkable
    cut &= keep[a] & keep[b] & link
    whole = _components(n, e[link], keep)
    if not cut.any():
        return _merge_shared_bores(graph, whole, body, p)
    piece = _components(n, e[link & ~cut], keep)
    labels = [c for c in dict.fromkeys(piece.tolist()) if c >= 0]
    solid_piece = {c: _sticks_out(graph, np.flatnonzero(piece == c), p.blend_min_curvature, blend, strict=True,
                                  ratio=p.saddle_convex_ratio) for c in labels}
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
    for c, q in parent.items():
        mask = piece == c
        # a component left whole gets one label, n + its component label: distinct from piece labels
        out[mask] = n + int(whole[np.flatnonzero(mask)[0]]) if c in unsplit else q
    out[~keep] = -1
    return _merge_shared_bores(graph, _merge_terraces_and_braces(graph, out, p), body, p)


def _piece_contacts(graph: FaceGraph, label: np.ndarray) -> dict[int, set[int]]:
    """Per label (>= 0), the labels its faces meet across an edge (-1: a face outside every piece)."""
    e = graph.edges
    la, lb = label[e[:, 0]], label[e[:, 1]]
    out: dict[int, set[int]] = {int(c): set() for c in np.unique(label[label >= 0])}
    for x, y in zip(la[la != lb].tolist(), lb[la != lb].tolist()):
        if x >= 0:
            out[x].add(y)
        if y >= 0:
            out[y].add(x)
    return out


def _faces_meeting(graph: FaceGraph, group: np.ndarray, other: np.ndarray, concave_only: bool = False) -> np.ndarray:
    """The faces of ``group`` that share an edge (a concave one when ``concave_only``) with a face of ``other``."""
    e = graph.edges
    in_g = np.zeros(graph.n_faces, bool)
    in_g[group] = True
    in_o = np.zeros(graph.n_faces, bool)
    in_o[other] = True
    at = (in_g[e[:, 0]] & in_o[e[:, 1]]) | (in_o[e[:, 0]] & in_g[e[:, 1]])
    if concave_only:
        at &= graph.kind == CONCAVE
    return np.unique(np.where(in_g[e[at, 0]], e[at, 0], e[at, 1]))


def _terrace_of(graph: FaceGraph, up: np.ndarray, low: np.ndarray, p: "ExtractParams") -> bool:
    """Whether protrusion ``up`` (faces) is a low step standing on protrusion ``low`` (a stepped pad).

    ``up`` stands on a planar face of ``low`` (met at a concave edge) and rises above that plane by at
    most [terrace_max_height_ratio] of its own extent.
    """
    floor = _faces_meeting(graph, low, up, concave_only=True)
    floor = floor[~np.isnan(graph.plane[floor, 0])]
    if not len(floor):
        return False
    f = int(floor[np.argmax(graph.area[floor])])
    pts = np.vstack([graph.points[i] for i in up if len(graph.points[i])])
    h = float((pts @ graph.plane[f, :3]).max() - graph.plane[f, 3])
    return 0 < h <= p.terrace_max_height_ratio * group_extent(graph, up)


def _hole_faces(graph: FaceGraph) -> np.ndarray:
    """(n,) faces that are holes or pieces of one: concave cylinders and cones (analytic, inside side)."""
    return np.isin(np.array(graph.surface), ("cylinder", "cone")) & (np.nan_to_num(graph.geometry[:, 7]) < 0)


def _coaxial_step_of(graph: FaceGraph, up: np.ndarray, low: np.ndarray, p: "ExtractParams") -> bool:
    """Whether protrusion ``up`` (faces) is the upper step of a stepped boss ``low``: both hold a convex
    cylinder or cone side, on one axis (to [axis_tol_mm]), and they meet other than through a hole."""
    key = graph.geometry

    def axes(fs: np.ndarray) -> np.ndarray:
        return np.array([key[i, :6] for i in fs if graph.surface[i] in ("cylinder", "cone") and key[i, 7] > 0
                         and not np.isnan(key[i, 0])]).reshape(-1, 6)

    a, b = axes(up), axes(low)
    if not len(a) or not len(b):
        return False
    # one stands on the other: they meet other than through a hole (a bore through a wall touches the
    # pads on its two sides, which are not steps of each other)
    hole = _hole_faces(graph)
    e = graph.edges
    in_u, in_l = np.zeros(graph.n_faces, bool), np.zeros(graph.n_faces, bool)
    in_u[up], in_l[low] = True, True
    meet = (in_u[e[:, 0]] & in_l[e[:, 1]]) | (in_l[e[:, 0]] & in_u[e[:, 1]])
    if not (meet & ~hole[e[:, 0]] & ~hole[e[:, 1]]).any():
        return False
    par = np.abs(a[:, None, :3] * b[None, :, :3]).sum(axis=2) > 1 - 1e-4
    near = np.linalg.norm(a[:, None, 3:] - b[None, :, 3:], axis=2) < p.axis_tol_mm
    return bool((par & near).any())


def _pin_bore(graph: FaceGraph, one: np.ndarray, other: np.ndarray, body: np.ndarray, p: "ExtractParams") -> bool:
    """Whether one pin bore runs across protrusions ``one`` and ``other`` (faces).

    A hole of one (a concave cylinder or cone) meets a face of the other that is the plane it opens in
    (normal to its axis), the hole going on (a concave cylinder or cone on its axis line, to
    [axis_tol_mm]) or the round or chamfer of its mouth (a convex face of revolution on it; a concave
    torus there is a foot fillet wrapped round it); and the axis runs along the body: within
    [pin_along_body_deg] of the surface of every body face (``body``, (n,) bool) that either stands on
    (a plane's normal, or radial on a cylinder or cone, under the pieces). The lugs and hub of a hinge
    or a clevis stand side by side on a wall, pierced by one pin; pads on the two sides of a wall that
    one bore goes through stand across it, and stay two features.
    """
    key, surf, e = graph.geometry, graph.surface, graph.edges
    both = np.concatenate([one, other])
    feet = _faces_meeting(graph, np.flatnonzero(body), both)
    centre = np.vstack([graph.points[i] for i in both if len(graph.points[i])]).mean(axis=0)
    normals = []
    for f in feet:  # the body's normal under the pieces: a plane's, or radial on a cylinder or cone
        if not np.isnan(graph.plane[f, 0]):
            normals.append(graph.plane[f, :3])
        elif surf[f] in ("cylinder", "cone") and not np.isnan(key[f, 0]):
            r = centre - key[f, 3:6]
            r = r - (r @ key[f, :3]) * key[f, :3]
            if np.linalg.norm(r) > 0:
                normals.append(r / np.linalg.norm(r))
    if not normals:
        return False
    normals = np.array(normals)
    hole = _hole_faces(graph)
    for a, b in ((one, other), (other, one)):
        in_b = np.zeros(graph.n_faces, bool)
        in_b[b] = True
        for h in a:
            if not hole[h]:
                continue
            if np.abs(normals @ key[h, :3]).max() > np.sin(np.radians(p.pin_along_body_deg)):
                continue
            nb = np.unique(np.concatenate([e[e[:, 0] == h, 1], e[e[:, 1] == h, 0]]))
            for i in nb[in_b[nb]]:
                if np.isnan(key[i, 0]):
                    continue
                par = surf[i] == "sphere" or abs(float(key[i, :3] @ key[h, :3])) > 1 - 1e-4
                if surf[i] == "plane":  # the face the hole opens in, normal to its axis
                    if par:
                        return True
                    continue
                if not (surf[i] in ("cylinder", "cone") or (surf[i] in ("torus", "sphere") and key[i, 7] > 0)):
                    continue
                near = _axis_distance(key[i, 3:6][None], key[h, :3], key[h, 3:6])[0] < p.axis_tol_mm
                if par and near:
                    return True
    return False


def _merge_shared_bores(graph: FaceGraph, label: np.ndarray, body: np.ndarray | None,
                        p: "ExtractParams") -> np.ndarray:
    """Joins touching protrusions that one pin bore runs across (:func:`_pin_bore`): the lugs and hub
    of a hinge, a clevis. The bore (a blend) belongs to one of them only, so blend ownership and the
    junction split leave them apart.

    Args:
        graph: the face graph.
        label: (n,) feature component per face, -1 outside.
        body: (n,) the body's faces (nothing is merged when None).
        p: the settings.

    Returns:
        (n,) the labels after merging.
    """
    out = label.copy()
    if body is None:
        return out
    while True:
        contacts = _piece_contacts(graph, out)
        pair = next(((c, q) for c in sorted(contacts) for q in sorted(contacts[c] - {-1}) if q > c
                     and _pin_bore(graph, np.flatnonzero(out == c), np.flatnonzero(out == q), body, p)), None)
        if pair is None:
            return out
        out[out == pair[1]] = pair[0]


def _brace_of(graph: FaceGraph, web: np.ndarray, boss: np.ndarray, p: "ExtractParams") -> bool:
    """Whether protrusion ``web`` (faces) is a gusset of protrusion ``boss``: it runs into a convex
    cylinder or cone side of ``boss``, lies within [boss_reach_other] of that side's radius of its axis,
    and its height falls away from the axis (a triangular web: its outer third no higher than
    [gusset_max_end_height] of its height; a rib running into the boss keeps its height).
    """
    key = graph.geometry
    sides = [int(i) for i in _faces_meeting(graph, boss, web) if graph.surface[i] in ("cylinder", "cone") and key[i, 7] > 0
             and len(graph.points[i])]
    if not sides:
        return False
    s = max(sides, key=lambda i: (graph.area[i], -i))
    axis, origin = key[s, :3], key[s, 3:6]
    r = float(_axis_distance(graph.points[s], axis, origin).max())
    wp = np.vstack([graph.points[i] for i in web if len(graph.points[i])])
    bp = np.vstack([graph.points[i] for i in boss if len(graph.points[i])])
    rad = _axis_distance(wp, axis, origin)
    if r <= 0 or rad.max() > p.boss_reach_other * r:
        return False
    hw, hb = wp @ axis, bp @ axis
    # "up" is the way the boss rises past the web: they share the floor at the other end
    if abs(hw.min() - hb.min()) > abs(hw.max() - hb.max()):
        hw, hb = -hw, -hb
    hw = hw - hw.min()
    top = hw.max()
    if top <= 0 or top > hb.max() - hw.min() - hb.min() + p.axis_tol_mm:  # no higher than the boss
        return False
    outer = rad >= rad.min() + (2.0 / 3.0) * (rad.max() - rad.min())
    return bool(hw[outer].max() <= p.gusset_max_end_height * top)


def _merge_terraces_and_braces(graph: FaceGraph, label: np.ndarray, p: "ExtractParams") -> np.ndarray:
    """Joins a protrusion to the one it belongs to, where the split at sharp concave junctions
    (:func:`_split_touching`) cut one feature apart.

    * A *terrace*: a protrusion that touches nothing but one other protrusion and stands on it as a low
      step (:func:`_terrace_of`) is that protrusion's step (a stepped pad, a seat on a pad). Merged from
      the top down, so that a stack of steps becomes one feature.
    * A *stepped boss*: a protrusion that touches one other one (and maybe the body: a step whose
      foot fillet reaches the body) and shares the axis of its convex cylinder or cone side with it
      (:func:`_coaxial_step_of`) is the upper step of that boss.
    * A *brace*: a protrusion that touches only one other protrusion and the body, and is a gusset of
      it (:func:`_brace_of`), is part of that boss (a gusseted screw boss is one feature; a rib running
      into a boss keeps its height, reaches further and stays a feature of its own).

    Args:
        graph: the face graph.
        label: (n,) feature component per face, -1 outside.
        p: the settings.

    Returns:
        (n,) the labels after merging.
    """
    out = label.copy()
    while True:
        contacts = _piece_contacts(graph, out)
        merged = False
        for c in sorted(contacts):
            others = contacts[c] - {-1}
            if len(others) != 1:
                continue
            (q,) = others
            fc, fq = np.flatnonzero(out == c), np.flatnonzero(out == q)
            if (-1 not in contacts[c] and _terrace_of(graph, fc, fq, p)) or _coaxial_step_of(graph, fc, fq, p) \
                    or _brace_of(graph, fc, fq, p):
                out[fc] = q
                merged = True
                break
        if not merged:
            return out


@dataclass(frozen=True)
class ExtractParams:
    """Settings of the extraction rules (see the module docstring for what each rule does).

    They live here, not in :class:`ffc_cad.params.Params`: extraction runs before the descriptors and no
    model depends on them (a model file stores ``Params``; the same model is applied to hand-picked and
    to extracted features alike).

    Attributes:
        min_size_mm: smallest feature extent kept (smaller groups are chamfer slivers and the like).
        min_area_factor: ... and a feature holds at least this many ``min_size_mm`` squares of surface
            (two narrow faces at a corner are a sliver, too small to describe or mesh as a feature).
        small_part_mm: on a part narrower than this (mm), ``min_size_mm`` shrinks in proportion to the
            part's extent: a part far below the CAD scale the bound is set for (a file whose unit was lost).
        max_size_mm: largest feature extent kept, mm; wider regions are base body. None (default): no
            absolute bound (a casting's boss may be 200 mm tall); ``body_area_fraction`` decides.
        body_area_fraction: a region holding more than this fraction of its solid's area is body.
        body_extent_fraction: a group of several regions nearly as wide as its solid (more than this
            fraction of the solid's extent) is the body of a shell, not a feature: it is peeled (rule 6).
        smooth_deg: normals closer than this make an edge SMOOTH (tangent).
        blend_min_curvature: 1/mm; a face is blend-like only when more concave than this ...
        blend_min_turn_deg: ... and when its concave curvature turns its normal by at least this much
            across the face (curvature x extent): a fillet or a hole turns by tens of degrees, the gently
            curved floor of a moulded shell by a few.
        sharp_split_deg: a concave edge between two protrusions is a junction to split at only when at
            least this sharp; shallower creases (a lofted skin's section lines) are left alone.
        saddle_convex_ratio: a saddle face counts as convex when its convex curvature is at least this
            fraction of its concave one (the skin of a bump near its foot, not a hole or a foot blend).
        boss_reach: an axial boss (rule 7) holds only faces within ``boss_reach`` times its outer radius
            of its axis.
        boss_reach_other: ... and faces not on its axis (the flats that run it into a wall, its blends)
            within this many radii.
        boss_min_sweep_deg: ... and its convex side faces must go at least this far round the axis (a
            boss standing against a wall is still more than half round; a convex fillet is a quarter).
        rib_max_thickness_ratio: two opposite planar faces are the walls of a rib (rule 3b) when their
            distance is at most this fraction of the smaller one's extent.
        terrace_max_height_ratio: a protrusion standing only on another one is a step of it (a stepped
            pad) when it rises above the face it stands on by at most this fraction of its own extent.
        gusset_max_end_height: a protrusion running into a boss's side within ``boss_reach_other`` radii
            of its axis is a gusset of the boss when its outer third is no higher than this fraction of
            its height (a triangular web; a rib keeps its height).
        eye_max_extent_fraction: an axial boss must hold less area than the body left without it,
            unless it is cored and at most this fraction of its solid's extent wide (the eyes of a link rod
            outweigh its slender arm).
        pin_along_body_deg: touching protrusions that one pin bore runs across are one feature (a hinge)
            when the bore's axis is within this angle of the surface of the body they stand on (a drafted
            or curved wall); a bore into the body (more steeply) leaves the pads it goes through apart.
        axis_tol_mm: coaxiality tolerance (CAD precision, not a feature size).
    """

    min_size_mm: float = 3.0
    min_area_factor: float = 2.0
    small_part_mm: float = 30.0
    max_size_mm: float | None = None
    body_area_fraction: float = 0.3
    body_extent_fraction: float = 0.8
    smooth_deg: float = 8.0
    blend_min_curvature: float = 1e-3
    blend_min_turn_deg: float = 15.0
    sharp_split_deg: float = SHARP_SPLIT_DEG
    saddle_convex_ratio: float = SADDLE_CONVEX_RATIO
    boss_reach: float = 4.0
    boss_reach_other: float = 3.0
    boss_min_sweep_deg: float = 150.0
    rib_max_thickness_ratio: float = 0.1
    terrace_max_height_ratio: float = 0.5
    gusset_max_end_height: float = 0.6
    eye_max_extent_fraction: float = 0.5
    pin_along_body_deg: float = 15.0
    axis_tol_mm: float = 0.05

    def check(self) -> None:
        """Raises InputError for impossible values."""
        mx = self.max_size_mm if self.max_size_mm is not None else np.inf
        if not (self.min_size_mm >= 0 and mx > 0 and self.min_size_mm <= mx):
            raise InputError(f"bad feature size bounds: min {self.min_size_mm} mm, max {self.max_size_mm} mm")
        if not 0 < self.body_area_fraction <= 1:
            raise InputError(f"bad body_area_fraction {self.body_area_fraction} (expected 0 < f <= 1)")


def face_extents(graph: FaceGraph) -> np.ndarray:
    """(n,) extent (mm) of each face: the diameter of its boundary points."""
    return np.array([group_extent(graph, [i]) for i in range(graph.n_faces)])


def _axis_distance(points: np.ndarray, axis: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """(k,) distance of ``points`` (k, 3) from the line through ``origin`` along unit ``axis``."""
    r = points - origin
    return np.linalg.norm(r - np.outer(r @ axis, axis), axis=1)


def _coaxial(graph: FaceGraph, cand: np.ndarray, axis: np.ndarray, origin: np.ndarray, tol: float) -> np.ndarray:
    """(n,) faces on a surface of revolution about the line (``origin``, ``axis``), or planes normal to it."""
    key = graph.geometry
    out = np.zeros(graph.n_faces, bool)
    rev = np.array([s in ("cylinder", "cone", "torus", "sphere") for s in graph.surface]) & cand
    plane = np.array([s == "plane" for s in graph.surface]) & cand
    ok = ~np.isnan(key[:, 0])
    d = key[:, :3]
    par = np.abs(d @ axis) > 1 - 1e-4
    sph = np.array([s == "sphere" for s in graph.surface])
    loc = key[:, 3:6]
    on_line = np.zeros(graph.n_faces, bool)
    on_line[ok] = _axis_distance(np.nan_to_num(loc[ok]), axis, origin) < tol
    out |= rev & ok & on_line & (par | sph)
    out |= plane & ok & par
    return out


def _axial_bosses(g: FaceGraph, free: np.ndarray, blend: np.ndarray, p: ExtractParams,
                  base: np.ndarray, held: np.ndarray | None = None,
                  solid_ext: dict[int, float] | None = None) -> list[np.ndarray]:
    """Rule 7: bosses found from their axis among faces the region rules left in the body.

    A seed is a convex (outward) cylinder or cone face. The boss is grown from it over shared edges: a
    neighbour joins when all its boundary points lie within ``boss_reach`` x the seed's outer radius of the
    axis, and it is coaxial (a split side, a bore, a round, a top or a hole floor normal to the axis), a
    tangent continuation (the flats that run a boss into a wall) or a blend. The base round a boss,
    the wall behind it and the floor it stands on reach further and stop the growth. A group is a boss
    when it is cored (a hole parallel to the axis) or its convex sides go at least ``boss_min_sweep_deg``
    round the axis (a convex fillet does not), it has a top (a convex rim between two of its own faces,
    or a round: a tangent edge onto a convex face) and it meets the rest at a concave edge or through a
    blend (it stands on something). A boss whose top is already another boss's (the second eye of a
    lug, a plate round two holes) is merged with it. Like every feature, it must be smaller (in area) than
    the body left without it, its extent within the bounds (no ``body_area_fraction`` bound: the axis
    already tells it from its base, and a crank's hub may hold a third of its solid's area), and
    narrower than ``body_extent_fraction`` of its solid. Seeds are tried smallest radius first, so that a
    boss is found before the large convex skin it may stand on.

    ``held``: (n,) int, the index of the feature the region rules put each face in (-1: none); a blend
    of revolution on the boss's axis among them (its foot fillet, taken by the rib that runs into it) is
    the boss's, unless its feature has a convex side on that axis too (a coaxial boss of its own): the
    caller takes it out of that feature. ``solid_ext``: :func:`_solid_extents` of ``g`` (computed when None).
    """
    key = g.geometry
    e, kind = g.edges, g.kind
    nbr: list[list[tuple[int, int]]] = [[] for _ in range(g.n_faces)]
    for (a, b), k in zip(e.tolist(), kind.tolist()):
        nbr[a].append((b, k))
        nbr[b].append((a, k))
    taken = ~free
    s_ext = _solid_extents(g) if solid_ext is None else solid_ext
    owner = np.full(g.n_faces, -1)  # which accepted boss holds a face
    out: list[np.ndarray] = []
    seeds = [i for i in range(g.n_faces) if free[i] and g.surface[i] in ("cylinder", "cone")
             and key[i, 7] > 0 and g.curvature[i, 1] > 0 and len(g.points[i])]
    radius = {i: float(_axis_distance(g.points[i], key[i, :3], key[i, 3:6]).max()) for i in seeds}
    max_size = p.max_size_mm if p.max_size_mm is not None else np.inf
    convex_rev = np.isin(np.array(g.surface), ("cylinder", "cone")) & (key[:, 7] > 0)
    hole = _hole_faces(g)
    for s in sorted(seeds, key=lambda i: (radius[i], i)):
        if taken[s]:
            continue
        axis, origin = key[s, :3], key[s, 3:6]
        r_out = radius[s]
        if r_out <= 0:
            continue
        reach = p.boss_reach * r_out
        coax = _coaxial(g, free, axis, origin, p.axis_tol_mm)  # taken faces stay out of the growth below
        # ... except the blends of revolution on this axis that a region feature holds (foot fillets),
        # unless that feature stands on this axis itself (a convex side of revolution on it: a spout on
        # a neck whose bore and mouth round run on along the neck's axis are the spout's, not the neck's)
        claim = np.zeros(g.n_faces, bool)
        if held is not None:
            on_axis = _coaxial(g, held >= 0, axis, origin, p.axis_tol_mm)
            coaxial_owners = held[on_axis & convex_rev]
            claim = on_axis & blend & np.isnan(g.plane[:, 0]) & (owner < 0) & ~np.isin(held, coaxial_owners)
        # a plane normal to the axis is the boss's only as its top (the side lies below it: a plane the
        # side rises above is the base the boss stands on) or inside its footprint (a hole's floor)
        planes = np.flatnonzero(coax & ~np.isnan(g.plane[:, 0]))
        cap_only = np.zeros(g.n_faces, bool)  # tops join only from a side or round on the axis
        if len(planes):
            side_h = g.points[s] @ g.plane[planes, :3].T  # (k, planes) heights of the seed along each normal
            cap = side_h.max(axis=0) <= g.plane[planes, 3] + p.axis_tol_mm
            inner = np.array([_axis_distance(g.points[i], axis, origin).max() <= r_out + p.axis_tol_mm for i in planes])
            coax[planes[~(cap | inner)]] = False
            cap_only[planes[cap & ~inner]] = True
        revolving = coax & np.isnan(g.plane[:, 0])
        group, stack = {s}, [s]
        # the boss's surfaces of revolution on its axis, within reach and beside its side along the axis,
        # belong to it even where a face it is flush with (a flange top running over a corner boss) cuts
        # them apart round the axis; one further along the axis (the other cheek of a clevis) does not
        h_seed = g.points[s] @ axis
        for o in np.flatnonzero(revolving & ~taken):
            if o == s or not len(g.points[o]) or _axis_distance(g.points[o], axis, origin).max() > reach:
                continue
            h = g.points[o] @ axis
            if min(h.max(), h_seed.max()) - max(h.min(), h_seed.min()) > p.axis_tol_mm:
                group.add(int(o))
                stack.append(int(o))
        caps: list[int] = []  # the boss lies below each of its tops: nothing beyond one joins
        join: set[int] = set()  # earlier bosses whose top this one shares (two eyes of one lug)
        while stack:
            f = stack.pop()
            for o, k in nbr[f]:
                if owner[o] >= 0 and cap_only[o] and revolving[f]:
                    join.add(int(owner[o]))
                if o in group or (taken[o] and not (claim[o] and k == SMOOTH)) or not len(g.points[o]):
                    continue
                far = _axis_distance(g.points[o], axis, origin).max()
                if far > reach:
                    continue
                if cap_only[o] and not revolving[f]:
                    continue
                if caps and (g.points[o] @ g.plane[caps, :3].T > g.plane[caps, 3] + p.axis_tol_mm).any():
                    continue
                if coax[o] or ((k == SMOOTH or blend[o]) and far <= p.boss_reach_other * r_out):
                    group.add(o)
                    stack.append(o)
                    if cap_only[o]:
                        caps.append(o)
        fs = np.array(sorted(group))
        for j in sorted(join):
            fs = np.union1d(fs, out[j])
        sides = fs[coax[fs] & convex_rev[fs]]
        # cored: a bore or hole parallel to the axis (not always on it: the round of a corner boss is
        # centred off its screw hole)
        holes = hole[fs]
        par = fs[holes][np.abs(key[fs[holes], :3] @ axis) > 1 - 1e-4]
        # ... that goes round, its pieces on one axis together (the inner skin of a moulded shell's
        # rounded corner is a quarter)
        cored = False
        for i in par:
            same = par[_axis_distance(np.nan_to_num(key[par, 3:6]), key[i, :3], key[i, 3:6]) < p.axis_tol_mm]
            if _sweep_deg(np.vstack([g.points[j] for j in same]), key[i, :3], key[i, 3:6]) >= p.boss_min_sweep_deg:
                cored = True
                break
        coax = coax | claim
        if not cored and _sweep_deg(np.vstack([g.points[i] for i in sides]), axis, origin) < p.boss_min_sweep_deg:
            continue
        inside = np.zeros(g.n_faces, bool)
        inside[fs] = True
        foot = (inside[e[:, 0]] ^ inside[e[:, 1]]) & (kind == CONCAVE)
        # a top: a sharp convex rim, or a rounded one (a fully filleted forging has no sharp edge)
        top = _sticks_out(g, fs, p.blend_min_curvature, blend, strict=True, ratio=p.saddle_convex_ratio)
        # a foot: a concave edge out of it, or a concave fillet that is not its own bore (a plate's
        # rounded corner round a screw hole has the hole and its rim rounds, and stands on nothing)
        bore = np.zeros(g.n_faces, bool)
        bore[fs[holes]] = coax[fs[holes]]
        fillet = blend & ~bore & (-g.curvature[:, 0] > np.abs(g.curvature[:, 1]))
        if not top or not (foot.any() or fillet[fs].any()):
            continue
        rest = base & (g.solid == g.solid[s]) & ~inside & ~taken
        area = g.area[fs].sum()
        # no area-fraction bound here: the axis already tells a boss from its base, and the hub of a
        # crank or a lever eye may hold a third of its solid's area; it must only be smaller than the rest,
        # or, cored, at most half as wide as its solid (the eye of a link rod outweighs its slender arm)
        ext = group_extent(g, fs)
        heavy = area >= g.area[rest].sum() and not (cored and ext <= p.eye_max_extent_fraction * s_ext[int(g.solid[s])])
        # ... and narrower than its solid: a skin of revolution as wide as the part (a funnel) is the body
        if not p.min_size_mm <= ext <= max_size or heavy \
                or area < p.min_area_factor * p.min_size_mm ** 2 \
                or ext > p.body_extent_fraction * s_ext[int(g.solid[s])]:
            continue
        taken[fs] = True
        for j in join:
            out[j] = np.zeros(0, int)
        owner[fs] = len(out)
        out.append(fs)
    return [fs for fs in out if len(fs)]


def _floor_keys(g: FaceGraph, face: int, group: set[int], blend: np.ndarray,
                nbr: list[list[tuple[int, int]]]) -> set:
    """What ``face`` stands on: faces outside ``group`` met at a concave edge or through a blend, each as
    its analytic surface (so that the pieces of one split floor compare equal) or its index.

    ``nbr``: per face, its (neighbour, edge kind) pairs.
    """
    out: set = set()
    for o, k in nbr[face]:
        if blend[o]:
            hits = [q for q, _ in nbr[o] if q != face and not blend[q]]
        else:
            hits = [o] if k == CONCAVE else []
        for q in hits:
            if q in group:
                continue
            key = g.geometry[q]
            out.add((g.surface[q], *np.round(key, 3).tolist()) if not np.isnan(key[0]) else ("face", q))
    return out


def _thin_walls(g: FaceGraph, cand: np.ndarray, blend: np.ndarray, p: "ExtractParams",
                ext: np.ndarray | None = None, solid_ext: dict[int, float] | None = None) -> np.ndarray:
    """(n,) faces of ribs found as thin walls (rule 3b), 0 where none; each rib has its own number >= 1.

    A rib is a wall between two opposite planar faces (antiparallel outward normals, the material between
    them) whose distance ``t`` is at most [rib_max_thickness_ratio] of the smaller face's extent and whose
    outlines overlap across the wall. It stands on one floor: both faces meet it (one face, or faces of
    one analytic surface: the floor split by the rib) at a concave edge or through a blend (a housing
    wall meets its floor so on its inner face only; its outer face turns round a convex corner, and a
    boss on its outside is no floor). The rib is the two faces and every face connected to them
    whose boundary lies within the slab between their planes (the top, its rounds, the end); it must be
    narrower than [body_extent_fraction] of its solid, so that a plate or a flange (a slab as wide as
    its part) is never one. ``ext``: :func:`face_extents`, ``solid_ext``: :func:`_solid_extents` of ``g``
    (computed when None).
    """
    n, e = g.n_faces, g.edges
    out = np.zeros(n, int)
    if not len(e):
        return out
    P = np.flatnonzero(cand & ~np.isnan(g.plane[:, 0]))
    if len(P) < 2:
        return out
    a, b = e[:, 0], e[:, 1]
    # a face "stands on" something: a concave edge or a blend neighbour
    foot = np.zeros(n, bool)
    for x, y in ((a, b), (b, a)):
        foot[x[(g.kind == CONCAVE) | blend[y]]] = True
    nbr: list[list[tuple[int, int]]] = [[] for _ in range(n)]
    for (x, y), k in zip(e.tolist(), g.kind.tolist()):
        nbr[x].append((y, k))
        nbr[y].append((x, k))
    ext = face_extents(g) if ext is None else ext  # (n,) extent of each face
    solid_ext = _solid_extents(g) if solid_ext is None else solid_ext
    N, D = g.plane[P, :3], g.plane[P, 3]
    anti = (N @ N.T) < -1 + 1e-6
    # n_i . x = d_i and -n_i . x = d_j: the distance is d_i + d_j, positive with the material between
    t = D[:, None] + D[None, :]
    small = np.minimum(ext[P][:, None], ext[P][None, :])
    same = g.solid[P][:, None] == g.solid[P][None, :]
    ok = anti & same & (t > p.axis_tol_mm) & (t <= p.rib_max_thickness_ratio * small)
    ok &= foot[P][:, None] & foot[P][None, :]
    ok = np.triu(ok, 1)
    taken = np.zeros(n, bool)
    rib = 0
    for ii, jj in zip(*np.nonzero(ok)):
        i, j = P[ii], P[jj]
        if taken[i] or taken[j]:
            continue
        nrm, lo, hi = g.plane[i, :3], g.plane[i, 3] - t[ii, jj], g.plane[i, 3]
        # the outlines must overlap across the wall: in the plane, the two faces' boxes intersect
        ref = np.cross(nrm, [1.0, 0.0, 0.0]) if abs(nrm[0]) < 0.9 else np.cross(nrm, [0.0, 1.0, 0.0])
        ref /= np.linalg.norm(ref)
        basis = np.stack([ref, np.cross(nrm, ref)])
        bi, bj = g.points[i] @ basis.T, g.points[j] @ basis.T
        inter = np.clip(np.minimum(bi.max(0), bj.max(0)) - np.maximum(bi.min(0), bj.min(0)), 0, None).prod()
        box = min(np.ptp(bi, axis=0).prod(), np.ptp(bj, axis=0).prod())
        if box <= 0 or inter < 0.5 * box:
            continue
        tol = p.axis_tol_mm
        group, stack = {int(i), int(j)}, [int(i), int(j)]
        while stack:
            f = stack.pop()
            for o, _ in nbr[f]:
                if o in group or taken[o] or not cand[o] or not len(g.points[o]):
                    continue
                h = g.points[o] @ nrm
                if h.min() >= lo - tol and h.max() <= hi + tol:
                    group.add(o)
                    stack.append(o)
        # the walls are one rib only through faces of their own slab (a top, an end): two walls joined
        # only by a top that runs on beyond them are a stretch of a longer, kinked rib, not a rib
        reach, todo = {int(i)}, [int(i)]
        while todo:
            f = todo.pop()
            for o, _ in nbr[f]:
                if o in group and o not in reach:
                    reach.add(o)
                    todo.append(o)
        if int(j) not in reach:
            continue
        # ... and its top is its own: a wall whose sharp rim is an edge of a face running on beyond the
        # slab (the top of a kinked rib's next stretch) is a stretch of that rib
        rim = (g.kind == CONVEX) & (np.isin(a, [i, j]) | np.isin(b, [i, j]))
        if any(int(x) not in group or int(y) not in group for x, y in e[rim]):
            continue
        fs = np.array(sorted(group))
        # both walls stand on one floor: a face (or faces of one analytic surface, the floor being split
        # by the rib) met at a concave edge or through a foot blend from each wall; a housing wall meets
        # the floor from its inner face only
        floors = [_floor_keys(g, w, group, blend, nbr) for w in (int(i), int(j))]
        if not floors[0] & floors[1]:
            continue
        if group_extent(g, fs) > p.body_extent_fraction * solid_ext[int(g.solid[i])]:
            continue
        rib += 1
        out[fs] = rib
        taken[fs] = True
    return out


def _sweep_deg(points: np.ndarray, axis: np.ndarray, origin: np.ndarray) -> float:
    """How far round the axis ``points`` (k, 3) go, degrees (360 minus the largest empty gap)."""
    r = points - origin
    r = r - np.outer(r @ axis, axis)
    ref = np.cross(axis, [1.0, 0.0, 0.0])
    if np.linalg.norm(ref) < 0.1:
        ref = np.cross(axis, [0.0, 1.0, 0.0])
    ref /= np.linalg.norm(ref)
    ang = np.sort(np.degrees(np.arctan2(r @ np.cross(axis, ref), r @ ref)))
    if len(ang) < 2:
        return 0.0
    gaps = np.diff(np.concatenate([ang, [ang[0] + 360.0]]))
    return float(360.0 - gaps.max())


def _blend_links(g: FaceGraph, side: np.ndarray, region: np.ndarray, owners: np.ndarray,
                 protruding: np.ndarray, wall: np.ndarray | None = None, hole: np.ndarray | None = None
                 ) -> np.ndarray:
    """(m,) edges that may join faces into one feature, given the feature-side blends ``side``.

    A blend between two protruding regions (the fillet at the foot of a boss standing on a pad, a web or
    a raised platform) belongs to the narrower one: a feature's foot blend is its own, and the wider
    region is what it stands on. So each blend gets one owner region (the region of smallest extent it
    touches across a tangent or convex edge, a thin wall ``wall`` first and a region that sticks out
    before one that does not; a blend touching none inherits it along its chain of tangent blends, or
    from the mouth of a hole in along its faces: ``hole``, (k, 2) steps from, to) and links only to
    that region's faces and to blends of the same owner.
    """
    n, e = g.n_faces, g.edges
    if not len(e):
        return np.ones(0, bool)
    a, b = e[:, 0], e[:, 1]
    rid = np.where(owners, region, -1)
    n_reg = max(int(region.max()) + 1, 1)
    # rank regions by (not protruding, extent, id) so that the minimum rank is the narrowest protruding
    # region, lowest id on ties (extent, not area: a long port is narrower than the plate it stands on
    # though it holds more area): a region that sticks out nowhere (the floor of a blind hole in a boss)
    # owns no blend against one that does, whatever its size
    r_flat = np.ones(n_reg, bool)
    r_flat[region[protruding & (region >= 0)]] = False
    # ... and a thin wall (rule 3b) before any other: the fillets along a rib's foot are the rib's
    r_wall = np.zeros(n_reg, bool)
    if wall is not None:
        r_wall[region[(wall > 0) & (region >= 0)]] = True
    r_ext = np.zeros(n_reg)
    for r in np.unique(region[region >= 0]):
        r_ext[r] = group_extent(g, np.flatnonzero(region == r))
    order = np.lexsort((np.arange(n_reg), r_ext, ~r_wall, r_flat))
    rank = np.empty(n_reg, int)
    rank[order] = np.arange(n_reg)
    big = n_reg + 1
    own = np.full(n, big)
    nc = g.kind != CONCAVE
    for x, y in ((a, b), (b, a)):
        m = nc & side[x] & (rid[y] >= 0)
        np.minimum.at(own, x[m], rank[rid[y[m]]])
    sm = g.kind == SMOOTH
    hs = np.zeros((0, 2), int) if hole is None else hole
    direct = own < big
    while True:  # tangent chains of blends inherit the owner (each pass moves one blend further); a blend
        # that touches a region keeps that owner (in a fully blended casting every blend is tangent to
        # every other: inheriting across them would hand them all to the smallest region of the part)
        before = own.copy()
        for x, y in ((a, b), (b, a)):
            m = sm & side[x] & side[y] & (own[y] < big) & ~direct[x]
            np.minimum.at(own, x[m], own[y[m]])
        fr, to = hs[:, 0], hs[:, 1]  # ... and the faces of a hole, from its mouth in
        m = side[fr] & side[to] & (own[fr] < big) & ~direct[to]
        np.minimum.at(own, to[m], own[fr[m]])
        if (own == before).all():
            break
    unit = np.where(side, own, np.where(rid >= 0, rank[np.maximum(rid, 0)], -1))
    # severed: blend-blend edges between two owners, and the edges by which a blend touches a region
    # that is not its owner, except a concave edge to a region that does not protrude (a hole's floor)
    contested = (side[a] & side[b]) | ((side[a] | side[b]) & (nc | protruding[a] | protruding[b]))
    return ~contested | (unit[a] == unit[b])


def _hole_steps(g: FaceGraph, blend: np.ndarray, tol_mm: float) -> np.ndarray:
    """(k, 2) steps (from, to) between two blend faces of one hole, met at any edge: concave cylinders or
    cones on one axis line (to ``tol_mm``), into one narrower than the one they come from or one that
    closes on the axis. A tapped hole's countersink, wall and drill point, which meet at sharp edges,
    are one hole entered from its mouth; a bore as wide beyond (the funnel that a ring's inner wall runs
    into) is not part of it."""
    key, e = g.geometry, g.edges
    if not len(e):
        return np.zeros((0, 2), int)
    rev = _hole_faces(g) & blend
    a, b = e[:, 0], e[:, 1]
    idx = np.flatnonzero(rev[a] & rev[b])
    if not len(idx):
        return np.zeros((0, 2), int)
    ka, kb = key[a[idx]], key[b[idx]]
    par = np.abs((ka[:, :3] * kb[:, :3]).sum(axis=1)) > 1 - 1e-4
    r = kb[:, 3:6] - ka[:, 3:6]
    off = r - (r * ka[:, :3]).sum(axis=1, keepdims=True) * ka[:, :3]
    idx = idx[par & (np.linalg.norm(off, axis=1) < tol_mm)]
    if not len(idx):
        return np.zeros((0, 2), int)
    faces = np.unique(np.concatenate([a[idx], b[idx]]))
    rmax, rmin = np.zeros(g.n_faces), np.zeros(g.n_faces)
    for f in faces:  # how far the face goes from its axis, and how near it comes
        d = _axis_distance(g.points[f], key[f, :3], key[f, 3:6]) if len(g.points[f]) else np.zeros(1)
        rmax[f], rmin[f] = d.max(), d.min()
    pairs = np.concatenate([np.column_stack([a[idx], b[idx]]), np.column_stack([b[idx], a[idx]])])
    fr, to = pairs[:, 0], pairs[:, 1]
    # narrower than the face it comes from (countersink -> wall), or closing on the axis (the drill point)
    narrower = rmax[to] < rmax[fr] - tol_mm
    closing = (rmax[to] <= rmax[fr] + tol_mm) & (rmin[to] <= 0.25 * rmax[to])
    return pairs[narrower | closing]


def _region_contacts(g: FaceGraph, region: np.ndarray) -> dict[int, set[int]]:
    """Regions each region touches: across a (concave) edge, or through a blend face both touch."""
    out: dict[int, set[int]] = {int(r): set() for r in np.unique(region[region >= 0])}
    via: dict[int, set[int]] = {}
    for a, b in g.edges.tolist():
        ra, rb = int(region[a]), int(region[b])
        if ra >= 0 and rb >= 0 and ra != rb:
            out[ra].add(rb)
            out[rb].add(ra)
        elif ra < 0 <= rb:
            via.setdefault(a, set()).add(rb)
        elif rb < 0 <= ra:
            via.setdefault(b, set()).add(ra)
    for regs in via.values():
        for r in regs:
            out[r] |= regs - {r}
    return out


def _group(g: FaceGraph, base0: np.ndarray, blend: np.ndarray, solid_face: np.ndarray, region: np.ndarray,
           region_faces: list[np.ndarray], p: ExtractParams, max_size: float, seam: np.ndarray,
           wall: np.ndarray | None = None
           ) -> tuple[np.ndarray, list[np.ndarray], list[tuple[tuple[int, ...], float, str]]]:
    """Rules 5-6 for a given body: blends to their owners, feature components, the size/stick-out tests.

    ``seam``: (m,) edges between two faces of one plane; they never join two faces into one feature.
    ``wall``: (n,) the thin-wall rib of each face (rule 3b, 0 for none); a rib owns its foot blends first.

    Returns:
        (base faces, kept groups (0-based face arrays), rejected groups as (faces, extent, reason)).
    """
    n = g.n_faces
    base = base0.copy()
    # blends: a blend touching a feature's own (non-blend) face belongs to that feature (foot fillets,
    # holes); a blend tangent to such a blend continues it (the fillets of one feature form a tangent
    # chain, e.g. round the end of a rib); every other blend is the body's own (internal fillets, bores,
    # the inner skin of a shell, which a hole meets at a sharp edge, not a tangent one)
    feature_side = solid_face & ~base
    e = g.edges
    touch = np.zeros(n, bool)
    # ... across a tangent or convex edge only: a curved surface met at a sharp concave edge is what the
    # feature stands on (the floor of a moulded shell), not its foot blend
    ec = e[g.kind != CONCAVE]
    for a, b in ((0, 1), (1, 0)):
        touch[ec[feature_side[ec[:, a]], b]] = True
    side = blend & touch
    # tangent chains of blends, and the coaxial faces of one hole (met at sharp edges: the countersink,
    # wall and drill point of a tapped hole are the feature's if one of them is)
    hole = _hole_steps(g, blend, p.axis_tol_mm)
    sm = e[g.kind == SMOOTH]
    while True:
        grow = np.zeros(n, bool)
        for a, b in ((0, 1), (1, 0)):
            grow[sm[side[sm[:, a]], b]] = True
        grow[hole[side[hole[:, 0]], 1]] = True
        grow &= blend & ~side
        if not grow.any():
            break
        side |= grow
    feature_side |= side
    base |= blend & ~side

    # split where two protrusions run into each other (a rib ending against a boss): see _split_touching
    protruding = np.zeros(n, bool)
    for fs in region_faces:
        if not base[fs[0]] and _sticks_out(g, fs, p.blend_min_curvature, blend, ratio=p.saddle_convex_ratio):
            protruding[fs] = True
    link = _blend_links(g, side, region, feature_side & ~blend & ~base, protruding, wall, hole) & ~seam
    comp = _split_touching(g, feature_side & ~base, region, protruding, blend, p, link, body=base)
    groups = [np.flatnonzero(comp == c) for c in dict.fromkeys(comp.tolist()) if c >= 0]
    rejected: list[tuple[tuple[int, ...], float, str]] = []
    base_area = {int(s): float(g.area[base & (g.solid == s)].sum()) for s in np.unique(g.solid[g.solid >= 0])}
    kept: list[np.ndarray] = []
    for fs in groups:
        ext = group_extent(g, fs)
        nums = tuple(int(i) + 1 for i in fs)
        reason = None
        if not p.min_size_mm <= ext <= max_size or g.area[fs].sum() < p.min_area_factor * p.min_size_mm ** 2:
            reason = "size"
        elif not _sticks_out(g, fs, p.blend_min_curvature, blend, ratio=p.saddle_convex_ratio):
            reason = "depression"  # a pocket floor, a blind hole: nothing convex, so nothing protrudes
        elif g.area[fs].sum() >= base_area.get(int(g.solid[fs[0]]), 0.0):
            reason = "body"  # larger than the body it would stand on: the body is what is left
        if reason is None:
            kept.append(fs)
        else:
            rejected.append((nums, ext, reason))
            base[fs] = True
    return base, kept, rejected


def extract_with_detail(part: CadPart, params: ExtractParams | None = None, *, graph: FaceGraph | None = None,
                        **overrides: float) -> ExtractionDetail:
    """Like :func:`extract_features`, also returning the intermediate decisions.

    Args:
        part: the part.
        params: the rule settings (defaults when None).
        graph: a face graph already built for ``part`` (built when None; ``smooth_deg`` then has no effect).
        **overrides: fields of :class:`ExtractParams` to change (e.g. ``min_size_mm=5``).

    Returns:
        the :class:`ExtractionDetail`.

    Raises:
        InputError: bad settings (a size bound not positive, ``min_size_mm > max_size_mm``).
    """
    p = replace(params or ExtractParams(), **overrides)
    p.check()
    g = graph if graph is not None else build_face_graph(part, smooth_deg=p.smooth_deg)
    n = g.n_faces
    # the smallest feature scales down with a part smaller than the CAD scale it was set for (a file
    # whose unit was lost: a 5 mm link rod)
    part_ext = group_extent(g, np.flatnonzero(g.solid >= 0))
    if 0 < part_ext < p.small_part_mm:
        p = replace(p, min_size_mm=p.min_size_mm * part_ext / p.small_part_mm)
    fext = face_extents(g)
    in_solid = g.solid >= 0  # free faces (construction surfaces, PMI) are never features
    blend = _blend_faces(g, p.blend_min_curvature, fext, p.blend_min_turn_deg, p.saddle_convex_ratio) & in_solid
    solid_face = in_solid & ~blend
    # a seam between two faces of one plane (kept by the CAD system where a block was fused flush with a
    # wall) is where a lug meets the wall it continues, so it does not join regions
    a_, b_ = g.edges[:, 0], g.edges[:, 1]
    seam = (g.kind == SMOOTH) & ~np.isnan(g.plane[a_, 0]) & ~np.isnan(g.plane[b_, 0]) \
        & (np.abs(g.plane[a_] - g.plane[b_]).max(axis=1) < 1e-6 * (1 + np.abs(g.plane[a_, 3])))
    # rule 3b: thin walls (ribs) are cut out of the region they are welded into by tangent rounds
    solid_ext = _solid_extents(g)
    wall = _thin_walls(g, solid_face, blend, p, fext, solid_ext)
    seam |= (wall[a_] != wall[b_]) & ~blend[a_] & ~blend[b_]
    sharp_or_smooth = g.edges[(g.kind != CONCAVE) & ~seam] if len(g.edges) else g.edges
    region = _components(n, sharp_or_smooth, solid_face)
    convex_e = g.kind == CONVEX
    protrudes = np.zeros(n, bool)  # faces of regions with a convex edge of their own
    same_r = (region[a_] == region[b_]) & (region[a_] >= 0) & convex_e
    protrudes[region >= 0] = np.isin(region[region >= 0], region[a_[same_r]])
    max_size = p.max_size_mm if p.max_size_mm is not None else np.inf

    base = np.zeros(n, bool)
    region_faces = [np.flatnonzero(region == r) for r in np.unique(region[region >= 0])]
    # the body is the region of largest AREA (not the one holding the largest face: on a shell or a
    # housing the largest single face may be a small flange while the body is many mid-sized faces),
    # plus every region nearly as wide as its solid (the skins of a moulded shell)
    region_area = np.array([g.area[fs].sum() for fs in region_faces])
    region_solid = np.array([g.solid[fs[0]] for fs in region_faces], dtype=int)
    solid_area = {int(s): float(g.area[g.solid == s].sum()) for s in np.unique(g.solid[in_solid])}
    for fs in region_faces:
        s = int(g.solid[fs[0]])
        ext = group_extent(g, fs)
        if ext > max_size or g.area[fs].sum() > p.body_area_fraction * solid_area[s]:
            base[fs] = True
    contacts = _region_contacts(g, region)
    region_ids = [int(region[fs[0]]) for fs in region_faces]
    for s in np.unique(region_solid):  # a solid with no such region: the region carrying most others
        cand = np.flatnonzero(region_solid == s)
        if not any(base[region_faces[c][0]] for c in cand):
            best = max(cand, key=lambda c: (len(contacts[region_ids[c]]), region_area[c], -c))
            base[region_faces[best]] = True
    # a surface cut apart by a rib standing across it (a funnel between its webs): regions on one
    # analytic surface with no convex edge of their own that both touch one thin wall are the body
    ribs = set(np.unique(region[(wall > 0) & (region >= 0)]).tolist())
    for regs in _split_surfaces(g, region, solid_face & ~protrudes, tol_mm=0.01):
        for k, r in enumerate(regs):
            split = [q for q in regs[k + 1:] if contacts[r] & contacts[q] & ribs]
            if split:
                base[np.isin(region, [r] + split)] = True
    base |= _on_base_surface(g, base, solid_face & ~base & ~protrudes, tol_mm=0.01)  # CAD precision

    # rules 5-6, then peel: a group as big as a good share of its solid (or as wide as it, over several
    # regions) is the body of a shell whose skins the concave edges cut into regions; the region that
    # touches most others (the shell carries the features; a feature touches little but its base) joins
    # the body and the grouping is redone, until every group is smaller than what it stands on
    while True:
        base_full, kept, rejected = _group(g, base, blend, solid_face, region, region_faces, p, max_size, seam, wall)
        peel = []
        for fs in kept:
            s = int(g.solid[fs[0]])
            regs = np.unique(region[fs][region[fs] >= 0])
            if len(regs) < 2:
                continue
            if g.area[fs].sum() > p.body_area_fraction * solid_area[s] \
                    or group_extent(g, fs) > p.body_extent_fraction * solid_ext[s]:
                # the region that carries most of the others (most neighbours), then the largest
                peel.append(max(regs, key=lambda r: (len(contacts[r]), g.area[region == r].sum(), -r)))
        if not peel:
            break
        base[np.isin(region, peel)] = True
        base |= _on_base_surface(g, base, solid_face & ~base & ~protrudes, tol_mm=0.01)
    base = base_full
    # rule 7: bosses the region rules left in the body (against walls, merged into a shell's skin)
    free = in_solid.copy()
    held = np.full(n, -1)
    for k, fs in enumerate(kept):
        free[fs] = False
        held[fs] = k
    bosses = _axial_bosses(g, free, blend, p, base, held=held, solid_ext=solid_ext)
    if bosses:  # foot fillets a boss claimed leave the feature that held them
        claimed = np.concatenate(bosses)
        kept = [k for k in (np.setdiff1d(fs, claimed) for fs in kept) if len(k)]
    for fs in bosses:
        kept.append(fs)
        base[fs] = False
    kept.sort(key=lambda fs: int(fs[0]))  # numbered by smallest face
    features = [Feature(f"feature-{k + 1}", tuple(int(i) + 1 for i in fs), None) for k, fs in enumerate(kept)]
    return ExtractionDetail(features, base, blend, region, rejected, g)


def extract_features(part: CadPart, params: ExtractParams | None = None, **overrides: float) -> list[Feature]:
    """Propose the protrusion features of ``part`` as face groups.

    Args:
        part: the part (``FaceN`` numbering of :class:`~ffc_cad.cad.reader.CadPart`).
        params: the rule settings (:class:`ExtractParams`; defaults when None).
        **overrides: fields of :class:`ExtractParams` to change, e.g. ``min_size_mm=5``.

    Returns:
        features ``feature-1``, ``feature-2``, ... (faces as 1-based ``FaceN`` numbers, ascending; label
        None), numbered by their smallest face; no face is in two features; the same part always gives
        the same list. Empty when the part has no protrusion.

    Raises:
        InputError: bad settings.
    """
    return extract_with_detail(part, params, **overrides).features
