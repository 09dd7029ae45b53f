"""Feature classifier (paper 3.5): combined vectors [BoF | TH] and a k-NN majority vote (or another learner)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.neighbors import NearestNeighbors
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import threadpool_limits

from ffc_cad.learning.bof import BagOfFeatures
from ffc_cad.learning.learners import fit_learner, temper
from ffc_cad.learning.vectors import combined_vectors, vector_width
from ffc_cad.params import Params

if TYPE_CHECKING:
    from ffc_cad.descriptors import FeatureDescriptor

__all__ = ["FeatureClassifier"]


class FeatureClassifier(ClassifierMixin, BaseEstimator):
    """k-NN over combined feature vectors ``[bof_weight * b_BF | th_weight * b_TH | shape_weight * b_SH]``.

    Classes are whatever label strings training brings (sorted in ``classes_``); a new class needs
    only labelled examples, no code change.

    With ``params.classifier`` other than ``"knn"`` (:mod:`ffc_cad.learning.learners`), that
    scikit-learn estimator, fitted on the training vectors with a fixed random state, gives the label
    and the votes (its class probabilities); the k-NN below still names the nearest training features.

    Vote: the ``k_neighbors`` nearest training vectors (Euclidean; distance ties in training order)
    each give one vote; the majority wins. A tie between classes goes to the tied class whose
    nearest member among the neighbours comes first (is closest), so the result is deterministic.

    Every setting (N_w, K_N, block weights, codebook seed and restarts) comes from one
    :class:`~ffc_cad.params.Params`, the same object that the descriptors were computed with and
    that the model file stores; ``clone`` and ``get_params``/``set_params`` work on it.

    Args:
        params: the method parameters (None: the documented defaults, ``Params()``).

    Attributes:
        bof_: the fitted :class:`BagOfFeatures` (absent after :meth:`fit_vectors` alone).
        vectors_: (n, d) float64 training vectors.
        labels_: (n,) int64 class index of each training vector.
        classes_: (n_classes,) str, sorted unique labels.
        learner_: the fitted estimator of ``params.classifier``, or None for the k-NN vote.
        feature_ids_: list[str], one id per training feature.
        metadata_: dict, free training metadata saved with the model.
    """

    def __init__(self, params: Params | None = None) -> None:
        self.params = params

    @property
    def params_(self) -> Params:
        """The parameters in force: ``params``, or the defaults when it is None."""
        if self.params is None:
            return Params()
        if not isinstance(self.params, Params):
            raise TypeError(f"params must be a Params, got {type(self.params).__name__}")
        return self.params

    @classmethod
    def from_arrays(cls, params: Params, codebook: np.ndarray, vectors: np.ndarray, labels: np.ndarray,
                    classes: Sequence[str], feature_ids: Sequence[str] | None = None,
                    metadata: dict[str, Any] | None = None) -> "FeatureClassifier":
        """A fitted classifier from its stored parts (what a model file holds).

        Args:
            params: the parameters it was trained with.
            codebook: (n_words, d_pfh) float visual words.
            vectors: (n, d) float training vectors, d = n_words + th_bins (+ shape block).
            labels: (n,) int class index of each training vector.
            classes: the class names, indexed by ``labels``.
            feature_ids: one id per training vector (default "0", "1", ...).
            metadata: free training metadata.

        Returns:
            The fitted classifier (predicts like the one that was saved).

        Raises:
            ValueError: shapes or types that do not fit together or do not fit ``params``.
        """
        codebook = np.asarray(codebook)
        vectors = np.asarray(vectors)
        labels = np.asarray(labels)
        n = len(vectors) if vectors.ndim == 2 else 0
        if not (codebook.ndim == 2 and codebook.dtype.kind == "f" and codebook.shape == (params.n_words, params.pfh_dim)):
            raise ValueError(f"codebook must be (n_words, {params.pfh_dim}) = ({params.n_words}, {params.pfh_dim}) "
                             f"float, got {codebook.shape} {codebook.dtype}")
        if not (vectors.ndim == 2 and vectors.dtype.kind == "f" and n > 0):
            raise ValueError("training vectors must be a non-empty (n, d) float array")
        want = vector_width(params)
        if vectors.shape[1] != want:
            raise ValueError(f"training vectors have {vectors.shape[1]} columns, the parameters give {want}")
        if not (labels.shape == (n,) and labels.dtype.kind in "iu" and len(classes) > 0
                and int(labels.min()) >= 0 and int(labels.max()) < len(classes)):
            raise ValueError("labels must be (n,) integer indices into classes")
        clf = cls(params)
        clf.bof_ = BagOfFeatures.from_codebook(codebook.astype(np.float64), random_state=params.seed,
                                               n_init=params.codebook_n_init)
        clf._set_database(vectors.astype(np.float64), labels.astype(np.int64), np.asarray([str(c) for c in classes]))
        clf.feature_ids_ = [str(i) for i in (feature_ids if feature_ids is not None else range(n))]
        if len(clf.feature_ids_) != n:
            raise ValueError("feature_ids and training vectors differ in length")
        clf.metadata_ = dict(metadata or {})
        return clf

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
        p = self.params_
        self.bof_ = BagOfFeatures(n_words=p.n_words, random_state=p.seed,
                                  n_init=p.codebook_n_init).fit([d.pfh for d in descriptors])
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
            (n, n_words + n_th [+ n_shape] [+ n_casting]) float64
            ``[bof_weight * BoF | th_weight * TH | shape_weight * SH | casting_weight * CE]``.

        Raises:
            ValueError: ``shape_weight`` or ``casting_weight`` is set but a descriptor lacks that block.
        """
        check_is_fitted(self, "bof_")
        bof = self.bof_.transform([d.pfh for d in descriptors])
        th = np.vstack([np.asarray(d.th, dtype=np.float64) for d in descriptors])
        blocks: dict[str, np.ndarray | None] = {"shape": None, "casting": None}
        for name in blocks:
            if getattr(self.params_, f"{name}_weight"):
                if any(getattr(d, name, None) is None for d in descriptors):
                    raise ValueError(f"{name}_weight is set but a descriptor has no {name} block")
                blocks[name] = np.vstack([np.asarray(getattr(d, name), dtype=np.float64) for d in descriptors])
        return combined_vectors(self.params_, bof, th, blocks["shape"], blocks["casting"])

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
        k = min(self.params_.k_neighbors, len(vectors))
        self.nn_ = NearestNeighbors(n_neighbors=k, algorithm="brute").fit(vectors)
        # a single class leaves nothing to learn: the k-NN vote (which then always names it) stands in
        self.learner_ = fit_learner(self.params_, vectors, label_idx) if len(self.classes_) > 1 else None

    @staticmethod
    def _check_label(label: object) -> str:
        if not isinstance(label, str) or not label.strip():
            raise ValueError(f"labels must be non-empty strings, got {label!r}")
        return label.strip()

    def neighbours(self, vectors: np.ndarray) -> np.ndarray:
        """The K_N nearest training features of each combined vector (k-NN's transparency).

        Args:
            vectors: (n, d) float combined vectors (:meth:`transform`).

        Returns:
            (n, K_N) int indices into the training set (``feature_ids_``, ``labels_``), nearest first,
            distance ties by training order.
        """
        check_is_fitted(self, "nn_")
        vectors = np.asarray(vectors, dtype=np.float64)
        if vectors.ndim != 2 or vectors.shape[1] != self.vectors_.shape[1]:
            raise ValueError(f"vectors must be (n, {self.vectors_.shape[1]})")
        dist, ind = self.nn_.kneighbors(vectors)
        order = np.lexsort((ind, dist))
        return np.take_along_axis(ind, order, axis=1)

    def _counts_and_rank(self, vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ind = self.neighbours(vectors)
        lab = self.labels_[ind]  # (n, K)
        n, k = lab.shape
        n_classes = len(self.classes_)
        onehot = lab[:, :, None] == np.arange(n_classes)[None, None, :]  # (n, K, C)
        counts = onehot.sum(axis=1)
        rank = np.where(onehot.any(axis=1), onehot.argmax(axis=1), k)  # first neighbour of each class
        return counts, rank

    def _learner_votes(self, vectors: np.ndarray) -> np.ndarray:
        vectors = np.asarray(vectors, dtype=np.float64)
        if vectors.ndim != 2 or vectors.shape[1] != self.vectors_.shape[1]:
            raise ValueError(f"vectors must be (n, {self.vectors_.shape[1]})")
        with threadpool_limits(limits=1):
            proba = self.learner_.predict_proba(vectors)
        out = np.zeros((len(vectors), len(self.classes_)))
        out[:, np.asarray(self.learner_.classes_, dtype=np.int64)] = proba
        return temper(out, self.params_.vote_temperature)

    def votes_vectors(self, vectors: np.ndarray) -> np.ndarray:
        """Vote fractions of precomputed (n, d) vectors: (n, n_classes) float64.

        The k-NN's neighbour counts over K_N, or the class probabilities of ``learner_``.
        """
        check_is_fitted(self, "nn_")
        if getattr(self, "learner_", None) is not None:
            return self._learner_votes(vectors)
        counts, _ = self._counts_and_rank(vectors)
        return counts / counts.sum(axis=1, keepdims=True)

    def predict_vectors(self, vectors: np.ndarray) -> np.ndarray:
        """Labels of (n, d) vectors: (n,) str.

        k-NN: the majority vote (ties: the class met first among the neighbours); another learner:
        its most probable class (ties: the first in ``classes_``).
        """
        check_is_fitted(self, "nn_")
        if getattr(self, "learner_", None) is not None:
            return self.classes_[np.argmax(self._learner_votes(vectors), axis=1)]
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
