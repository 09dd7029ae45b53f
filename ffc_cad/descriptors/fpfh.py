"""Fast point feature histograms (the paper's future work), PCL's weighting, on the PFH bins.

``SPFH(q)``: the histogram of the pairs (q, j), j in ``V(q, r)`` (same neighbourhood, pair
conventions and 5 x 5 x 15 joint bins as :mod:`ffc_cad.descriptors.pfh`), normalised to sum 1.

``FPFH(p) = normalise( sum_{j in V(p, r), |p_j - p| > 0} SPFH(j) / |p_j - p|^2 )``: as PCL's
``FPFHEstimation``, neighbour SPFHs are weighted by the inverse *squared* distance and the query's
own SPFH is left out (Open3D adds it). Unlike PCL, the histogram is the joint 375-bin one, not three
concatenated 11-bin marginals, so it can replace the PFH in the BoF.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix

from ffc_cad.descriptors.pfh import group_histograms, pfh_neighbourhoods

__all__ = ["fpfh_descriptors"]


def fpfh_descriptors(vertices: np.ndarray, normals: np.ndarray, triangles: np.ndarray,
                     keypoints: np.ndarray, *, radius: float, bins: tuple[int, int, int],
                     euclidean_fallback: bool, crack_tol: float | None = None) -> np.ndarray:
    """FPFH of every key point (arguments as :func:`ffc_cad.descriptors.pfh.pfh_descriptors`).

    Returns:
        (k, b_alpha * b_phi * b_theta) float64, rows summing to 1 (zero rows: no valid neighbour).
    """
    v = np.asarray(vertices, dtype=np.float64)
    kp = np.asarray(keypoints, dtype=np.int64)
    kw = dict(radius=radius, euclidean_fallback=euclidean_fallback, crack_tol=crack_tol)
    offsets, members, _ = pfh_neighbourhoods(v, triangles, kp, **kw)
    needed, col = np.unique(members, return_inverse=True)
    off_n, mem_n, _ = pfh_neighbourhoods(v, triangles, needed, **kw)
    spfh = group_histograms(v, normals, off_n, mem_n, bins, centres=needed)
    row = np.repeat(np.arange(len(kp)), np.diff(offsets))
    d2 = np.sum((v[members] - v[kp[row]]) ** 2, axis=1)
    keep = d2 > 0
    weights = csr_matrix((1.0 / d2[keep], (row[keep], col[keep])), shape=(len(kp), len(needed)))
    hist = np.asarray(weights @ spfh)
    total = hist.sum(axis=1, keepdims=True)
    return np.divide(hist, total, out=np.zeros_like(hist), where=total > 0)
