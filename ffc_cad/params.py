"""The method's parameters, with the paper's Table 1 values as defaults.

One frozen, typed object travels through the pipeline and is stored in every model file, so that a
model is always applied with the parameters it was trained with.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from enum import Enum
from typing import Any

__all__ = ["ThicknessSign", "KeypointSampler", "Params"]


class ThicknessSign(str, Enum):
    """Which key point pairs vote in the thickness histogram (paper eq. 3.3).

    With outward normals and ``t = (p_b - p_a)/d``:

    * ``MATERIAL``: the segment a->b leaves ``a`` into the solid and reaches ``b`` from inside
      (``t.n_a < 0`` and ``t.n_b > 0``): wall thickness, a boss's diameter, a rib's thickness.
    * ``AIR``: the segment runs outside the solid (``t.n_a > 0`` and ``t.n_b < 0``): gaps, hole diameters.
    * ``BOTH``: both kinds of pair.

    Each counted pair votes ``|W_ab|`` into the bin of its distance ``d``.
    """

    MATERIAL = "material"
    AIR = "air"
    BOTH = "both"


class KeypointSampler(str, Enum):
    """How key points are drawn from the mesh vertices."""

    KMEANS = "kmeans"  #: the paper's: k-means++ seeding, then k-means; the vertex nearest each centroid


@dataclass(frozen=True)
class Params:
    """All parameters of descriptors and learning.

    Attributes:
        target_edge_mm: target edge length of the dense tessellation (paper: mean edge < 1 mm).
        vertices_per_keypoint: N_v / N_f; the paper's N_f = N_v / 100.
        min_keypoints: a feature gets at least this many key points, however small.
        min_vertices: a feature mesh with fewer vertices is rejected as too small for key points.
        keypoint_sampler: see :class:`KeypointSampler`.
        kmeans_max_iter: Lloyd iterations of the key point k-means.
        pfh_radius_mm: r, the PFH neighbourhood radius.
        pfh_bins: (b_alpha, b_phi, b_theta), N_pfh = product = 375.
        n_words: N_w, visual words in the codebook.
        th_bins: N_th, thickness histogram bins.
        th_max_mm: the thickness histogram spans distances [0, th_max_mm]; longer pairs are dropped.
        th_sign: which pairs vote, see :class:`ThicknessSign`.
        k_neighbors: K_N of the k-NN vote (paper: 3; 5 measured better with our 600 training features).
        seed: seed of every random choice (key point seeding, codebook k-means).
        kmeans_tol: relative tolerance of the key point Lloyd iterations.
        kmeans_seed_sample: k-means++ seeding runs on this many vertices per key point.
        kmeans_lloyd_sample: Lloyd runs on this many vertices per key point ...
        kmeans_polish_iter: ... then this many Lloyd iterations on all vertices.
        pfh_euclidean_fallback: use the plain Euclidean ball where the mesh is cracked around a key point.
        local_descriptor: "pfh" (the paper's) or "fpfh" (its future work: PCL-weighted FPFH on the
            same 375 bins); stored in ``FeatureDescriptor.pfh`` either way.
        orient_bins: bins of the orientation histogram of the proportion descriptor (an extension).
        th_weight: factor on the TH block of the combined vector.
        abstain_below: a feature whose confidence (vote fraction of its label) is below this is marked
            ``uncertain`` in the report (the label stays the best guess); 0 never abstains.
        shape_weight: factor on the orientation-and-proportion block (0: the paper's [BoF | TH]).
    """

    target_edge_mm: float = 0.5
    vertices_per_keypoint: int = 100
    min_keypoints: int = 10
    min_vertices: int = 100
    keypoint_sampler: KeypointSampler = KeypointSampler.KMEANS
    kmeans_max_iter: int = 30
    pfh_radius_mm: float = 2.5
    pfh_bins: tuple[int, int, int] = (5, 5, 15)
    n_words: int = 10
    th_bins: int = 50
    th_max_mm: float = 60.0
    th_sign: ThicknessSign = ThicknessSign.MATERIAL
    k_neighbors: int = 5
    seed: int = 0
    kmeans_tol: float = 1e-3
    kmeans_seed_sample: int = 2
    kmeans_lloyd_sample: int = 16
    kmeans_polish_iter: int = 1
    pfh_euclidean_fallback: bool = True
    local_descriptor: str = "pfh"
    orient_bins: int = 9
    # chosen from the numbers (README, "Evaluation"): the shape block lifts accuracy by 0.07-0.10 on
    # generated sets and on parts of an independent generator; K_N = 5 rather than the paper's 3 is
    # steadier with a 600-feature training set
    th_weight: float = 1.0
    shape_weight: float = 2.0
    # a plurality of fewer than half the neighbours is reported as "uncertain" (not tuned on any test set)
    abstain_below: float = 0.5

    @property
    def pfh_dim(self) -> int:
        a, p, t = self.pfh_bins
        return a * p * t

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict (enums as their values, tuples as lists)."""
        out = asdict(self)
        for k, v in out.items():
            if isinstance(v, Enum):
                out[k] = v.value
            elif isinstance(v, tuple):
                out[k] = list(v)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Params":
        """Inverse of :meth:`to_dict`; unknown keys raise ``ValueError``."""
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
        kw = dict(data)
        if "pfh_bins" in kw:
            kw["pfh_bins"] = tuple(int(b) for b in kw["pfh_bins"])
        if "th_sign" in kw:
            kw["th_sign"] = ThicknessSign(kw["th_sign"])
        if "keypoint_sampler" in kw:
            kw["keypoint_sampler"] = KeypointSampler(kw["keypoint_sampler"])
        return cls(**kw)
