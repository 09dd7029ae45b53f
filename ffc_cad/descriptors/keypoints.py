"""Key point sampling (paper 3.2): k-means++ seeding, then k-means (Lloyd) over the mesh vertices.

The key point of a cluster is the mesh vertex nearest its centroid.

Speed: sklearn's ``KMeans(500)`` with its default greedy k-means++ over 50k vertices costs seconds.
Here the seeding is the original k-means++ (one candidate per step, ``n_local_trials=1``) on a seeded
stratified uniform subsample, Lloyd runs once (``n_init=1``) on a larger one, then one Lloyd
iteration on all vertices polishes it (see :func:`sample_keypoints`; measured in
``benchmarks/descriptors.py``). All of it runs single-threaded:
sklearn's multi-threaded Lloyd sums per-thread partial centroids in scheduling order, which is not
bitwise reproducible; one thread is, and it is also the fair share of this 2-core machine.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree
from sklearn.cluster import KMeans, kmeans_plusplus
from threadpoolctl import threadpool_limits

from ffc_cad.params import Params

__all__ = ["keypoint_options", "n_keypoints_for", "sample_keypoints"]


def n_keypoints_for(n_vertices: int, params: Params) -> int:
    """N_f = N_v / vertices_per_keypoint, rounded to the nearest integer (half away from zero).

    Args:
        n_vertices: N_v, vertices of the feature mesh.
        params: uses ``vertices_per_keypoint``.

    Returns:
        The number of key points (0 for an empty mesh).
    """
    if n_vertices < 0 or params.vertices_per_keypoint <= 0:
        raise ValueError("n_vertices must be >= 0 and vertices_per_keypoint > 0")
    return int(np.floor(n_vertices / params.vertices_per_keypoint + 0.5))


def keypoint_options(params: Params) -> dict[str, float | int]:
    """The keyword settings of :func:`sample_keypoints` taken from ``params`` (their only home)."""
    return {"seed": params.seed, "max_iter": params.kmeans_max_iter, "tol": params.kmeans_tol,
            "seed_sample": params.kmeans_seed_sample, "lloyd_sample": params.kmeans_lloyd_sample,
            "polish_iter": params.kmeans_polish_iter}


def sample_keypoints(vertices: np.ndarray, n_keypoints: int, *, seed: int, max_iter: int,
                     tol: float, seed_sample: int, lloyd_sample: int, polish_iter: int) -> np.ndarray:
    """Sample ``n_keypoints`` near-uniform key points among the vertices.

    Three steps, all sklearn, single-threaded, float32 on centred coordinates:

    1. k-means++ seeding (original, one candidate per step) on ``seed_sample * k`` vertices;
    2. Lloyd k-means from those seeds on ``lloyd_sample * k`` vertices (a superset of the seeding
       sample), at most ``max_iter`` iterations, relative tolerance ``tol``;
    3. ``polish_iter`` Lloyd iterations on *all* vertices from the step-2 centroids (removes the
       sampling noise of step 2's cluster sizes).

    When ``lloyd_sample * k >= n`` step 2 runs on all vertices and step 3 is skipped.
    The samples are *stratified* uniform samples: one random vertex out of each run of consecutive
    vertices along a Morton (Z-order) curve. Every vertex is equally likely, but the sample density
    fluctuates far less than a plain random sample's, so k-means on it is closer to k-means on all.

    Args:
        vertices: (n, 3) float vertex positions.
        n_keypoints: k, 1 <= k <= n.
        seed: seed of the subsamples and of the k-means++ seeding.
        max_iter: bound on the step-2 Lloyd iterations.
        tol: sklearn's relative centroid-shift tolerance.
        seed_sample: seeding sample size per key point.
        lloyd_sample: step-2 sample size per key point.
        polish_iter: full-data Lloyd iterations (0: none).

    Returns:
        (k,) int64 sorted, unique vertex indices. A vertex nearest to two centroids is given to the
        centroid closest to it (ties: lower centroid index); the other centroid takes its nearest
        vertex not yet taken, so exactly k distinct vertices come back.

    Raises:
        ValueError: k < 1, k > n, or ``vertices`` not (n, 3).
    """
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError("vertices must be (n, 3)")
    n, k = len(v), int(n_keypoints)
    if not 1 <= k <= n:
        raise ValueError(f"n_keypoints must be in [1, {n}], got {k}")
    rng = np.random.default_rng(seed)
    vc = v - v.mean(axis=0)
    x = vc.astype(np.float32)  # centred: float32 keeps its precision
    m = min(n, max(k, lloyd_sample * k))
    lloyd_idx = _stratified(np.argsort(_morton(vc), kind="stable"), m, rng)  # in Morton order
    seed_idx = _stratified(lloyd_idx, min(m, max(k, seed_sample * k)), rng)
    seed_pts = x[np.sort(seed_idx)]
    lloyd_pts = x[np.sort(lloyd_idx)] if m < n else x
    rs = int(rng.integers(2**31 - 1))
    with threadpool_limits(limits=1):
        init, _ = kmeans_plusplus(seed_pts, k, random_state=rs, n_local_trials=1)
        centres = KMeans(n_clusters=k, init=init, n_init=1, max_iter=max_iter, tol=tol,
                         algorithm="lloyd").fit(lloyd_pts).cluster_centers_
        if m < n and polish_iter > 0:
            centres = KMeans(n_clusters=k, init=centres, n_init=1, max_iter=polish_iter, tol=tol,
                             algorithm="lloyd").fit(x).cluster_centers_
    return _nearest_unique(vc, centres.astype(np.float64))


def _morton(x: np.ndarray, bits: int = 10) -> np.ndarray:
    """Morton (Z-order) codes of points (n, 3) quantised to ``bits`` per axis in their bounding cube."""
    span = float(np.ptp(x, axis=0).max()) or 1.0
    q = ((x - x.min(axis=0)) * (((1 << bits) - 1) / span)).astype(np.uint64)
    code = np.zeros(len(x), dtype=np.uint64)
    for b in range(bits):  # 30 vectorised bit moves
        for a in range(3):
            code |= ((q[:, a] >> np.uint64(b)) & np.uint64(1)) << np.uint64(3 * b + a)
    return code


def _stratified(order: np.ndarray, m: int, rng: np.random.Generator) -> np.ndarray:
    """One random element of each of ``m`` consecutive, near-equal runs of ``order`` (order kept)."""
    n = len(order)
    if m >= n:
        return order
    starts = (np.arange(m) * n) // m
    ends = (np.arange(1, m + 1) * n) // m
    return order[starts + (rng.random(m) * (ends - starts)).astype(np.int64)]


def _nearest_unique(v: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Distinct nearest vertices of the centres (see :func:`sample_keypoints`)."""
    k = len(centres)
    tree = cKDTree(v)
    dist, idx = tree.query(centres, k=1)
    order = np.lexsort((np.arange(k), dist))  # closest centre first
    first = np.zeros(k, bool)
    _, pos = np.unique(idx[order], return_index=True)
    first[order[pos]] = True
    if first.all():
        return np.sort(idx).astype(np.int64)
    taken = set(idx[first].tolist())
    for c in order[~first[order]]:  # rare: only the clashing centres
        nn = min(len(v), 16)
        while True:
            _, cand = tree.query(centres[c], k=nn)
            free = [j for j in np.atleast_1d(cand).tolist() if j not in taken]
            if free or nn >= len(v):
                break
            nn = min(len(v), nn * 4)
        idx[c] = free[0]
        taken.add(free[0])
    return np.sort(idx).astype(np.int64)
