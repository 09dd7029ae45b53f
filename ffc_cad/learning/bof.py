"""Bag of features (paper 3.3): a k-means codebook of local descriptors and word histograms."""

from __future__ import annotations

from typing import Sequence

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.cluster import KMeans
from sklearn.metrics import pairwise_distances_argmin
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import threadpool_limits

__all__ = ["BagOfFeatures"]


def _as_list(X: Sequence[np.ndarray]) -> list[np.ndarray]:
    out = [np.asarray(q, dtype=np.float64) for q in X]
    if not out:
        raise ValueError("no features given")
    for q in out:
        if q.ndim != 2 or len(q) == 0:
            raise ValueError("every feature must be a non-empty (k_i, d) array")
    if len({q.shape[1] for q in out}) != 1:
        raise ValueError("all features must have the same descriptor dimension d")
    return out


class BagOfFeatures(TransformerMixin, BaseEstimator):
    """Codebook of ``n_words`` visual words over per-feature descriptor sets.

    Args:
        n_words: N_w, the number of visual words (k-means clusters).
        random_state: seed of the k-means++ initialisations.
        n_init: k-means restarts (the best inertia is kept).

    Attributes:
        codebook_: (n_words, d) float64 word centroids.
        n_features_in_: d.
    """

    def __init__(self, n_words: int, random_state: int, n_init: int) -> None:
        self.n_words = n_words
        self.random_state = random_state
        self.n_init = n_init

    @classmethod
    def from_codebook(cls, codebook: np.ndarray, random_state: int, n_init: int) -> "BagOfFeatures":
        """A fitted transformer from stored words.

        Args:
            codebook: (n_words, d) float word centroids.
            random_state: the seed it was fitted with (kept for ``get_params``).
            n_init: the restarts it was fitted with.

        Returns:
            The fitted :class:`BagOfFeatures`.
        """
        codebook = np.asarray(codebook, dtype=np.float64)
        if codebook.ndim != 2 or len(codebook) == 0:
            raise ValueError("a codebook must be a non-empty (n_words, d) array")
        bof = cls(n_words=len(codebook), random_state=random_state, n_init=n_init)
        bof.codebook_ = codebook
        bof.n_features_in_ = codebook.shape[1]
        return bof

    def fit(self, X: Sequence[np.ndarray], y: object = None) -> "BagOfFeatures":
        """k-means over all stacked descriptors.

        Args:
            X: list of (k_i, d) float arrays, one per feature.
            y: ignored.

        Returns:
            self.

        Raises:
            ValueError: empty input, ragged d, or fewer descriptors than n_words.
        """
        stacked = np.concatenate(_as_list(X))
        if len(stacked) < self.n_words:
            raise ValueError(f"{len(stacked)} descriptors cannot make {self.n_words} words")
        # single thread: bitwise-reproducible sums (see descriptors.keypoints); float32: ~1.7x faster
        with threadpool_limits(limits=1):
            km = KMeans(n_clusters=self.n_words, n_init=self.n_init, random_state=self.random_state,
                        algorithm="lloyd").fit(stacked.astype(np.float32))
        self.codebook_ = km.cluster_centers_.astype(np.float64)
        self.n_features_in_ = stacked.shape[1]
        return self

    def assign(self, q: np.ndarray) -> np.ndarray:
        """Nearest word of each descriptor.

        Args:
            q: (k, d) float descriptors.

        Returns:
            (k,) int64 word indices (ties: the lower index).
        """
        check_is_fitted(self, "codebook_")
        q = np.asarray(q, dtype=np.float64)
        if q.ndim != 2 or q.shape[1] != self.codebook_.shape[1]:
            raise ValueError(f"descriptors must be (k, {self.codebook_.shape[1]})")
        return pairwise_distances_argmin(q, self.codebook_).astype(np.int64)

    def transform(self, X: Sequence[np.ndarray]) -> np.ndarray:
        """Normalised word histograms.

        Args:
            X: list of (k_i, d) float arrays.

        Returns:
            (n, n_words) float64, rows summing to 1.
        """
        check_is_fitted(self, "codebook_")
        rows = [np.bincount(self.assign(q), minlength=len(self.codebook_)) / len(q) for q in _as_list(X)]
        return np.vstack(rows).astype(np.float64)
