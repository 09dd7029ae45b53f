"""Apply another classifier recipe (K_N, block weights, learner) to a trained model without retraining.

A model stores its codebook and its training vectors ``[w_b·BoF | w_t·TH | w_s·shape | w_c·casting]``.
K_N, the block weights and the learner do not change the codebook or the descriptors, so a model with
other values of them is the same codebook with the stored blocks re-scaled (a block can be dropped,
not added) and the learner fitted again on them. Anything that
changes the descriptors or the codebook (N_w, seeds, TH range or sign, mesh, key points) needs
``ffc train``.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from ffc_cad.learning.classifier import FeatureClassifier
from ffc_cad.learning.vectors import block_layout
from ffc_cad.params import CLASSIFIER_FIELDS, Params

__all__ = ["RECIPE_FIELDS", "with_recipe"]

#: the fields that :func:`with_recipe` may change: the classifier's, except the codebook's (N_w, restarts)
RECIPE_FIELDS: tuple[str, ...] = tuple(f for f in CLASSIFIER_FIELDS if f not in ("n_words", "codebook_n_init"))


def with_recipe(clf: FeatureClassifier, params: Params) -> FeatureClassifier:
    """The fitted ``clf`` with the K_N and block weights of ``params``.

    Args:
        clf: a fitted classifier with a codebook (e.g. a loaded model).
        params: the new parameters; every field outside :data:`RECIPE_FIELDS` must equal the model's.

    Returns:
        A new fitted classifier; it predicts exactly as one trained with ``params`` on the same data.

    Raises:
        ValueError: a descriptor or codebook setting differs, or a block absent from the model is asked for.
    """
    old = clf.params_
    changed = [f.name for f in fields(Params) if f.name not in RECIPE_FIELDS
               and getattr(old, f.name) != getattr(params, f.name)]
    if changed:
        raise ValueError(f"{', '.join(changed)} change the descriptors or the codebook: retrain with ffc train")
    blocks, start = [], 0
    for (name, w_old, n), (_, w_new, _) in zip(block_layout(old), block_layout(params)):
        if not w_old:
            if w_new:
                raise ValueError(f"the model has no {name} block: retrain with ffc train")
            continue
        if w_new:
            blocks.append(clf.vectors_[:, start:start + n] * (w_new / w_old))
        start += n
    return FeatureClassifier.from_arrays(params, clf.bof_.codebook_, np.hstack(blocks), clf.labels_, clf.classes_,
                                         clf.feature_ids_, clf.metadata_)
