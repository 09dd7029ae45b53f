"""The method's parameters, with the paper's Table 1 values as defaults.

One frozen, typed object travels through the pipeline and is stored in every model file, so that a
model is always applied with the parameters it was trained with.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from enum import Enum
from typing import Any

__all__ = ["ThicknessSign", "KeypointSampler", "LOCAL_DESCRIPTORS", "LEARNERS", "CLASSIFIER_FIELDS", "ParamsError",
           "Params"]

#: the values of ``Params.local_descriptor``
LOCAL_DESCRIPTORS: tuple[str, ...] = ("pfh", "fpfh")
#: the values of ``Params.classifier`` (:mod:`ffc_cad.learning.learners`)
LEARNERS: tuple[str, ...] = ("knn", "random-forest", "svm", "gradient-boosting")
#: fields that only the codebook and the classifier read: the per-feature descriptors do not depend on them
CLASSIFIER_FIELDS: tuple[str, ...] = ("n_words", "codebook_n_init", "k_neighbors", "bof_weight", "th_weight",
                                      "shape_weight", "casting_weight", "classifier", "n_estimators",
                                      "max_features", "svm_c", "learning_rate", "vote_temperature")


class ParamsError(ValueError):
    """A parameter value out of its range or of the wrong type; ``str(err)`` is one line naming it."""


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
        max_vertices: cap on a feature mesh's vertex count: a feature whose surface would need more at
            ``target_edge_mm`` is meshed with the longer edge that gives about this many
            (:func:`ffc_cad.mesh.sizing.edge_length_for`), so cost stops growing with feature size.
            Vertex normals are exact surface normals, so the coarser mesh samples the same PFH pair
            distribution; BoF and TH are normalised histograms.
        max_keypoints: cap on N_f (the ``vertices_per_keypoint`` rule, then this bound).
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
        bof_weight: factor on the BoF block of the combined vector (0: TH only).
        codebook_n_init: k-means restarts of the BoF codebook (the lowest inertia is kept).
        casting_weight: factor on the casting-engineer block (:mod:`ffc_cad.descriptors.casting`; 0: left out).
        classifier: the learner that labels a combined vector, one of :data:`LEARNERS`: ``"knn"`` (the
            paper's K_N-vote), or a scikit-learn random forest, RBF SVM or histogram gradient boosting
            (:mod:`ffc_cad.learning.learners`); the k-NN still names the nearest training features.
        n_estimators: trees of the random forest; boosting iterations of gradient boosting.
        max_features: random forest: the fraction of the columns tried at each split (0: sqrt(d)).
        svm_c: C of the SVM (RBF kernel, gamma "scale", on standardised vectors).
        learning_rate: learning rate of gradient boosting.
        vote_temperature: the learner's class probabilities p become p^(1/T), normalised, before they are
            reported as ``votes`` (temperature scaling: T > 1 softens, 1 leaves them; the label, the most
            probable class, never changes). The k-NN vote is a neighbour count and is not tempered.
        casting_wall_deg: in the casting-engineer block (:mod:`ffc_cad.descriptors.casting`), a surface
            whose normal is within this angle of the plane normal to the feature's "up" is a wall.
        up_switch: the shape and casting blocks take a feature's "up" from the sum of its normals unless a
            principal direction of the normals is nearer parallel or normal to all of them by this much
            (:mod:`ffc_cad.descriptors.upaxis`). 0.25 or more (the default): always the sum. 0.05 was
            tried and not adopted (``docs/evaluation/trial-up-switch``).
        casting_reach: the casting block's thickness rays run up to max(``th_max_mm``, this times the
            feature's diameter). 0 (before this setting existed): ``th_max_mm`` alone, so a boss or block
            thicker than that finds no exit and reads like a pad's top; 1 (the default) or more: every
            ray can cross the whole feature, which makes the ray values as scale-free as the rest of
            the block.

    Raises:
        ParamsError: on construction, a value out of range or of the wrong type (see :meth:`check`).
    """

    target_edge_mm: float = 0.5
    # 30k vertices is about 6,500 mm2 at 0.5 mm: 96% of the generated training features are smaller
    # (unchanged); it bounds a feature's identification at about 1.5 s of CPU (docs/benchmarks/size_sweep.md)
    max_vertices: int = 30_000
    max_keypoints: int = 300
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
    bof_weight: float = 1.0
    codebook_n_init: int = 2
    casting_wall_deg: float = 30.0
    up_switch: float = 0.25
    # restores the block's scale-freedom for features thicker than th_max_mm; adopted by the nested CV on
    # the training data under a rule written before it ran (docs/evaluation/trial-casting-reach)
    casting_reach: float = 1.0
    # chosen by nested cross-validation on the training data only (benchmarks/select_classifier.py,
    # docs/evaluation/classifier-selection), under the rule written before the tenth model's training set
    # was built (docs/evaluation/tenth-model): grouped by part, gradient boosting 0.936 on the outer folds
    # against the forest shipped until then (300 trees, 0.3 of the columns at a split) 0.907, more than
    # the rule's 4 features; the inner procedure on all the data chose 200 iterations at learning rate
    # 0.2 with the casting block (the eighth model's rule had chosen the forest over it the other way); on
    # the eleventh model's set the same rule kept it (boosting's family 0.935 against it fixed 0.931)
    casting_weight: float = 1.0
    classifier: str = "gradient-boosting"
    n_estimators: int = 200
    max_features: float = 0.3
    svm_c: float = 10.0
    learning_rate: float = 0.2
    # fitted by likelihood to this recipe's out-of-fold probabilities on the training set, folds grouped by
    # feature kind (the same command): the boosting's probabilities are over-confident on unseen kinds
    # (ECE 0.162 untempered, 0.032 tempered with the other folds' T; 4.17 > 1 softens them); by part 2.55
    vote_temperature: float = 4.17

    def __post_init__(self) -> None:
        # enums given by value ("air") become members; anything else is refused with one line
        for name, enum in (("th_sign", ThicknessSign), ("keypoint_sampler", KeypointSampler)):
            value = getattr(self, name)
            if not isinstance(value, enum):
                try:
                    object.__setattr__(self, name, enum(value))
                except (ValueError, TypeError):
                    choices = ", ".join(m.value for m in enum)
                    raise ParamsError(f"{name} must be one of {choices}, got {value!r}") from None
        if isinstance(self.pfh_bins, list):
            object.__setattr__(self, "pfh_bins", tuple(self.pfh_bins))
        self.check()

    def check(self) -> None:
        """Validate every field (called on construction).

        Raises:
            ParamsError: the first bad field, with a one-line reason.
        """
        for name, lo in _INT_MIN.items():
            _check_int(name, getattr(self, name), lo)
        for name, (lo, strict) in _FLOAT_MIN.items():
            _check_float(name, getattr(self, name), lo, strict)
        if not isinstance(self.pfh_euclidean_fallback, bool):
            raise ParamsError(f"pfh_euclidean_fallback must be true or false, got {self.pfh_euclidean_fallback!r}")
        if self.classifier not in LEARNERS:
            raise ParamsError(f"classifier must be one of {', '.join(LEARNERS)}, got {self.classifier!r}")
        if not self.max_features <= 1.0:
            raise ParamsError(f"max_features must be at most 1 (a fraction of the columns), got {self.max_features:g}")
        if self.local_descriptor not in LOCAL_DESCRIPTORS:
            raise ParamsError(f"local_descriptor must be one of {', '.join(LOCAL_DESCRIPTORS)}, "
                              f"got {self.local_descriptor!r}")
        bins = self.pfh_bins
        if not isinstance(bins, tuple) or len(bins) != 3:
            raise ParamsError(f"pfh_bins must be three bin counts (alpha, phi, theta), got {bins!r}")
        for b in bins:
            _check_int("pfh_bins", b, 1)
        if self.orient_bins % 2 == 0:
            # odd, so that walls (n.m = 0) fall in the middle of a bin, not on an edge
            raise ParamsError(f"orient_bins must be odd, got {self.orient_bins}")
        if self.min_vertices < self.min_keypoints:
            raise ParamsError(f"min_vertices ({self.min_vertices}) must be at least min_keypoints "
                              f"({self.min_keypoints})")
        if not self.abstain_below <= 1.0:
            raise ParamsError(f"abstain_below must be at most 1 (a vote fraction), got {self.abstain_below:g}")
        if self.max_keypoints < self.min_keypoints:
            raise ParamsError(f"max_keypoints ({self.max_keypoints}) must be at least min_keypoints "
                              f"({self.min_keypoints})")
        if self.max_vertices < self.min_vertices:
            raise ParamsError(f"max_vertices ({self.max_vertices}) must be at least min_vertices "
                              f"({self.min_vertices})")
        if self.bof_weight == 0 and self.th_weight == 0 and self.shape_weight == 0 and self.casting_weight == 0:
            raise ParamsError("bof_weight, th_weight, shape_weight and casting_weight are all 0: "
                              "the combined vector is empty")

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

    def descriptor_dict(self) -> dict[str, Any]:
        """:meth:`to_dict` without :data:`CLASSIFIER_FIELDS`: equal for parameters that describe alike."""
        return {k: v for k, v in self.to_dict().items() if k not in CLASSIFIER_FIELDS}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Params":
        """Inverse of :meth:`to_dict`.

        Raises:
            ParamsError: an unknown key, or a value :meth:`check` refuses.
        """
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ParamsError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
        return cls(**data)


#: integer fields and their smallest allowed value
_INT_MIN: dict[str, int] = {
    "vertices_per_keypoint": 1, "min_keypoints": 1, "min_vertices": 1, "kmeans_max_iter": 1, "n_words": 1,
    "th_bins": 1, "k_neighbors": 1, "seed": 0, "kmeans_seed_sample": 1, "kmeans_lloyd_sample": 1,
    "kmeans_polish_iter": 0, "orient_bins": 1, "codebook_n_init": 1, "max_vertices": 1, "max_keypoints": 1,
    "n_estimators": 1,
}
#: float fields, their bound and whether the bound itself is excluded
_FLOAT_MIN: dict[str, tuple[float, bool]] = {
    "target_edge_mm": (0.0, True), "pfh_radius_mm": (0.0, True), "th_max_mm": (0.0, True),
    "kmeans_tol": (0.0, False), "casting_wall_deg": (0.0, True), "up_switch": (0.0, False),
    "casting_reach": (0.0, False),
    "casting_weight": (0.0, False), "max_features": (0.0, False), "svm_c": (0.0, True), "learning_rate": (0.0, True),
    "th_weight": (0.0, False), "shape_weight": (0.0, False), "bof_weight": (0.0, False),
    "abstain_below": (0.0, False), "vote_temperature": (0.0, True),
}
_SEED_MAX = 2**32 - 1  # numpy / scikit-learn random states


def _check_int(name: str, value: object, lo: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParamsError(f"{name} must be an integer, got {value!r}")
    if value < lo:
        raise ParamsError(f"{name} must be at least {lo}, got {value}")
    if name == "seed" and value > _SEED_MAX:
        raise ParamsError(f"seed must be at most {_SEED_MAX}, got {value}")


def _check_float(name: str, value: object, lo: float, strict: bool) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParamsError(f"{name} must be a finite number, got {value!r}")
    if value < lo or (strict and value == lo):
        raise ParamsError(f"{name} must be {'greater than' if strict else 'at least'} {lo:g}, got {value:g}")
