"""The learners that can label a combined vector besides the paper's k-NN vote, built from Params alone.

A model file stores the training vectors, labels and :class:`~ffc_cad.params.Params` (JSON + NumPy,
never a pickled estimator); :func:`make_learner` rebuilds the same unfitted estimator from the
parameters, and fitting it on the stored vectors with the fixed ``random_state`` (``Params.seed``,
one job) gives the same fitted estimator on every load.
"""

from __future__ import annotations

import hashlib
import json
from collections import OrderedDict

import numpy as np
from sklearn.base import ClassifierMixin
from sklearn.calibration import CalibratedClassifierCV
from sklearn.ensemble import HistGradientBoostingClassifier, RandomForestClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from ffc_cad.params import LEARNERS, Params

__all__ = ["KNN", "make_learner", "fit_learner", "temper"]

#: the paper's learner: :class:`ffc_cad.learning.classifier.FeatureClassifier`'s own K_N vote
KNN = LEARNERS[0]
#: scikit-learn's default smallest leaf of gradient boosting
_BOOSTING_LEAF = 20
#: fitted learners by content (parameters, vectors, labels): loading the same model again in one process
#: (tests, a batch worker, the API) reuses the fit instead of repeating it; predicting does not change them
_FITTED: OrderedDict[str, ClassifierMixin] = OrderedDict()
_FITTED_MAX = 4


def make_learner(params: Params, smallest_class: int | None = None) -> ClassifierMixin | None:
    """The unfitted scikit-learn estimator of ``params.classifier`` (None for the k-NN vote).

    Args:
        params: ``classifier`` and its hyper-parameters (``n_estimators``, ``max_features``, ``svm_c``,
            ``learning_rate``), ``seed`` as the random state.
        smallest_class: training features of the rarest class. Gradient boosting's leaves hold at
            least 20 samples (scikit-learn's default) but at most half of this, so that a class added
            with a handful of labelled samples can still be learned (the bundled model's classes have
            240 each: the default holds).

    Returns:
        A fresh estimator with ``predict_proba`` (its class probabilities are the votes), or None.

    Raises:
        ValueError: an unknown ``params.classifier``.
    """
    name = params.classifier
    if name == KNN:
        return None
    if name == "random-forest":
        return RandomForestClassifier(n_estimators=params.n_estimators,
                                      max_features=params.max_features or "sqrt",
                                      random_state=params.seed, n_jobs=1)
    if name == "svm":
        # Platt scaling on an internal (unshuffled, so deterministic) 5-fold CV gives the probabilities
        return make_pipeline(StandardScaler(), CalibratedClassifierCV(SVC(C=params.svm_c, gamma="scale"),
                                                                      method="sigmoid", ensemble=False))
    if name == "gradient-boosting":
        leaf = _BOOSTING_LEAF if smallest_class is None else max(1, min(_BOOSTING_LEAF, smallest_class // 2))
        return HistGradientBoostingClassifier(max_iter=params.n_estimators, learning_rate=params.learning_rate,
                                              min_samples_leaf=leaf, early_stopping=False, random_state=params.seed)
    raise ValueError(f"unknown classifier {name!r} (expected one of {', '.join(LEARNERS)})")


def fit_learner(params: Params, vectors: np.ndarray, labels: np.ndarray) -> ClassifierMixin | None:
    """:func:`make_learner` fitted on ``vectors`` and ``labels`` (one thread), or None for the k-NN vote.

    The fit is deterministic (fixed random state), so a learner already fitted in this process on the
    same parameters and arrays is returned instead of fitting again.

    Args:
        params: the learner and its hyper-parameters.
        vectors: (n, d) float training vectors.
        labels: (n,) int class indices (at least two classes).

    Returns:
        The fitted estimator, or None when ``params.classifier`` is the k-NN vote.
    """
    from threadpoolctl import threadpool_limits

    if params.classifier == KNN:
        return None
    vectors = np.ascontiguousarray(vectors, dtype=np.float64)
    labels = np.ascontiguousarray(labels, dtype=np.int64)
    h = hashlib.sha256(json.dumps(params.to_dict(), sort_keys=True).encode())
    h.update(str(vectors.shape).encode() + vectors.tobytes() + labels.tobytes())
    key = h.hexdigest()
    if key in _FITTED:
        _FITTED.move_to_end(key)
        return _FITTED[key]
    learner = make_learner(params, smallest_class=int(np.bincount(labels).min()))
    # one thread: OpenMP's default (a thread per CPU) made a boosting fit 15x slower on a shared 2-core
    # machine, and every model load fits it again
    with threadpool_limits(limits=1):
        learner.fit(vectors, labels)
    _FITTED[key] = learner
    while len(_FITTED) > _FITTED_MAX:
        _FITTED.popitem(last=False)
    return learner


def temper(proba: np.ndarray, temperature: float) -> np.ndarray:
    """Temperature-scaled class probabilities: p^(1/T) over their row sum.

    Args:
        proba: (n, C) float class probabilities (rows sum to 1).
        temperature: T > 0; 1 returns ``proba`` itself, T > 1 moves the rows towards uniform.

    Returns:
        (n, C) float rows summing to 1, with the order of each row's entries (so its argmax) unchanged.
    """
    if temperature == 1.0:
        return proba
    # in logs, so that 1e-300 ** (1/T) neither underflows to a zero row nor loses the order of small votes
    logp = np.log(np.clip(proba, 1e-300, None)) / temperature
    logp -= logp.max(axis=1, keepdims=True)
    out = np.exp(logp)
    out[proba <= 0] = 0.0
    return out / out.sum(axis=1, keepdims=True)
