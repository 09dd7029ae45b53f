"""The classifiers compared on the same folds and vectors.

``knn`` is the paper's (K_N nearest neighbours, Euclidean, majority vote); the others are candidates
to beat it.
"""

from __future__ import annotations

from typing import Callable

from sklearn.base import ClassifierMixin
from sklearn.ensemble import RandomForestClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

__all__ = ["PAPER_CLASSIFIER", "CLASSIFIERS", "make_classifier", "cap_neighbors"]

PAPER_CLASSIFIER = "knn"


def _knn(k: int, seed: int) -> ClassifierMixin:
    return KNeighborsClassifier(n_neighbors=k)


def _knn_distance(k: int, seed: int) -> ClassifierMixin:
    return KNeighborsClassifier(n_neighbors=max(k, 5), weights="distance")


def _knn_std(k: int, seed: int) -> ClassifierMixin:
    return make_pipeline(StandardScaler(), KNeighborsClassifier(n_neighbors=k))


def _svm(k: int, seed: int) -> ClassifierMixin:
    return make_pipeline(StandardScaler(), SVC(C=10.0, gamma="scale", random_state=seed))


def _svm_balanced(k: int, seed: int) -> ClassifierMixin:
    return make_pipeline(StandardScaler(), SVC(C=10.0, gamma="scale", class_weight="balanced", random_state=seed))


def _rf_balanced(k: int, seed: int) -> ClassifierMixin:
    return RandomForestClassifier(n_estimators=200, class_weight="balanced_subsample", random_state=seed, n_jobs=1)


def _logreg_balanced(k: int, seed: int) -> ClassifierMixin:
    return make_pipeline(StandardScaler(), LogisticRegression(C=1.0, class_weight="balanced", max_iter=5000))


def _rf(k: int, seed: int) -> ClassifierMixin:
    return RandomForestClassifier(n_estimators=200, random_state=seed, n_jobs=1)


def _logreg(k: int, seed: int) -> ClassifierMixin:
    return make_pipeline(StandardScaler(), LogisticRegression(C=1.0, max_iter=5000))


#: name -> (factory(k_neighbors, seed), description)
CLASSIFIERS: dict[str, tuple[Callable[[int, int], ClassifierMixin], str]] = {
    "knn": (_knn, "k-NN, K_N neighbours, majority vote (paper)"),
    "knn-distance": (_knn_distance, "k-NN, max(K_N, 5) neighbours, distance-weighted"),
    "knn-std": (_knn_std, "k-NN, K_N neighbours, on standardised vectors"),
    "svm-rbf": (_svm, "SVM, RBF kernel, C=10, standardised"),
    "svm-rbf-balanced": (_svm_balanced, "SVM, RBF kernel, C=10, standardised, class weights 1/frequency"),
    "random-forest": (_rf, "random forest, 200 trees"),
    "random-forest-balanced": (_rf_balanced, "random forest, 200 trees, balanced subsample weights"),
    "logreg": (_logreg, "logistic regression, standardised"),
    "logreg-balanced": (_logreg_balanced, "logistic regression, standardised, class weights 1/frequency"),
}


def make_classifier(name: str, k_neighbors: int = 3, seed: int = 0) -> ClassifierMixin:
    """A fresh, unfitted scikit-learn classifier.

    Args:
        name: a key of :data:`CLASSIFIERS`.
        k_neighbors: K_N for the k-NN variants.
        seed: random state.

    Returns:
        The estimator.

    Raises:
        ValueError: unknown name.
    """
    try:
        factory = CLASSIFIERS[name][0]
    except KeyError:
        raise ValueError(f"unknown classifier {name!r} (expected one of {', '.join(CLASSIFIERS)})") from None
    return factory(int(k_neighbors), int(seed))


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
