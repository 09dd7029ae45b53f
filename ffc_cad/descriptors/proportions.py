"""A global orientation-and-proportion descriptor of a feature (an extension beyond the paper).

The paper's two descriptors miss what tells a pad, dome or step (``other``) from a boss: how much of
the feature faces "up", how much stands as a wall, and how long, wide and tall it is. This block
measures both from the key points alone, invariant to rotation, translation and vertex order:

* ``m`` = the normalised sum of the key point normals. Walls of a protrusion cancel out, its top and
  shoulders remain, so ``m`` is the feature's "up" (falls back to the least-spread axis when the sum
  vanishes); with ``up_switch`` below 0.25, a principal direction of the normals that fits them better
  (:func:`ffc_cad.descriptors.upaxis.up_axis`: a boss merged into a wall keeps walls that do not cancel).
* **orientation histogram** (``n_orient`` bins, odd so that walls, ``n . m = 0``, fall in the middle of
  a bin and not on an edge): the distribution of ``n_j . m`` over [-1, 1]. A boss
  has a peak at 1 (top) and at 0 (its wall, and the hole's); a rib mostly 0; a pad mostly 1; a dome
  spreads evenly.
* **proportions** (3 values): extents are robust spans (2nd to 98th percentile) of the key points
  along ``m`` (height ``h``) and along the principal axes of their projection on the plane normal to
  ``m`` (``a >= b``); the values are ``b / a``, ``h / a`` and ``h / b``, each mapped to [0, 1) by
  ``x / (1 + x)`` so that no single ratio dominates a distance.

Key points are near-uniform on the surface, so every statistic is area-weighted in effect.
"""

from __future__ import annotations

import numpy as np

from ffc_cad.descriptors.upaxis import up_axis

__all__ = ["N_PROPORTIONS", "proportion_descriptor"]

N_PROPORTIONS = 3


def _span(x: np.ndarray) -> float:
    lo, hi = np.percentile(x, [2.0, 98.0])
    return float(hi - lo)


def proportion_descriptor(points: np.ndarray, normals: np.ndarray, *, n_orient: int,
                          up_switch: float) -> np.ndarray:
    """Orientation histogram and proportions of a feature.

    Args:
        points: (k, 3) float key point positions, mm.
        normals: (k, 3) float outward unit normals at the key points.
        n_orient: bins of the orientation histogram over ``n . m`` in [-1, 1].
        up_switch: see :func:`ffc_cad.descriptors.upaxis.up_axis` (``Params.up_switch``).

    Returns:
        (n_orient + 3,) float64: the orientation histogram (sums to 1), then ``b/a``, ``h/a``, ``h/b``
        mapped by ``x / (1 + x)``.

    Raises:
        ValueError: fewer than 3 points or mismatched shapes.
    """
    p = np.asarray(points, dtype=np.float64)
    n = np.asarray(normals, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape != n.shape or len(p) < 3:
        raise ValueError("points and normals must both be (k, 3) with k >= 3")
    centred = p - p.mean(axis=0)
    up = up_axis(n, np.ones(len(n)), switch=up_switch, tiny=1e-6 * len(n))
    if up is None:
        # a closed or symmetric feature: take the axis along which the points spread least
        _, vecs = np.linalg.eigh(centred.T @ centred)
        m = vecs[:, 0]
    else:
        m = up
    cos = np.clip(n @ m, -1.0, 1.0)
    hist, _ = np.histogram(cos, bins=n_orient, range=(-1.0, 1.0))
    hist = hist / hist.sum()

    height = _span(centred @ m)
    flat = centred - np.outer(centred @ m, m)
    _, vecs = np.linalg.eigh(flat.T @ flat)
    a = _span(flat @ vecs[:, 2])
    b = _span(flat @ vecs[:, 1])
    eps = 1e-9
    ratios = np.array([b / max(a, eps), height / max(a, eps), height / max(b, eps)])
    return np.concatenate([hist, ratios / (1.0 + ratios)])
