"""Cross-validation of many (vector, classifier, N_w, TH variant) configurations on the same folds."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from ffc_cad.evaluation.classifiers import cap_neighbors, make_classifier
from ffc_cad.evaluation.data import EvalData
from ffc_cad.evaluation.folds import Fold, class_order
from ffc_cad.evaluation.metrics import ClassificationResult, summarise
from ffc_cad.evaluation.vectors import BoFFactory, FoldVectors, fold_bof_vectors, kind_params, vector_label, vectors_of_kind
from ffc_cad.params import Params

__all__ = ["Config", "CVOutput", "cross_validate"]


@dataclass(frozen=True)
class Config:
    """One evaluated configuration: a vector (a weighting of the shipped combined vector) and a classifier.

    Attributes:
        name: unique name, e.g. ``"combined/knn/Nw10/material-60"``.
        kind: one of :data:`ffc_cad.evaluation.vectors.VECTOR_KINDS`.
        classifier: a key of :data:`ffc_cad.evaluation.classifiers.CLASSIFIERS`.
        n_words: N_w (ignored for ``th``).
        th_weight: factor on the TH block (kinds with a TH block).
        shape_weight: factor on the shape block (kinds with a shape block).
        th_variant: key of the TH variant (``"default"`` = the params' TH).
        group: report section (``table2``, ``classifiers``, ``n_words``, ``th`` ...).
    """

    name: str
    kind: str
    classifier: str
    n_words: int
    th_weight: float
    shape_weight: float
    th_variant: str = "default"
    group: str = "table2"

    def vector_params(self, params: Params) -> Params:
        """``params`` with this configuration's N_w and block weights."""
        return kind_params(self.kind, params, self.n_words, self.th_weight, self.shape_weight)

    def to_dict(self, params: Params) -> dict[str, Any]:
        """What the report says the row tests: the exact vector, the classifier and its K_N."""
        vp = self.vector_params(params)
        return {"kind": self.kind, "vector": vector_label(self.kind, vp), "classifier": self.classifier,
                "k_neighbors": params.k_neighbors if self.classifier.startswith("knn") else None,
                "n_words": vp.n_words if vp.bof_weight else None,
                "th_variant": self.th_variant if vp.th_weight else None, "group": self.group,
                "bof_weight": vp.bof_weight, "th_weight": vp.th_weight, "shape_weight": vp.shape_weight}


@dataclass
class CVOutput:
    """Everything one cross-validation run measured.

    Attributes:
        results: name -> result, in the order of the configurations.
        folds: the splits.
        codebook_ids: per fold and N_w, the ids the fold's codebook was fitted on.
        seconds: per N_w, summed codebook fit and BoF transform times, and their counts.
        first_fold_codebooks: the fitted codebooks of fold 0 per N_w (for pictures).
    """

    results: dict[str, ClassificationResult]
    folds: list[Fold]
    codebook_ids: dict[tuple[int, int], list[str]] = field(default_factory=dict)
    seconds: dict[int, dict[str, float]] = field(default_factory=dict)
    first_fold_codebooks: dict[int, Any] = field(default_factory=dict)


def cross_validate(
    data: EvalData,
    folds: Sequence[Fold],
    configs: Sequence[Config],
    *,
    params: Params,
    th_variants: dict[str, np.ndarray] | None = None,
    bof_factory: BoFFactory | None = None,
    tick: Callable[[], None] | None = None,
) -> CVOutput:
    """Evaluate every configuration on the same folds; each fold learns its own codebooks.

    For each fold and each N_w needed, a codebook is fitted on the PFHs of that fold's training
    features only, then encodes the training and held-out features.

    Args:
        data: descriptors of all features.
        folds: the splits (see :func:`ffc_cad.evaluation.folds.make_folds`).
        configs: what to evaluate.
        params: K_N, codebook and classifier seeds (N_w and block weights come from each configuration).
        th_variants: variant key -> (n, N_th) TH matrix; ``"default"`` is ``data.th``.
        bof_factory: codebook factory (tests inject spies).
        tick: called once per fold (progress).

    Returns:
        The :class:`CVOutput`.

    Raises:
        KeyError: a configuration names a TH variant that is not given.
    """
    ths = {"default": data.th, **(th_variants or {})}
    classes = class_order(data.labels)
    y = np.asarray(data.labels, dtype=object)
    preds = {c.name: np.empty(len(y), dtype=object) for c in configs}
    secs = {c.name: {"fit": 0.0, "predict": 0.0} for c in configs}
    vparams = {c.name: c.vector_params(params) for c in configs}
    n_words_needed = sorted({vparams[c.name].n_words for c in configs if vparams[c.name].bof_weight})
    shape, casting = data.shape, data.casting
    out = CVOutput({}, list(folds))
    for fold in folds:
        vecs: dict[int, FoldVectors] = {}
        for nw in n_words_needed:
            fv = fold_bof_vectors(data.pfh, data.ids, fold.train, fold.test, nw, params, bof_factory)
            vecs[nw] = fv
            out.codebook_ids[(fold.index, nw)] = fv.codebook_ids
            s = out.seconds.setdefault(nw, {"codebook": 0.0, "bof": 0.0, "n_codebooks": 0, "n_encoded": 0})
            s["codebook"] += fv.seconds["codebook"]
            s["bof"] += fv.seconds["bof_train"] + fv.seconds["bof_test"]
            s["n_codebooks"] += 1
            s["n_encoded"] += len(fold.train) + len(fold.test)
            if fold.index == folds[0].index:
                out.first_fold_codebooks[nw] = fv.bof
        for c in configs:
            th, vp = ths[c.th_variant], vparams[c.name]
            bof_tr, bof_te = (vecs[vp.n_words].train, vecs[vp.n_words].test) if vp.bof_weight else (None, None)
            x_tr = vectors_of_kind(c.kind, vp, bof_tr, th[fold.train], None if shape is None else shape[fold.train],
                                   None if casting is None else casting[fold.train])
            x_te = vectors_of_kind(c.kind, vp, bof_te, th[fold.test], None if shape is None else shape[fold.test],
                                   None if casting is None else casting[fold.test])
            clf = cap_neighbors(make_classifier(c.classifier, vp), len(fold.train))
            t0 = time.perf_counter()
            clf.fit(x_tr, y[fold.train])
            t1 = time.perf_counter()
            preds[c.name][fold.test] = clf.predict(x_te)
            t2 = time.perf_counter()
            secs[c.name]["fit"] += t1 - t0
            secs[c.name]["predict"] += t2 - t1
        if tick:
            tick()
    n = max(len(y), 1)
    for c in configs:
        r = summarise(data.labels, [f.test for f in folds], preds[c.name], classes, c.name, c.to_dict(params))
        r.seconds = {"fit_per_fold": secs[c.name]["fit"] / len(folds), "predict_per_feature": secs[c.name]["predict"] / n}
        out.results[c.name] = r
    return out
