"""Thickness histogram (paper 3.4, eq. 3.3) over all key point pairs.

For a pair (a, b) with ``d = |p_b - p_a|`` and ``t = (p_b - p_a) / d``::

    W_ab = (t . n_a)(t . n_b) / d^2

The pairs that vote are chosen by :class:`ffc_cad.params.ThicknessSign` (both conditions are
symmetric in a and b, so every unordered pair is tested once). Each voting pair adds ``|W_ab|`` to
bin ``floor(d / max_mm * bins)`` (``d == max_mm`` goes to the last bin; longer pairs and
coincident points are dropped). The histogram is normalised to sum 1, or all zeros when no pair votes.
"""

from __future__ import annotations

import numpy as np

from ffc_cad.params import ThicknessSign

__all__ = ["thickness_histogram"]

_CHUNK = 1 << 16


def thickness_histogram(points: np.ndarray, normals: np.ndarray, *, bins: int, max_mm: float,
                        sign: ThicknessSign | str) -> np.ndarray:
    """Thickness histogram of the key points.

    Args:
        points: (k, 3) float key point positions.
        normals: (k, 3) float unit outward normals.
        bins: N_th, linear bins of d over [0, max_mm].
        max_mm: longest pair distance counted.
        sign: which pairs vote (``ThicknessSign`` or its value).

    Returns:
        (bins,) float64, sum 1 (or all zero when no pair votes).

    Raises:
        ValueError: shapes differ or are not (k, 3); bins < 1; max_mm <= 0.
    """
    p = np.asarray(points, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or nrm.shape != p.shape:
        raise ValueError("points and normals must both be (k, 3)")
    if bins < 1 or max_mm <= 0:
        raise ValueError("bins must be >= 1 and max_mm > 0")
    sign = ThicknessSign(sign)
    k = len(p)
    hist = np.zeros(bins)
    ia, ib = np.triu_indices(k, 1)
    for s in range(0, len(ia), _CHUNK):  # chunks keep the temporaries in cache
        a, b = ia[s:s + _CHUNK], ib[s:s + _CHUNK]
        diff = p[b] - p[a]
        d2 = np.einsum("ij,ij->i", diff, diff)
        d = np.sqrt(d2)
        ok = (d > 0) & (d <= max_mm)
        ta = np.einsum("ij,ij->i", diff, nrm[a])  # d * (t . n_a)
        tb = np.einsum("ij,ij->i", diff, nrm[b])
        if sign is ThicknessSign.MATERIAL:
            ok &= (ta < 0) & (tb > 0)
        elif sign is ThicknessSign.AIR:
            ok &= (ta > 0) & (tb < 0)
        else:
            ok &= ((ta < 0) & (tb > 0)) | ((ta > 0) & (tb < 0))
        d, d2, ta, tb = d[ok], d2[ok], ta[ok], tb[ok]
        w = np.abs(ta * tb) / (d2 * d2)  # (t.n_a)(t.n_b)/d^2 with t = diff / d
        idx = np.minimum((d * (bins / max_mm)).astype(np.int64), bins - 1)
        hist += np.bincount(idx, weights=w, minlength=bins)
    total = hist.sum()
    return hist / total if total > 0 else hist
