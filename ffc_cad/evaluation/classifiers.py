"""The classifiers compared on the same folds and vectors.

``knn`` is the shipped one: :class:`ffc_cad.learning.classifier.FeatureClassifier`'s own k-NN vote
(K_N nearest neighbours, Euclidean, majority vote, ties to the nearest class: the paper's rule),
applied to the precomputed vectors of a fold. The others are candidates to beat it.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.ensemble import RandomForestClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from ffc_cad.learning.classifier import FeatureClassifier
from ffc_cad.learning.learners import KNN
from ffc_cad.params import Params

__all__ = ["PAPER_CLASSIFIER", "SHIPPED_LEARNER", "CLASSIFIERS", "ShippedKNN", "ShippedLearner", "make_classifier",
           "cap_neighbors"]

PAPER_CLASSIFIER = "knn"
#: the learner the parameters name (``Params.classifier``), as the shipped FeatureClassifier fits it
SHIPPED_LEARNER = "shipped"


class ShippedKNN(ClassifierMixin, BaseEstimator):
    """The shipped k-NN vote on precomputed vectors (``FeatureClassifier.fit_vectors``/``predict_vectors``).

    Args:
        params: the parameters (K_N) of the vote.
    """

    def __init__(self, params: Params) -> None:
        self.params = params

    def fit(self, X: np.ndarray, y: np.ndarray) -> "ShippedKNN":
        # the k-NN vote whatever learner the parameters ship with (that one is the "shipped" row)
        self.clf_ = FeatureClassifier(replace(self.params, classifier=KNN)).fit_vectors(X, [str(v) for v in y])
        self.classes_ = self.clf_.classes_
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        return self.clf_.predict_vectors(X)


class ShippedLearner(ClassifierMixin, BaseEstimator):
    """The shipped FeatureClassifier on precomputed vectors, with the learner ``params.classifier`` names.

    Args:
        params: the parameters (learner and its hyper-parameters, K_N).
    """

    def __init__(self, params: Params) -> None:
        self.params = params

    def fit(self, X: np.ndarray, y: np.ndarray) -> "ShippedLearner":
        self.clf_ = FeatureClassifier(self.params).fit_vectors(X, [str(v) for v in y])
        self.classes_ = self.clf_.classes_
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        return self.clf_.predict_vectors(X)


def _knn_distance(p: Params) -> ClassifierMixin:
    return KNeighborsClassifier(n_neighbors=max(p.k_neighbors, 5), weights="distance")


def _knn_std(p: Params) -> ClassifierMixin:
    return make_pipeline(StandardScaler(), KNeighborsClassifier(n_neighbors=p.k_neighbors))


def _svm(p: Params) -> ClassifierMixin:
    return make_pipeline(StandardScaler(), SVC(C=10.0, gamma="scale", random_state=p.seed))


def _svm_balanced(p: Params) -> ClassifierMixin:
    return make_pipeline(StandardScaler(), SVC(C=10.0, gamma="scale", class_weight="balanced", random_state=p.seed))


def _rf_balanced(p: Params) -> ClassifierMixin:
    return RandomForestClassifier(n_estimators=200, class_weight="balanced_subsample", random_state=p.seed, n_jobs=1)


def _logreg_balanced(p: Params) -> ClassifierMixin:
    return make_pipeline(StandardScaler(), LogisticRegression(C=1.0, class_weight="balanced", max_iter=5000))


def _rf(p: Params) -> ClassifierMixin:
    return RandomForestClassifier(n_estimators=200, random_state=p.seed, n_jobs=1)


def _logreg(p: Params) -> ClassifierMixin:
    return make_pipeline(StandardScaler(), LogisticRegression(C=1.0, max_iter=5000))


#: name -> (factory(params), description)
CLASSIFIERS: dict[str, tuple[Callable[[Params], ClassifierMixin], str]] = {
    "knn": (ShippedKNN, "k-NN, K_N neighbours, majority vote (paper; the shipped FeatureClassifier's vote)"),
    SHIPPED_LEARNER: (ShippedLearner, "the learner of the parameters (Params.classifier), as FeatureClassifier fits it"),
    "knn-distance": (_knn_distance, "k-NN, max(K_N, 5) neighbours, distance-weighted"),
    "knn-std": (_knn_std, "k-NN, K_N neighbours, on standardised vectors"),
    "svm-rbf": (_svm, "SVM, RBF kernel, C=10, standardised"),
    "svm-rbf-balanced": (_svm_balanced, "SVM, RBF kernel, C=10, standardised, class weights 1/frequency"),
    "random-forest": (_rf, "random forest, 200 trees"),
    "random-forest-balanced": (_rf_balanced, "random forest, 200 trees, balanced subsample weights"),
    "logreg": (_logreg, "logistic regression, standardised"),
    "logreg-balanced": (_logreg_balanced, "logistic regression, standardised, class weights 1/frequency"),
}


def make_classifier(name: str, params: Params) -> ClassifierMixin:
    """A fresh, unfitted scikit-learn classifier.

    Args:
        name: a key of :data:`CLASSIFIERS`.
        params: K_N (``k_neighbors``) of the k-NN variants and the random state (``seed``).

    Returns:
        The estimator.

    Raises:
        ValueError: unknown name.
    """
    try:
        factory = CLASSIFIERS[name][0]
    except KeyError:
        raise ValueError(f"unknown classifier {name!r} (expected one of {', '.join(CLASSIFIERS)})") from None
    return factory(params)


def cap_neighbors(clf: ClassifierMixin, n_train: int) -> ClassifierMixin:
    """Lower any ``n_neighbors`` of ``clf`` (or of a pipeline step) to the training-set size.

    Args:
        clf: an unfitted estimator.
        n_train: number of training vectors.

    Returns:
        ``clf`` (changed in place).
    """
    changes = {k: min(int(v), max(int(n_train), 1)) for k, v in clf.get_params().items()
               if k.endswith("n_neighbors") and isinstance(v, int) and v > n_train}
    if changes:
        clf.set_params(**changes)
    return clf
