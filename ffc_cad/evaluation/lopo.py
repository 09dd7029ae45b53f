"""Leave-one-part-out: the shipped training procedure with each labelled part held out in turn.

The bundled model is trained on generated parts plus a labelled set of real parts. Its accuracy on
those real parts cannot be measured on the model itself (it has seen them); instead, for each real
part P, a model is trained exactly as ``ffc train`` trains it (:meth:`FeatureClassifier.fit` with the
same :class:`~ffc_cad.params.Params`: codebook, vectors and learner all refitted) on the generated
features plus the real features of every other part, and it labels P's features. Grouping is by
part, not by feature, because features of one part (mirror twins, patterns) are near copies.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from ffc_cad.params import Params

__all__ = ["PartFold", "part_of", "part_folds", "leave_one_part_out"]


@dataclass(frozen=True)
class PartFold:
    """One held-out part.

    Attributes:
        part: the part's file name (the ``"<part>#<feature>"`` id prefix).
        test: (m,) int indices of the part's features in the held set.
        train: (n - m,) int indices of every other held-set feature (training, with the base set).
    """

    part: str
    test: np.ndarray
    train: np.ndarray


def part_of(feature_id: str) -> str:
    """The part of a training-loader id ``"<part file>#<feature id>"``."""
    return feature_id.rsplit("#", 1)[0]


def part_folds(ids: Sequence[str]) -> list[PartFold]:
    """One fold per distinct part of ``ids``, in order of first appearance.

    Args:
        ids: ``"<part>#<feature>"`` of each feature (the loader's ids).

    Returns:
        The folds; their ``test`` sets partition ``range(len(ids))``.
    """
    parts = np.asarray([part_of(i) for i in ids], dtype=object)
    order = list(dict.fromkeys(parts.tolist()))
    idx = np.arange(len(ids))
    return [PartFold(p, idx[parts == p], idx[parts != p]) for p in order]


def leave_one_part_out(base: tuple[Sequence[Any], Sequence[str]],
                       held: tuple[Sequence[Any], Sequence[str], Sequence[str]], params: Params,
                       progress: Callable[[int, int, str], None] | None = None) -> dict[str, Any]:
    """Train on ``base`` + all held parts but one, label that one; every held part in turn.

    Args:
        base: ``(descriptors, labels)`` always in training (the generated set).
        held: ``(descriptors, labels, ids)`` of the real parts, ids ``"<part>#<feature>"``.
        params: the training parameters (the shipped ones: this evaluates the shipped procedure).
        progress: called as ``progress(done, total, part)`` after each fold.

    Returns:
        ``{"predicted": (n,) list of str, one per held feature, "folds": [{"part", "n_test", "n_train",
        "train_ids_held"}]}``; ``train_ids_held`` lists the held-set features each fold trained on.
    """
    from ffc_cad.learning.classifier import FeatureClassifier

    base_desc, base_lab = list(base[0]), list(base[1])
    desc, labels, ids = list(held[0]), list(held[1]), list(held[2])
    predicted: list[str] = [""] * len(desc)
    folds = part_folds(ids)
    out = []
    for n, fold in enumerate(folds, start=1):
        clf = FeatureClassifier(params).fit(base_desc + [desc[i] for i in fold.train],
                                            base_lab + [labels[i] for i in fold.train])
        for i, p in zip(fold.test, clf.predict([desc[i] for i in fold.test])):
            predicted[i] = str(p)
        out.append({"part": fold.part, "n_test": int(len(fold.test)), "n_train": len(base_desc) + int(len(fold.train)),
                    "train_ids_held": [ids[i] for i in fold.train]})
        if progress is not None:
            progress(n, len(folds), fold.part)
    return {"predicted": predicted, "folds": out}
