"""Per-fold feature vectors: the codebook is learned from the fold's training PFHs only.

Vector kinds (paper section 3.3-3.4): ``bof`` (normalised visual-word histogram, N_w), ``th``
(thickness histogram, N_th) and ``combined`` = ``[bof | th]``; beyond the paper, ``combined-sqrt``
= ``sqrt([bof | th])`` (Euclidean distance of square-rooted histograms = Hellinger distance), and
``shape`` (:func:`shape_vectors`: key point count and principal extents, not in the paper) alone or
appended to the combined vector (``combined+shape``).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol, Sequence

import numpy as np

__all__ = [
    "VECTOR_KINDS",
    "BoFLike",
    "KMeansCodebook",
    "BoFFactory",
    "default_bof_factory",
    "single_init_bof_factory",
    "FoldVectors",
    "fold_bof_vectors",
    "stack_th",
    "shape_vectors",
    "vectors_of_kind",
]

VECTOR_KINDS: tuple[str, ...] = ("bof", "th", "combined", "combined-sqrt", "shape", "combined+shape")


class BoFLike(Protocol):
    """What the evaluation needs of :class:`ffc_cad.learning.bof.BagOfFeatures`."""

    def fit(self, descriptors: list[np.ndarray]) -> Any: ...

    def transform(self, descriptors: list[np.ndarray]) -> np.ndarray: ...

    def assign(self, q: np.ndarray) -> np.ndarray: ...


BoFFactory = Callable[[int, int], BoFLike]


class KMeansCodebook:
    """k-means codebook used only while ``ffc_cad.learning.bof`` is not importable."""

    def __init__(self, n_words: int, random_state: int = 0) -> None:
        self.n_words, self.random_state = int(n_words), int(random_state)

    def fit(self, descriptors: list[np.ndarray]) -> "KMeansCodebook":
        from sklearn.cluster import KMeans

        x = np.concatenate([np.asarray(d, np.float64) for d in descriptors])
        self._km = KMeans(self.n_words, n_init=1, random_state=self.random_state).fit(x)
        self.codebook_ = self._km.cluster_centers_
        return self

    def assign(self, q: np.ndarray) -> np.ndarray:
        return self._km.predict(np.asarray(q, np.float64))

    def transform(self, descriptors: list[np.ndarray]) -> np.ndarray:
        out = np.zeros((len(descriptors), self.n_words))
        for i, d in enumerate(descriptors):
            h = np.bincount(self.assign(d), minlength=self.n_words).astype(np.float64)
            out[i] = h / max(h.sum(), 1.0)
        return out


def default_bof_factory(n_words: int, random_state: int) -> BoFLike:
    """``BagOfFeatures(n_words, random_state)`` from ``ffc_cad.learning.bof``.

    Args:
        n_words: N_w.
        random_state: codebook k-means seed.

    Returns:
        An unfitted codebook (a local k-means stand-in, with a warning, while the learning
        package is absent).
    """
    try:
        from ffc_cad.learning.bof import BagOfFeatures
    except ImportError:  # pragma: no cover - only before the learning package lands
        warnings.warn("ffc_cad.learning.bof not available; using a local k-means codebook", stacklevel=2)
        return KMeansCodebook(n_words, random_state)
    return BagOfFeatures(n_words=n_words, random_state=random_state)


def single_init_bof_factory(n_words: int, random_state: int) -> BoFLike:
    """Like :func:`default_bof_factory` but with one k-means initialisation (``n_init=1``).

    The Figure-10 sweep fits 14 x 10 x 10 codebooks; a single k-means++ run each keeps it affordable.

    Args:
        n_words: N_w.
        random_state: codebook k-means seed.

    Returns:
        An unfitted codebook.
    """
    try:
        from ffc_cad.learning.bof import BagOfFeatures
    except ImportError:  # pragma: no cover
        return KMeansCodebook(n_words, random_state)
    try:
        return BagOfFeatures(n_words=n_words, random_state=random_state, n_init=1)
    except TypeError:  # pragma: no cover - an older signature without n_init
        return BagOfFeatures(n_words=n_words, random_state=random_state)


@dataclass
class FoldVectors:
    """BoF vectors of one fold for one N_w.

    Attributes:
        n_words: N_w.
        train: (n_train, N_w) BoF vectors of the training features.
        test: (n_test, N_w) BoF vectors of the held-out features.
        codebook_ids: ids of the features whose PFHs the codebook was fitted on (the leakage proof).
        bof: the fitted codebook.
        seconds: ``codebook`` (fit), ``bof_train`` and ``bof_test`` (transform) wall times.
    """

    n_words: int
    train: np.ndarray
    test: np.ndarray
    codebook_ids: list[str]
    bof: BoFLike
    seconds: dict[str, float] = field(default_factory=dict)


def fold_bof_vectors(pfhs: Sequence[np.ndarray], ids: Sequence[str], train: np.ndarray, test: np.ndarray,
                     n_words: int, seed: int, bof_factory: BoFFactory | None = None) -> FoldVectors:
    """Fit a codebook on the training features' PFHs and encode both sides.

    Args:
        pfhs: one (k_i, N_pfh) PFH array per feature.
        ids: feature ids, parallel to ``pfhs``.
        train: training indices (the only PFHs the codebook sees).
        test: held-out indices.
        n_words: N_w.
        seed: codebook seed.
        bof_factory: ``(n_words, random_state) -> codebook``; default :func:`default_bof_factory`.

    Returns:
        The fold's :class:`FoldVectors`.
    """
    factory = bof_factory or default_bof_factory
    bof = factory(int(n_words), int(seed))
    train_pfh = [pfhs[i] for i in train]
    t0 = time.perf_counter()
    bof.fit(train_pfh)
    t1 = time.perf_counter()
    v_train = np.asarray(bof.transform(train_pfh), dtype=np.float64)
    t2 = time.perf_counter()
    v_test = np.asarray(bof.transform([pfhs[i] for i in test]), dtype=np.float64)
    t3 = time.perf_counter()
    return FoldVectors(int(n_words), v_train, v_test, [ids[i] for i in train], bof,
                       {"codebook": t1 - t0, "bof_train": t2 - t1, "bof_test": t3 - t2})


def stack_th(ths: Sequence[np.ndarray]) -> np.ndarray:
    """(n, N_th) matrix of thickness histograms."""
    return np.vstack([np.asarray(t, dtype=np.float64).ravel() for t in ths])


def shape_vectors(keypoint_xyz: Sequence[np.ndarray]) -> np.ndarray:
    """A small global size/shape vector per feature from its key points (an extension, not the paper's).

    ``[log k, log s1, log s2, log s3]`` with ``k`` the key point count (proportional to the area at a
    fixed density) and ``s1 >= s2 >= s3`` the standard deviations of the key points along their
    principal axes (elongation of a rib, compactness of a boss). Meant for standardised classifiers.

    Args:
        keypoint_xyz: (k_i, 3) key point positions per feature.

    Returns:
        (n, 4) float64.
    """
    rows = []
    for p in keypoint_xyz:
        p = np.asarray(p, dtype=np.float64).reshape(-1, 3)
        if len(p) >= 2:
            ev = np.sort(np.linalg.eigvalsh(np.cov((p - p.mean(axis=0)).T)))[::-1]
        else:
            ev = np.zeros(3)
        rows.append([np.log(max(len(p), 1)), *np.log(np.sqrt(np.clip(ev, 0.0, None)) + 1e-3)])
    return np.asarray(rows, dtype=np.float64).reshape(-1, 4)


def vectors_of_kind(kind: str, bof: np.ndarray, th: np.ndarray, th_weight: float = 1.0,
                    shape: np.ndarray | None = None) -> np.ndarray:
    """The paper's vectors: ``bof``, ``th`` or ``combined`` = ``[bof | th]``.

    Args:
        kind: one of :data:`VECTOR_KINDS`.
        bof: (n, N_w) BoF vectors.
        th: (n, N_th) TH vectors, same rows.
        th_weight: factor on the TH block of the combined kinds (``FeatureClassifier.th_weight``).
        shape: (n, 4) :func:`shape_vectors`, needed by the ``shape`` kinds.

    Returns:
        (n, d) vectors.

    Raises:
        ValueError: unknown kind.
    """
    if kind == "bof":
        return bof
    if kind == "th":
        return th
    if kind == "combined":
        return np.hstack([bof, th_weight * th])
    if kind == "combined-sqrt":  # Hellinger embedding: Euclidean distance of sqrt-histograms
        return np.hstack([np.sqrt(np.clip(bof, 0.0, None)), np.sqrt(th_weight) * np.sqrt(np.clip(th, 0.0, None))])
    if kind in ("shape", "combined+shape"):
        if shape is None:
            raise ValueError(f"vector kind {kind!r} needs the shape vectors")
        return shape if kind == "shape" else np.hstack([bof, th_weight * th, shape])
    raise ValueError(f"unknown vector kind {kind!r} (expected one of {', '.join(VECTOR_KINDS)})")
