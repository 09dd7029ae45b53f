"""Stratified, shuffled k-fold splits and the class-size check that precedes them."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from sklearn.model_selection import StratifiedKFold

from ffc_cad.errors import InputError

__all__ = ["Fold", "CLASS_ORDER", "class_order", "check_class_counts", "make_folds"]

#: The paper's class order in its tables; any other label follows, sorted.
CLASS_ORDER: tuple[str, ...] = ("boss", "rib", "other", "others")


@dataclass(frozen=True)
class Fold:
    """One cross-validation split.

    Attributes:
        index: 0-based fold number.
        train: indices of the training features.
        test: indices of the held-out features.
    """

    index: int
    train: np.ndarray
    test: np.ndarray


def class_order(labels: Sequence[str]) -> list[str]:
    """The classes present in ``labels``, in the paper's order (boss, rib, other), then the rest sorted.

    Args:
        labels: one label per feature.

    Returns:
        The distinct labels, ordered.
    """
    present = set(labels)
    head = [c for c in CLASS_ORDER if c in present]
    return head + sorted(present - set(head))


def check_class_counts(labels: Sequence[str], n_folds: int, dataset: object | None = None) -> dict[str, int]:
    """Check that a stratified ``n_folds``-fold split is possible.

    Args:
        labels: one label per feature.
        n_folds: number of folds (>= 2).
        dataset: the dataset folder, named in the message.

    Returns:
        Counts per class, in :func:`class_order`.

    Raises:
        InputError: no features, fewer than two classes, ``n_folds < 2``, or a class with fewer
            members than folds.
    """
    if n_folds < 2:
        raise InputError(f"--folds must be at least 2 (got {n_folds})", dataset)
    if len(labels) == 0:
        raise InputError("dataset holds no labelled features (no *.features.json with labels)", dataset)
    counts = Counter(labels)
    ordered = {c: counts[c] for c in class_order(labels)}
    if len(ordered) < 2:
        only = next(iter(ordered))
        raise InputError(f"dataset holds a single class ({only!r}, {ordered[only]} features); need at least two", dataset)
    small = {c: n for c, n in ordered.items() if n < n_folds}
    if small:
        which = ", ".join(f"{c!r} has {n}" for c, n in small.items())
        all_counts = ", ".join(f"{c}={n}" for c, n in ordered.items())
        raise InputError(
            f"too few features for {n_folds}-fold cross-validation: class {which} "
            f"(need at least {n_folds} per class; counts: {all_counts})",
            dataset,
        )
    return ordered


def make_folds(labels: Sequence[str], n_folds: int = 10, seed: int = 0) -> list[Fold]:
    """Stratified k-fold split, shuffled by ``seed`` (scikit-learn ``StratifiedKFold``).

    Args:
        labels: one label per feature.
        n_folds: number of folds.
        seed: shuffling seed.

    Returns:
        ``n_folds`` folds; the test sets partition ``range(len(labels))``.

    Raises:
        InputError: see :func:`check_class_counts`.
    """
    check_class_counts(labels, n_folds)
    y = np.asarray(labels)
    skf = StratifiedKFold(n_splits=n_folds, shuffle=True, random_state=seed)
    return [
        Fold(i, np.asarray(tr, dtype=np.int64), np.asarray(te, dtype=np.int64))
        for i, (tr, te) in enumerate(skf.split(np.zeros(len(y)), y))
    ]
