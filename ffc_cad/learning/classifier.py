"""Feature classifier (paper 3.5): combined vectors [BoF | TH] and a k-NN majority vote."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.neighbors import NearestNeighbors
from sklearn.utils.validation import check_is_fitted

from ffc_cad.learning.bof import BagOfFeatures

if TYPE_CHECKING:
    from ffc_cad.descriptors import FeatureDescriptor

__all__ = ["FeatureClassifier"]


class FeatureClassifier(ClassifierMixin, BaseEstimator):
    """k-NN over combined feature vectors ``[bof_weight * b_BF | th_weight * b_TH | shape_weight * b_SH]``.

    Classes are whatever label strings training brings (sorted in ``classes_``); a new class needs
    only labelled examples, no code change.

    Vote: the ``k_neighbors`` nearest training vectors (Euclidean; distance ties in training order)
    each give one vote; the majority wins. A tie between classes goes to the tied class whose
    nearest member among the neighbours comes first (is closest), so the result is deterministic.

    Args:
        n_words: N_w of the BoF codebook.
        k_neighbors: K_N of the vote (capped at the training set size).
        th_weight: factor on the TH part of the combined vector (0: BoF only).
        bof_weight: factor on the BoF part (0: TH only).
        shape_weight: factor on the orientation-and-proportion block
            (:mod:`ffc_cad.descriptors.proportions`, an extension beyond the paper); 0 leaves it out
            (the paper's vector).
        random_state: seed of the codebook k-means.
        n_init: codebook k-means restarts.
        params: descriptor parameters (``Params.to_dict()``) carried into the model file.

    Attributes:
        bof_: the fitted :class:`BagOfFeatures` (absent after :meth:`fit_vectors` alone).
        vectors_: (n, d) float64 training vectors.
        labels_: (n,) int64 class index of each training vector.
        classes_: (n_classes,) str, sorted unique labels.
        feature_ids_: list[str], one id per training feature.
        metadata_: dict, free training metadata saved with the model.
    """

    def __init__(self, n_words: int = 10, k_neighbors: int = 3, th_weight: float = 1.0, bof_weight: float = 1.0,
                 random_state: int = 0, n_init: int = 2, params: dict | None = None,
                 shape_weight: float = 0.0) -> None:
        self.n_words = n_words
        self.k_neighbors = k_neighbors
        self.th_weight = th_weight
        self.bof_weight = bof_weight
        self.random_state = random_state
        self.n_init = n_init
        self.params = params
        self.shape_weight = shape_weight

    # -- descriptor level ------------------------------------------------------------------------
    def fit(self, descriptors: Sequence["FeatureDescriptor"], labels: Sequence[str],
            feature_ids: Sequence[str] | None = None, metadata: dict[str, Any] | None = None) -> "FeatureClassifier":
        """Fit the codebook on the training PFHs, then the k-NN database.

        Args:
            descriptors: one :class:`FeatureDescriptor` per training feature.
            labels: one non-empty label string per feature.
            feature_ids: optional ids saved with the model (default "0", "1", ...).
            metadata: optional JSON-ready dict saved with the model.

        Returns:
            self.

        Raises:
            ValueError: lengths differ, no features, or a label is not a non-empty string.
        """
        if len(descriptors) != len(labels):
            raise ValueError("descriptors and labels differ in length")
        self.bof_ = BagOfFeatures(n_words=self.n_words, random_state=self.random_state,
                                  n_init=self.n_init).fit([d.pfh for d in descriptors])
        self.fit_vectors(self.transform(descriptors), labels)
        self.feature_ids_ = [str(i) for i in (feature_ids if feature_ids is not None else range(len(labels)))]
        if len(self.feature_ids_) != len(labels):
            raise ValueError("feature_ids and labels differ in length")
        self.metadata_ = dict(metadata or {})
        return self

    def transform(self, descriptors: Sequence["FeatureDescriptor"]) -> np.ndarray:
        """Combined vectors of descriptors.

        Args:
            descriptors: list of :class:`FeatureDescriptor`.

        Returns:
            (n, n_words + n_th [+ n_shape]) float64 ``[bof_weight * BoF | th_weight * TH | shape_weight * SH]``.

        Raises:
            ValueError: ``shape_weight`` is set but a descriptor has no ``shape`` block.
        """
        check_is_fitted(self, "bof_")
        bof = self.bof_.transform([d.pfh for d in descriptors])
        th = np.vstack([np.asarray(d.th, dtype=np.float64) for d in descriptors])
        shape = None
        if self.shape_weight:
            if any(getattr(d, "shape", None) is None for d in descriptors):
                raise ValueError("shape_weight is set but a descriptor has no shape block")
            shape = np.vstack([np.asarray(d.shape, dtype=np.float64) for d in descriptors])
        return self.combine(bof, th, shape)

    def combine(self, bof: np.ndarray, th: np.ndarray, shape: np.ndarray | None = None) -> np.ndarray:
        """``[bof_weight * bof | th_weight * th | shape_weight * shape]``.

        Args:
            bof: (n, n_words) word histograms.
            th: (n, n_th) thickness histograms.
            shape: (n, n_shape) proportion blocks; used only when ``shape_weight`` is not 0.

        Returns:
            (n, d) float64 combined vectors.
        """
        blocks = [self.bof_weight * np.asarray(bof, np.float64), self.th_weight * np.asarray(th, np.float64)]
        if self.shape_weight:
            if shape is None:
                raise ValueError("shape_weight is set: the shape block is needed")
            blocks.append(self.shape_weight * np.asarray(shape, np.float64))
        return np.hstack(blocks)

    def predict(self, descriptors: Sequence["FeatureDescriptor"]) -> np.ndarray:
        """Class label of each feature: (n,) str array."""
        return self.predict_vectors(self.transform(descriptors))

    def votes(self, descriptors: Sequence["FeatureDescriptor"]) -> np.ndarray:
        """Vote fractions (the confidence): (n, n_classes) float64, rows sum to 1, columns = ``classes_``."""
        return self.votes_vectors(self.transform(descriptors))

    # -- vector level (reuse precomputed vectors across folds) -----------------------------------
    def fit_vectors(self, vectors: np.ndarray, labels: Sequence[str]) -> "FeatureClassifier":
        """Fit only the k-NN database on precomputed (n, d) vectors; the codebook is left alone.

        Returns:
            self.
        """
        vectors = np.asarray(vectors, dtype=np.float64)
        labels_arr = np.asarray([self._check_label(lab) for lab in labels], dtype=str)
        if vectors.ndim != 2 or len(vectors) != len(labels_arr) or len(vectors) == 0:
            raise ValueError("vectors must be (n, d) with n == len(labels) > 0")
        classes, idx = np.unique(labels_arr, return_inverse=True)
        self._set_database(vectors, idx.astype(np.int64), classes)
        self.feature_ids_ = [str(i) for i in range(len(vectors))]
        self.metadata_ = {}
        return self

    def _set_database(self, vectors: np.ndarray, label_idx: np.ndarray, classes: np.ndarray) -> None:
        self.vectors_ = vectors
        self.labels_ = label_idx
        self.classes_ = np.asarray(classes, dtype=str)
        self.n_features_in_ = vectors.shape[1]
        self.nn_ = NearestNeighbors(n_neighbors=min(self.k_neighbors, len(vectors)), algorithm="brute").fit(vectors)

    @staticmethod
    def _check_label(label: object) -> str:
        if not isinstance(label, str) or not label.strip():
            raise ValueError(f"labels must be non-empty strings, got {label!r}")
        return label.strip()

    def _neighbours(self, vectors: np.ndarray) -> np.ndarray:
        """(n, K) training indices of the neighbours, nearest first, distance ties by training order."""
        check_is_fitted(self, "nn_")
        vectors = np.asarray(vectors, dtype=np.float64)
        if vectors.ndim != 2 or vectors.shape[1] != self.vectors_.shape[1]:
            raise ValueError(f"vectors must be (n, {self.vectors_.shape[1]})")
        dist, ind = self.nn_.kneighbors(vectors)
        order = np.lexsort((ind, dist))
        return np.take_along_axis(ind, order, axis=1)

    def _counts_and_rank(self, vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ind = self._neighbours(vectors)
        lab = self.labels_[ind]  # (n, K)
        n, k = lab.shape
        n_classes = len(self.classes_)
        onehot = lab[:, :, None] == np.arange(n_classes)[None, None, :]  # (n, K, C)
        counts = onehot.sum(axis=1)
        rank = np.where(onehot.any(axis=1), onehot.argmax(axis=1), k)  # first neighbour of each class
        return counts, rank

    def votes_vectors(self, vectors: np.ndarray) -> np.ndarray:
        """Vote fractions of precomputed (n, d) vectors: (n, n_classes) float64."""
        counts, _ = self._counts_and_rank(vectors)
        return counts / counts.sum(axis=1, keepdims=True)

    def predict_vectors(self, vectors: np.ndarray) -> np.ndarray:
        """Majority vote (ties: the class met first among the neighbours) of (n, d) vectors: (n,) str."""
        counts, rank = self._counts_and_rank(vectors)
        k = self.nn_.n_neighbors
        return self.classes_[np.argmax(counts * (k + 1) + (k - rank), axis=1)]

    def decide(self, votes: np.ndarray, vectors: np.ndarray) -> np.ndarray:
        """Labels for votes already computed by :meth:`votes_vectors` of the same ``vectors``.

        Same answer as :meth:`predict_vectors` (a vote tie needs the neighbour order, so the
        vectors are needed; ``votes.argmax()`` alone would break ties by class order instead).

        Args:
            votes: (n, n_classes) vote fractions.
            vectors: (n, d) the combined vectors they came from.

        Returns:
            (n,) str labels.
        """
        if np.shape(votes) != (len(vectors), len(self.classes_)):
            raise ValueError("votes must be (n, n_classes) for the n vectors")
        return self.predict_vectors(vectors)

    # -- model files -----------------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Write the model file (see :func:`ffc_cad.learning.modelio.save_model`)."""
        from ffc_cad.learning.modelio import save_model

        save_model(self, path)

    @classmethod
    def load(cls, path: str | Path) -> "FeatureClassifier":
        """Read a model file (see :func:`ffc_cad.learning.modelio.load_model`)."""
        from ffc_cad.learning.modelio import load_model

        return load_model(path)
