"""Point feature histograms (paper 3.2, eq. 3.1-3.2) at key points of a triangle mesh.

Neighbourhood
    ``V(p, r)``: the vertices within Euclidean distance ``r`` of ``p`` that are connected to ``p``
    by mesh edges whose both ends lie in that ball (a sheet across a thin gap is excluded). All balls
    form one block-diagonal sparse graph, split by a single ``connected_components`` call.
    Where the mesh is non-conformal around ``p`` (a *crack*: two mesh-boundary vertices in the ball,
    closer than ``crack_tol``, in different components of the ball graph) and ``euclidean_fallback``
    is on, ``V(p, r)`` is the plain Euclidean ball instead.

Pair features (PCL's ``computePairFeatures`` conventions)
    For every unordered pair of ``V(p, r) ∪ {p}`` with ``d = p_t - p_s``:

    * source ``s`` = the point whose normal makes the smaller angle with the connecting line, i.e.
      the larger ``|n . d| / |d|`` (PCL swaps only on a strict inequality); exact ties
      (``| |c_1| - |c_2| | <= 1e-5 |d|``, e.g. every pair on a plane, sphere or cylinder) vote half
      for each orientation, so the histogram does not depend on rounding, vertex order or pose.
      No second evaluation is needed: with ``c_1 = -c_2`` (sphere, cylinder) both orientations
      give the same angles, with ``c_1 = c_2`` the other one is ``(alpha, pi - phi, -theta)``,
      i.e. the mirrored bin ``(i_alpha, b_phi - 1 - i_phi, b_theta - 1 - i_theta)``;
    * ``u = n_s``, ``v = normalise(d x u)`` (PCL's sign, the opposite of the tutorial's ``u x d``),
      ``w = u x v``;
    * ``alpha = arccos(v . n_t)`` in [0, pi], ``phi = arccos(u . d / |d|)`` in [0, pi],
      ``theta = atan2(w . n_t, u . n_t)`` in [-pi, pi].

    Pairs with ``|d| = 0`` or ``d`` parallel to ``n_s`` (``|d x n_s| <= 1e-5 |d|``) are skipped
    (PCL returns false for them). Differences ``p_t - p_s`` are taken in float64, the rest of the
    pair arithmetic runs in float32 (3x faster here; bins equal to the float64 reference in tests).

Histogram
    ``i_alpha = min(floor(alpha / pi * b_alpha), b_alpha - 1)``, ``i_phi`` likewise,
    ``i_theta = min(floor((theta + pi) / (2 pi) * b_theta), b_theta - 1)``,
    ``index = (i_alpha * b_phi + i_phi) * b_theta + i_theta``; each row is normalised to sum 1
    (a key point without a single valid pair gets an all-zero row). The alpha and phi bins are
    found by comparing the cosines with ``cos(i pi / b)`` (no arccos; the same bins up to rounding
    exactly on a bin edge). A plane gives alpha = phi = pi/2, theta = 0: all mass in bin ``(2 * 5 + 2) * 15 + 7 = 187``.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

__all__ = ["pfh_neighbourhoods", "pfh_descriptors", "pair_features", "pfh_bin_index", "group_histograms"]

_DT = np.float32  # pair arithmetic: 3x faster than float64 here; differences taken in float64
_TIE = 1e-5  # relative tie tolerance on | |c1| - |c2| | (float32 rounding is ~1e-7)
_PARALLEL = 1e-5  # |d x n_s| below this * |d|: d parallel to n_s, pair skipped
_BATCH = 1024  # key points per neighbourhood batch
_CHUNK_PAIRS = 1 << 16  # small chunks: temporaries stay in cache (20x faster here than 1M)


def _expand(indptr: np.ndarray, indices: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each ``rows[i]`` all CSR neighbours: returns (position i repeated, neighbour)."""
    deg = indptr[rows + 1] - indptr[rows]
    total = int(deg.sum())
    owner = np.repeat(np.arange(len(rows)), deg)
    offs = np.arange(total) - np.repeat(np.cumsum(deg) - deg, deg)
    return owner, indices[np.repeat(indptr[rows], deg) + offs]


def _lookup(keys: np.ndarray, query: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions of ``query`` in the sorted ``keys``: (found mask, position)."""
    pos = np.searchsorted(keys, query)
    pos_c = np.minimum(pos, len(keys) - 1)
    return keys[pos_c] == query, pos_c


def _adjacency(pairs: np.ndarray, n: int) -> csr_matrix:
    """Symmetric (n, n) CSR pattern of the undirected ``pairs`` (e, 2)."""
    if len(pairs) == 0:
        return csr_matrix((n, n), dtype=np.int8)
    i = np.concatenate([pairs[:, 0], pairs[:, 1]])
    j = np.concatenate([pairs[:, 1], pairs[:, 0]])
    a = coo_matrix((np.ones(len(i), np.int8), (i, j)), shape=(n, n)).tocsr()
    a.sort_indices()
    return a


def _edges_with_counts(triangles: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Unique undirected edges (e, 2) (smaller index first) and how many triangles use each."""
    tri = np.asarray(triangles, dtype=np.int64)
    a = np.concatenate([tri[:, 0], tri[:, 1], tri[:, 2]])
    b = np.concatenate([tri[:, 1], tri[:, 2], tri[:, 0]])
    key, counts = np.unique(np.minimum(a, b) * n + np.maximum(a, b), return_counts=True)
    return np.column_stack([key // n, key % n]), counts


def _boundary_close_pairs(vertices: np.ndarray, edges: np.ndarray, counts: np.ndarray,
                          tol: float) -> np.ndarray:
    """Pairs (e, 2) of mesh-boundary vertices closer than ``tol`` (candidates for a crack)."""
    bverts = np.unique(edges[counts == 1])
    if len(bverts) < 2:
        return np.zeros((0, 2), np.int64)
    pairs = cKDTree(vertices[bverts]).query_pairs(tol, output_type="ndarray")
    return bverts[pairs].astype(np.int64) if len(pairs) else np.zeros((0, 2), np.int64)


def pfh_neighbourhoods(vertices: np.ndarray, triangles: np.ndarray, keypoints: np.ndarray, *,
                       radius: float, euclidean_fallback: bool,
                       crack_tol: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``V(p, r) ∪ {p}`` for every key point (see the module docstring).

    Args:
        vertices: (n, 3) float.
        triangles: (m, 3) int.
        keypoints: (k,) int vertex indices.
        radius: r in mm.
        euclidean_fallback: use the Euclidean ball around a crack.
        crack_tol: boundary vertices closer than this count as a crack; default 0.75 x the median
            edge length.

    Returns:
        offsets (k+1,) int64 and members (M,) int64: the sorted vertex indices of key point j's
        neighbourhood (itself included) are ``members[offsets[j]:offsets[j+1]]``;
        fallback (k,) bool, True where the Euclidean ball was used (everywhere for a mesh
        without triangles, i.e. a point cloud, when ``euclidean_fallback`` is on).
    """
    v = np.asarray(vertices, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    kp = np.asarray(keypoints, dtype=np.int64)
    n, k = len(v), len(kp)
    if k == 0:
        return np.zeros(1, np.int64), np.zeros(0, np.int64), np.zeros(0, bool)
    tree = cKDTree(v)
    edges, counts = _edges_with_counts(tri, n)
    adj = _adjacency(edges, n)
    close = None
    if euclidean_fallback and len(tri):
        if crack_tol is None:
            lengths = np.linalg.norm(v[edges[:, 0]] - v[edges[:, 1]], axis=1)
            crack_tol = 0.75 * float(np.median(lengths))
        close = _adjacency(_boundary_close_pairs(v, edges, counts, crack_tol), n)
    point_cloud = euclidean_fallback and len(tri) == 0  # no topology at all: Euclidean balls
    parts = [_ball_batch(v, tree, adj, close, point_cloud, kp[s:s + _BATCH], radius)
             for s in range(0, k, _BATCH)]  # batches bound the temporaries (many key points: FPFH)
    sizes = np.concatenate([p[0] for p in parts])
    members = np.concatenate([p[1] for p in parts])
    fallback = np.concatenate([p[2] for p in parts])
    return np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64), members, fallback


def _ball_batch(v: np.ndarray, tree: cKDTree, adj: csr_matrix, close: csr_matrix | None, point_cloud: bool,
                kp: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Neighbourhoods of a batch of key points: (sizes (b,), members, fallback (b,))."""
    n, k = len(v), len(kp)
    balls = tree.query_ball_point(v[kp], radius, return_sorted=True)
    sizes = np.fromiter((len(b) for b in balls), dtype=np.int64, count=k)
    vert = np.concatenate([np.asarray(b, dtype=np.int64) for b in balls])
    ball = np.repeat(np.arange(k, dtype=np.int64), sizes)
    keys = ball * n + vert  # sorted: balls in order, members sorted
    owner, nb = _expand(adj.indptr, adj.indices, vert)
    found, pos = _lookup(keys, ball[owner] * n + nb)
    graph = coo_matrix((np.ones(int(found.sum()), np.int8), (owner[found], pos[found])),
                       shape=(len(keys), len(keys))).tocsr()
    _, comp = connected_components(graph, directed=False)
    _, centre = _lookup(keys, np.arange(k) * n + kp)
    keep = comp == comp[centre][ball]
    fallback = np.full(k, point_cloud)
    if close is not None:
        owner, nb = _expand(close.indptr, close.indices, vert)
        found, pos = _lookup(keys, ball[owner] * n + nb)
        split = found & (comp[owner] != comp[pos])
        fallback[np.unique(ball[owner[split]])] = True
    keep |= fallback[ball]
    return np.bincount(ball[keep], minlength=k), vert[keep], fallback


def pair_features(ps: np.ndarray, ns: np.ndarray, pt: np.ndarray, nt: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(alpha, phi, theta) of the pairs with ``s`` as the source, PCL's frame (module docstring).

    A readable reference of the angles; :func:`pfh_descriptors` uses a faster component-wise form.

    Args:
        ps, ns, pt, nt: (q, 3) float source/target points and unit normals.

    Returns:
        alpha (q,) in [0, pi], phi (q,) in [0, pi], theta (q,) in [-pi, pi], valid (q,) bool
        (False for coincident points or ``d`` parallel to ``n_s``).
    """
    d = pt - ps
    dist = np.sqrt(np.einsum("ij,ij->i", d, d))
    safe = np.where(dist > 0, dist, 1.0)
    v = np.cross(d, ns)
    vn = np.sqrt(np.einsum("ij,ij->i", v, v))
    valid = (dist > 0) & (vn > 1e-12 * safe)
    v /= np.where(valid, vn, 1.0)[:, None]
    w = np.cross(ns, v)
    alpha = np.arccos(np.clip(np.einsum("ij,ij->i", v, nt), -1.0, 1.0))
    phi = np.arccos(np.clip(np.einsum("ij,ij->i", ns, d) / safe, -1.0, 1.0))
    theta = np.arctan2(np.einsum("ij,ij->i", w, nt), np.einsum("ij,ij->i", ns, nt))
    return alpha, phi, theta, valid


def pfh_bin_index(alpha: np.ndarray, phi: np.ndarray, theta: np.ndarray,
                  bins: tuple[int, int, int]) -> np.ndarray:
    """Flat histogram bin of each angle triple (formula in the module docstring): (q,) int64."""
    ba, bp, bt = bins
    ia = np.minimum((alpha * (ba / np.pi)).astype(np.int64), ba - 1)
    ip = np.minimum((phi * (bp / np.pi)).astype(np.int64), bp - 1)
    it = np.clip(((theta + np.pi) * (bt / (2 * np.pi))).astype(np.int64), 0, bt - 1)
    return (ia * bp + ip) * bt + it


def _cos_bins(c: np.ndarray, nbins: int) -> np.ndarray:
    """``min(floor(arccos(c) / pi * nbins), nbins - 1)`` without the arccos (compare to cosines)."""
    edges = np.cos(np.pi * np.arange(nbins - 1, 0, -1) / nbins)  # ascending
    return (nbins - 1) - np.searchsorted(edges, c, side="left")


def _oriented_bins(u: list[np.ndarray], nt: list[np.ndarray], d: list[np.ndarray], ud: np.ndarray,
                   dist: np.ndarray, bins: tuple[int, int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Bin index and validity of pairs given source normal u, target normal nt, d = p_t - p_s."""
    ux, uy, uz = u
    tx, ty, tz = nt
    dx, dy, dz = d
    vx, vy, vz = dy * uz - dz * uy, dz * ux - dx * uz, dx * uy - dy * ux  # v = d x u (unnormalised)
    vn = np.sqrt(vx * vx + vy * vy + vz * vz)
    valid = (dist > 0) & (vn > _PARALLEL * dist)
    inv = 1.0 / np.where(valid, vn, 1.0)
    ca = (vx * tx + vy * ty + vz * tz) * inv  # cos alpha = v . n_t
    wx, wy, wz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx  # w = u x v
    theta = np.arctan2((wx * tx + wy * ty + wz * tz) * inv, ux * tx + uy * ty + uz * tz)
    cp = ud / np.where(dist > 0, dist, 1.0)  # cos phi = u . d / |d|
    ba, bp, bt = bins
    it = np.clip(((theta + np.pi) * (bt / (2 * np.pi))).astype(np.int64), 0, bt - 1)
    return (_cos_bins(ca, ba) * bp + _cos_bins(cp, bp)) * bt + it, valid


def _pairs_of_groups(offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All unordered pairs (i < j) of positions inside each group [offsets[g], offsets[g+1]).

    Returns:
        group (q,) local group index, i (q,) and j (q,) absolute positions.
    """
    base = offsets[0]
    off = offsets - base
    sizes = np.diff(off)
    group = np.repeat(np.arange(len(sizes)), sizes)
    local = np.arange(off[-1]) - off[:-1][group]
    count = sizes[group] - 1 - local
    first = np.repeat(np.arange(off[-1]), count)
    within = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    return group[first], base + first, base + first + 1 + within


def _vote(vc: list[np.ndarray], nc: list[np.ndarray], a: np.ndarray, b: np.ndarray, group: np.ndarray,
          n_groups: int, bins: tuple[int, int, int]) -> np.ndarray:
    """Unnormalised (n_groups * dim,) histograms of the pairs (a, b) voting into ``group``."""
    dim = int(np.prod(bins))
    d = [(x[b] - x[a]).astype(_DT) for x in vc]  # float64 difference: exact for nearby points
    na = [x[a] for x in nc]
    nb = [x[b] for x in nc]
    dist = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    c1 = na[0] * d[0] + na[1] * d[1] + na[2] * d[2]
    c2 = nb[0] * d[0] + nb[1] * d[1] + nb[2] * d[2]
    diff = np.abs(c1) - np.abs(c2)
    tie = np.abs(diff) <= _TIE * dist
    swap = (diff < 0) & ~tie
    u = [np.where(swap, y, x) for x, y in zip(na, nb)]
    nt = [np.where(swap, x, y) for x, y in zip(na, nb)]
    ds = [np.where(swap, -x, x) for x in d]
    idx, valid = _oriented_bins(u, nt, ds, np.where(swap, -c2, c1), dist, bins)
    # a tie with c1 = -c2 (sphere, cylinder) gives the same angles in both orientations; with
    # c1 = c2 the other orientation is (alpha, pi - phi, -theta): its mirrored bin gets half
    mirror = tie & (c1 * c2 > 0)
    weight = np.where(mirror, 0.5, 1.0)
    hist = np.bincount(group[valid] * dim + idx[valid], weights=weight[valid], minlength=n_groups * dim)
    e = np.flatnonzero(mirror & valid)
    if len(e):
        _, bp, bt = bins
        ia, ip, it = idx[e] // (bp * bt), (idx[e] // bt) % bp, idx[e] % bt
        other = (ia * bp + (bp - 1 - ip)) * bt + (bt - 1 - it)
        hist += np.bincount(group[e] * dim + other, minlength=n_groups * dim) * 0.5
    return hist


def group_histograms(vertices: np.ndarray, normals: np.ndarray, offsets: np.ndarray, members: np.ndarray,
                     bins: tuple[int, int, int], centres: np.ndarray | None = None) -> np.ndarray:
    """Normalised pair-feature histograms of vertex groups.

    Args:
        vertices, normals: (n, 3) float.
        offsets: (g+1,) int64 and members (M,) int64: group j is ``members[offsets[j]:offsets[j+1]]``.
        bins: (b_alpha, b_phi, b_theta).
        centres: None for all pairs inside each group (PFH); else (g,) vertex per group, and only
            the pairs (centre, member) vote (PCL's SPFH).

    Returns:
        (g, dim) float64 rows summing to 1 (zero rows when no pair is valid).
    """
    v = np.asarray(vertices, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    k, dim = len(offsets) - 1, int(np.prod(bins))
    sizes = np.diff(offsets)
    pairs_per = sizes * (sizes - 1) // 2 if centres is None else sizes
    chunk = np.cumsum(pairs_per) // _CHUNK_PAIRS
    cuts = np.unique(np.concatenate([[0], np.flatnonzero(np.diff(chunk)) + 1, [k]]))
    vc = [np.ascontiguousarray(v[:, c]) for c in range(3)]
    nc = [np.ascontiguousarray(nrm[:, c], dtype=_DT) for c in range(3)]
    hist = np.zeros(k * dim)
    for g0, g1 in zip(cuts[:-1], cuts[1:]):  # chunks of groups: temporaries stay in cache
        if centres is None:
            group, i, j = _pairs_of_groups(offsets[g0:g1 + 1])
            a, b = members[i], members[j]
        else:
            pos = np.arange(offsets[g0], offsets[g1])
            group = np.repeat(np.arange(g1 - g0), sizes[g0:g1])
            a, b = centres[g0 + group], members[pos]
            keep = a != b
            group, a, b = group[keep], a[keep], b[keep]
        hist[g0 * dim:g1 * dim] += _vote(vc, nc, a, b, group, g1 - g0, bins)
    hist = hist.reshape(k, dim)
    total = hist.sum(axis=1, keepdims=True)
    return np.divide(hist, total, out=np.zeros_like(hist), where=total > 0)


def pfh_descriptors(vertices: np.ndarray, normals: np.ndarray, triangles: np.ndarray,
                    keypoints: np.ndarray, *, radius: float, bins: tuple[int, int, int],
                    euclidean_fallback: bool, crack_tol: float | None = None) -> np.ndarray:
    """PFH of every key point.

    Args:
        vertices: (n, 3) float.
        normals: (n, 3) float unit outward vertex normals.
        triangles: (m, 3) int.
        keypoints: (k,) int vertex indices.
        radius: neighbourhood radius r in mm.
        bins: (b_alpha, b_phi, b_theta).
        euclidean_fallback: plain Euclidean ball where the mesh is cracked around the key point.
        crack_tol: see :func:`pfh_neighbourhoods`.

    Returns:
        (k, b_alpha * b_phi * b_theta) float64, rows summing to 1 (zero rows: no valid pair).
    """
    offsets, members, _ = pfh_neighbourhoods(vertices, triangles, keypoints, radius=radius,
                                             euclidean_fallback=euclidean_fallback, crack_tol=crack_tol)
    return group_histograms(vertices, normals, offsets, members, bins)
