"""Confusion matrices, recall, precision and accuracy, per fold and pooled over folds."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

__all__ = ["confusion", "recall_precision", "ClassificationResult", "summarise"]


def confusion(y_true: Sequence[str], y_pred: Sequence[str], classes: Sequence[str]) -> np.ndarray:
    """Confusion matrix, rows = true class, columns = predicted class (the paper's Table 2 layout).

    Args:
        y_true: true labels.
        y_pred: predicted labels (a label outside ``classes`` is counted in no column).
        classes: the class order.

    Returns:
        (c, c) int matrix.
    """
    idx = {c: i for i, c in enumerate(classes)}
    m = np.zeros((len(classes), len(classes)), dtype=np.int64)
    for t, p in zip(y_true, y_pred):
        if p in idx:
            m[idx[t], idx[p]] += 1
    return m


def recall_precision(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Per-class recall and precision and the accuracy of a confusion matrix.

    Args:
        matrix: (c, c), rows true, columns predicted.

    Returns:
        ``(recall (c,), precision (c,), accuracy)``; a class with no true (or no predicted) member
        gets recall (precision) NaN.
    """
    m = np.asarray(matrix, dtype=np.float64)
    diag = np.diag(m)
    rows, cols = m.sum(axis=1), m.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        recall = np.where(rows > 0, diag / rows, np.nan)
        precision = np.where(cols > 0, diag / cols, np.nan)
    total = m.sum()
    return recall, precision, float(diag.sum() / total) if total else float("nan")


def _mean_std(values: np.ndarray) -> tuple[float, float]:
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0 or np.all(np.isnan(v)):
        return float("nan"), float("nan")
    return float(np.nanmean(v)), float(np.nanstd(v))


@dataclass
class ClassificationResult:
    """Cross-validated result of one (vector, classifier) configuration.

    Attributes:
        name: configuration name.
        classes: class order of every matrix and per-class list.
        confusion: pooled confusion matrix (sum of the fold matrices).
        fold_confusions: one matrix per fold.
        y_pred: out-of-fold prediction per feature.
        config: what was evaluated (vector kind, classifier, N_w, TH variant ...).
        seconds: measured fit/predict times.
    """

    name: str
    classes: list[str]
    confusion: np.ndarray
    fold_confusions: list[np.ndarray]
    y_pred: list[str]
    config: dict[str, Any] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def recall(self) -> np.ndarray:
        return recall_precision(self.confusion)[0]

    @property
    def precision(self) -> np.ndarray:
        return recall_precision(self.confusion)[1]

    @property
    def accuracy(self) -> float:
        """Pooled accuracy (all out-of-fold predictions together)."""
        return recall_precision(self.confusion)[2]

    @property
    def fold_accuracies(self) -> np.ndarray:
        return np.array([recall_precision(m)[2] for m in self.fold_confusions])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: pooled matrix, recall, precision, accuracy and fold mean ± std."""
        fold_rec = np.array([recall_precision(m)[0] for m in self.fold_confusions]).reshape(-1, len(self.classes))
        fold_prec = np.array([recall_precision(m)[1] for m in self.fold_confusions]).reshape(-1, len(self.classes))
        acc_mean, acc_std = _mean_std(self.fold_accuracies)
        return {
            "name": self.name,
            "config": dict(self.config),
            "classes": list(self.classes),
            "confusion": self.confusion.tolist(),
            "fold_confusions": [m.tolist() for m in self.fold_confusions],
            "accuracy": self.accuracy,
            "accuracy_mean": acc_mean,
            "accuracy_std": acc_std,
            "fold_accuracies": self.fold_accuracies.tolist(),
            "recall": _nan_to_none(dict(zip(self.classes, self.recall.tolist()))),
            "precision": _nan_to_none(dict(zip(self.classes, self.precision.tolist()))),
            "recall_mean": _nan_to_none({c: _mean_std(fold_rec[:, i])[0] for i, c in enumerate(self.classes)}),
            "recall_std": _nan_to_none({c: _mean_std(fold_rec[:, i])[1] for i, c in enumerate(self.classes)}),
            "precision_mean": _nan_to_none({c: _mean_std(fold_prec[:, i])[0] for i, c in enumerate(self.classes)}),
            "seconds": dict(self.seconds),
        }


def _nan_to_none(d: dict[str, float]) -> dict[str, float | None]:
    return {k: (None if v is None or (isinstance(v, float) and np.isnan(v)) else float(v)) for k, v in d.items()}


def summarise(y_true: Sequence[str], fold_tests: Sequence[np.ndarray], y_pred: Sequence[str],
              classes: Sequence[str], name: str = "", config: dict[str, Any] | None = None) -> ClassificationResult:
    """Build a :class:`ClassificationResult` from out-of-fold predictions.

    Args:
        y_true: true label per feature.
        fold_tests: the test indices of each fold.
        y_pred: out-of-fold prediction per feature.
        classes: class order.
        name: configuration name.
        config: configuration description.

    Returns:
        The result with pooled and per-fold confusion matrices.
    """
    yt, yp = np.asarray(y_true, dtype=object), np.asarray(y_pred, dtype=object)
    folds = [confusion(yt[t], yp[t], classes) for t in fold_tests]
    return ClassificationResult(name, list(classes), sum(folds, np.zeros((len(classes),) * 2, np.int64)),
                                folds, [str(p) for p in yp], dict(config or {}))
