"""Casting-engineer measures of a feature mesh (an extension beyond the paper).

Rule-based recognisers (CADEX MTK and the like) describe a rib by its thickness, height, length and
draft, and a boss by its outer and core radius, height and draft. This block measures the same from
the feature's triangle mesh alone (outward normals), so free-form and mesh input work as well as
B-reps. Every value is a ratio or an angle, invariant to rotation, translation and vertex order:

* ``m``, the feature's "up": the normalised area-weighted sum of the triangle normals (walls of a
  protrusion cancel out, its top remains; the least-spread axis when the sum vanishes), or with
  ``up_switch`` below 0.25 a principal direction of the normals that fits them better
  (:func:`ffc_cad.descriptors.upaxis.up_axis`: a boss merged into a wall keeps walls that do not
  cancel). **Walls** are
  the surface whose normal is within ``wall_deg`` of the plane normal to ``m``.
* **axis fit**: the point ``c`` of the plane normal to ``m`` that lies closest to all the walls'
  normal lines (least squares, area-weighted). The walls of a boss, a cored boss or a bore are
  coaxial cylinders, whose normal lines all meet ``c``; a rib's parallel walls give lines that meet
  nowhere. ``roundness`` = RMS distance of the lines from ``c`` over the outer radius.
* **outer / core radius**: a wall point faces outward when its normal points away from ``c``. ``R``
  and ``r`` are the area-weighted median distances from ``c`` of the outward and inward wall points.
* **local thickness**: from each ray source (the key points), a ray into the material (along the
  inward normal) up to ``max_mm`` (:func:`ray_reach_mm`: the thickness histogram's range, or with
  ``Params.casting_reach`` the feature's diameter when that is longer); it stops at the nearest vertex
  within a lateral tolerance whose normal faces the other way (the surface where the ray leaves the
  material). A rib's side gives its thickness, a boss's wall its diameter (or wall thickness when
  cored); a pad's top finds nothing.
* **draft**: the area-weighted median of ``asin(n . m)`` over the walls (positive: the wall leans
  inward as it rises, as a drafted protrusion does).

The values (``N_CASTING`` = 10), each mapped into [0, 1] (ratios ``x`` by ``x / (1 + x)``):

0. wall area fraction; 1. inward (core) share of the wall area; 2. core ratio ``r / R``;
3. roundness (``x/(1+x)``); 4. height over outer diameter ``h / 2R``; 5. draft over 15 degrees,
clipped to [-1, 1] and mapped to [0, 1]; 6. share of rays that hit (the surface encloses material
along them); 7. height over median thickness ``h / t``; 8. thickness over footprint length ``t / a``;
9. thickness spread (interquartile range over median).

Cost: ``O(n log n)`` for the vertex KD-tree and ``O(k min(max_mm / tol, 512))`` queries for ``k`` ray
sources (``tol`` = 1.5 median edges; ``k`` is bounded by ``Params.max_keypoints``, ``n`` by ``Params.max_vertices``).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ffc_cad.descriptors.upaxis import up_axis

__all__ = ["N_CASTING", "CASTING_NAMES", "casting_descriptor", "ray_reach_mm"]

#: names of the values, in order
CASTING_NAMES: tuple[str, ...] = ("wall_fraction", "core_share", "core_ratio", "roundness", "height_over_diameter",
                                  "draft", "ray_hit_share", "height_over_thickness", "thickness_over_length",
                                  "thickness_spread")
N_CASTING = len(CASTING_NAMES)

_CHUNK_QUERIES = 1 << 15  # ray samples per KD-tree query: keeps the temporaries small
_NEAR = 4  # vertices looked at per ray sample
_MAX_STEPS = 512  # samples per ray: beyond this the samples are spaced further apart, so cost stays bounded
_DRAFT_SCALE_DEG = 15.0


def _ratio(x: float) -> float:
    return float(x / (1.0 + x)) if np.isfinite(x) and x > 0 else 0.0


def _weighted_quantile(x: np.ndarray, w: np.ndarray, q: float) -> float:
    """Weighted quantile (lower interpolation) of ``x`` with weights ``w`` (independent of order)."""
    order = np.lexsort((x,))
    xs, ws = x[order], w[order]
    cum = np.cumsum(ws)
    return float(xs[min(int(np.searchsorted(cum, q * cum[-1])), len(xs) - 1)])


def _span(x: np.ndarray, w: np.ndarray) -> float:
    return _weighted_quantile(x, w, 0.98) - _weighted_quantile(x, w, 0.02)


def _up_axis(tri_normals: np.ndarray, areas: np.ndarray, centred: np.ndarray, w: np.ndarray,
             switch: float) -> np.ndarray:
    m = up_axis(tri_normals, areas, switch=switch, tiny=1e-6 * float(areas.sum()))
    if m is None:
        # a closed or symmetric surface: the axis along which the vertices spread least
        _, vecs = np.linalg.eigh((centred * w[:, None]).T @ centred)
        m = vecs[:, 0]
        # the eigenvector's sign is arbitrary: point it to the side holding more area above the centroid
        return m if float(np.sum(w * np.sign(centred @ m))) >= 0 else -m
    return m


def ray_reach_mm(vertices: np.ndarray, th_max_mm: float, reach: float) -> float:
    """How far the thickness rays of a feature run: max(``th_max_mm``, ``reach`` times its diameter).

    Args:
        vertices: (n, 3) float positions of the feature mesh, mm.
        th_max_mm: the thickness histogram's range (``Params.th_max_mm``), the least reach.
        reach: ``Params.casting_reach``; 0 gives ``th_max_mm``.

    Returns:
        The longest ray, mm. The diameter is twice the largest distance from the vertices' mean, which
        is rotation, translation and order invariant and at least the largest vertex-to-vertex distance.
    """
    if reach <= 0:
        return float(th_max_mm)
    v = np.asarray(vertices, dtype=np.float64)
    diameter = 2.0 * float(np.sqrt(((v - v.mean(axis=0)) ** 2).sum(axis=1).max()))
    return max(float(th_max_mm), reach * diameter)


def _local_thickness(p: np.ndarray, n: np.ndarray, sources: np.ndarray, max_mm: float, tol: float) -> np.ndarray:
    """(k,) distance along the inward normal of each source to the surface where the ray leaves (nan: none).

    The ray is sampled every ``tol`` up to ``max_mm``; the vertices within ``tol`` of a sample (a KD-tree
    query, at most ``_NEAR`` each) whose outward normal follows the ray are exits; the nearest exit
    along the ray wins. A ray longer than ``_MAX_STEPS * tol`` is sampled ``_MAX_STEPS`` times, with the
    query ball grown so that consecutive balls still cover every point within ``tol`` of the ray.
    Cost: ``k * min(max_mm / tol, _MAX_STEPS)`` queries, independent of the mesh and feature size.
    """
    tree = cKDTree(p)
    n_steps = int(np.ceil(max_mm / tol))
    step, ball = tol, tol
    if n_steps > _MAX_STEPS:
        n_steps, step = _MAX_STEPS, max_mm / _MAX_STEPS
        ball = float(np.hypot(tol, 0.5 * step))
    steps = np.arange(1, n_steps + 1) * step                                     # (s,)
    out = np.full(len(sources), np.nan)
    chunk = max(1, _CHUNK_QUERIES // len(steps))
    for c0 in range(0, len(sources), chunk):
        src = sources[c0:c0 + chunk]
        d = -n[src]                                                               # (c, 3) into the material
        samples = p[src][:, None, :] + steps[None, :, None] * d[:, None, :]      # (c, s, 3)
        dist, idx = tree.query(samples.reshape(-1, 3), k=_NEAR, distance_upper_bound=ball)
        found = np.isfinite(dist)
        idx = np.where(found, idx, 0).reshape(len(src), -1)                      # (c, s * NEAR)
        found = found.reshape(len(src), -1)
        rel = p[idx] - p[src][:, None, :]
        along = np.einsum("cqk,ck->cq", rel, d)
        lat2 = np.einsum("cqk,cqk->cq", rel, rel) - along ** 2
        leaving = np.einsum("cqk,ck->cq", n[idx], d) > 0.3  # the exit's outward normal follows the ray
        ok = found & leaving & (along > tol) & (along <= max_mm) & (lat2 <= tol * tol)
        best = np.where(ok, along, np.inf).min(axis=1)
        out[c0:c0 + chunk] = np.where(np.isfinite(best), best, np.nan)
    return out


def casting_descriptor(vertices: np.ndarray, triangles: np.ndarray, normals: np.ndarray, sources: np.ndarray, *,
                       max_mm: float, wall_deg: float, up_switch: float) -> np.ndarray:
    """The casting-engineer block of a feature mesh.

    Args:
        vertices: (n, 3) float positions, mm.
        triangles: (t, 3) int vertex indices, counter-clockwise seen from outside.
        normals: (n, 3) float outward unit vertex normals.
        sources: (k,) int vertex indices the thickness rays start from (the key points).
        max_mm: longest ray (the thickness histogram's range).
        wall_deg: a surface whose normal is within this angle of the plane normal to ``m`` is a wall.
        up_switch: see :func:`ffc_cad.descriptors.upaxis.up_axis` (``Params.up_switch``).

    Returns:
        (N_CASTING,) float64 in [0, 1], the values listed in the module docstring.

    Raises:
        ValueError: shapes that do not fit, no triangle of positive area, or no source.
    """
    v = np.asarray(vertices, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    nrm = np.asarray(normals, dtype=np.float64)
    src = np.asarray(sources, dtype=np.int64).ravel()
    if v.ndim != 2 or v.shape[1] != 3 or nrm.shape != v.shape or tri.ndim != 2 or tri.shape[1] != 3:
        raise ValueError("vertices and normals must be (n, 3) and triangles (t, 3)")
    if len(src) == 0 or src.min() < 0 or src.max() >= len(v):
        raise ValueError("sources must be a non-empty list of vertex indices")
    fn = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
    dbl = np.linalg.norm(fn, axis=1)
    if not dbl.sum() > 0:
        raise ValueError("the mesh has no triangle of positive area")
    areas = 0.5 * dbl
    tri_n = np.divide(fn, dbl[:, None], out=np.zeros_like(fn), where=dbl[:, None] > 0)
    w = np.bincount(tri.ravel(), weights=np.repeat(areas / 3.0, 3), minlength=len(v))  # vertex areas
    used = w > 0
    centred = v - (v * w[:, None]).sum(axis=0) / w.sum()
    m = _up_axis(tri_n, areas, centred, w, up_switch)

    height = _span((centred @ m)[used], w[used])
    flat = centred - np.outer(centred @ m, m)
    _, vecs = np.linalg.eigh((flat * w[:, None]).T @ flat)
    e1, e2 = vecs[:, 2], vecs[:, 1]
    length = _span((flat @ e1)[used], w[used])

    cos_m = np.clip(nrm @ m, -1.0, 1.0)
    wall = used & (np.abs(cos_m) <= np.sin(np.radians(wall_deg)))
    wall_area = float(w[wall].sum())
    values = np.zeros(N_CASTING)
    values[0] = wall_area / float(w.sum())
    R = 0.0
    if wall.sum() >= 3 and wall_area > 0:
        p2 = np.column_stack([flat[wall] @ e1, flat[wall] @ e2])
        u2 = np.column_stack([nrm[wall] @ e1, nrm[wall] @ e2])
        u2 /= np.maximum(np.linalg.norm(u2, axis=1, keepdims=True), 1e-12)
        ww = w[wall]
        proj = np.eye(2)[None, :, :] - u2[:, :, None] * u2[:, None, :]   # (q, 2, 2) across each normal line
        a_mat = np.einsum("q,qij->ij", ww, proj)
        b_vec = np.einsum("q,qij,qj->i", ww, proj, p2)
        c0 = (p2 * ww[:, None]).sum(axis=0) / ww.sum()
        ridge = 1e-3 * ww.sum()  # parallel walls meet nowhere: pull c to the walls' centroid
        c = np.linalg.solve(a_mat + ridge * np.eye(2), b_vec + ridge * c0)
        rel = p2 - c
        off = np.einsum("qij,qj->qi", proj, rel)
        residual = float(np.sqrt((ww * np.einsum("qi,qi->q", off, off)).sum() / ww.sum()))
        rho = np.linalg.norm(rel, axis=1)
        outward = np.einsum("qi,qi->q", u2, rel) >= 0
        area_in = float(ww[~outward].sum())
        values[1] = area_in / float(ww.sum())
        if outward.any():
            R = _weighted_quantile(rho[outward], ww[outward], 0.5)
        if (~outward).any() and R > 0:
            values[2] = min(_weighted_quantile(rho[~outward], ww[~outward], 0.5) / R, 1.0)
        scale = R if R > 0 else max(_weighted_quantile(rho, ww, 0.5), 1e-9)
        values[3] = _ratio(residual / scale)
        values[4] = _ratio(height / (2.0 * R)) if R > 0 else 0.0
        draft = _weighted_quantile(np.degrees(np.arcsin(cos_m[wall])), ww, 0.5)
        values[5] = 0.5 * (1.0 + float(np.clip(draft / _DRAFT_SCALE_DEG, -1.0, 1.0)))

    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    tol = 1.5 * float(np.median(np.linalg.norm(v[edges[:, 0]] - v[edges[:, 1]], axis=1)))
    t = _local_thickness(v, nrm, src, max_mm, tol)
    hit = np.isfinite(t)
    values[6] = float(hit.mean())
    if hit.any():
        med = float(np.median(t[hit]))
        q1, q3 = np.percentile(t[hit], [25.0, 75.0])
        values[7] = _ratio(height / med)
        values[8] = _ratio(med / length) if length > 0 else 0.0
        values[9] = _ratio(float(q3 - q1) / med)
    return values
