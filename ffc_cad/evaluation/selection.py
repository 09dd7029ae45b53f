"""Nested cross-validation that chooses the learner and the vector blocks on training data only.

Candidates are :class:`~ffc_cad.params.Params` recipes, grouped in families (one per learner: the
paper's k-NN vote, random forest, SVM, gradient boosting); each family has a small grid of its
hyper-parameters crossed with the vector blocks (with and without the casting-engineer block).
Every candidate is scored by the shipped code: :meth:`FeatureClassifier.fit_vectors` and
:meth:`~FeatureClassifier.predict_vectors` on :func:`ffc_cad.learning.vectors.combined_vectors`.

* **outer loop** (``outer`` folds, grouped by part so that no part is on both sides, stratified): the
  held-out fold is touched once per family, by the candidate that the inner loop chose;
* **inner loop** (``inner`` folds of the outer training part, grouped the same way): each candidate's
  accuracy; the family's best (ties: the first in the grid) goes to the outer fold;
* every split fits its own BoF codebook on its training features' PFHs only.

The outer scores estimate how each family, *with its selection procedure*, does on parts it never
saw. The family with the best outer accuracy wins; its hyper-parameters for the shipped model come
from the same inner procedure run on all the training data.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any, Callable, Sequence

import numpy as np
from sklearn.model_selection import StratifiedGroupKFold

from ffc_cad.evaluation.calibration import calibration_block
from ffc_cad.evaluation.data import EvalData
from ffc_cad.evaluation.folds import class_order
from ffc_cad.evaluation.runner import json_safe
from ffc_cad.evaluation.vectors import fold_bof_vectors
from ffc_cad.learning.classifier import FeatureClassifier
from ffc_cad.learning.vectors import combined_vectors
from ffc_cad.params import LEARNERS, Params

__all__ = ["Candidate", "FAMILIES", "candidates", "part_groups", "grouped_folds", "nested_selection"]

#: learner families in order of preference on a tie (the paper's k-NN first)
FAMILIES: tuple[str, ...] = LEARNERS

#: per family: the hyper-parameter grid and the casting-block weights tried (0: without the block).
#: Trees and the standardised SVM do not see a block's weight, only whether it is there.
_GRIDS: dict[str, tuple[list[dict[str, Any]], tuple[float, ...]]] = {
    "knn": ([{"k_neighbors": k} for k in (1, 3, 5, 7)], (0.0, 1.0, 2.0)),
    "random-forest": ([{"max_features": f, "n_estimators": 300} for f in (0.0, 0.3)], (0.0, 1.0)),
    "svm": ([{"svm_c": c} for c in (1.0, 10.0, 100.0)], (0.0, 1.0)),
    "gradient-boosting": ([{"learning_rate": r, "n_estimators": 200} for r in (0.05, 0.2)], (0.0, 1.0)),
}


@dataclass(frozen=True)
class Candidate:
    """One recipe of the grid: a family and the Params fields it sets."""

    family: str
    changes: tuple[tuple[str, Any], ...]

    def params(self, base: Params) -> Params:
        return replace(base, classifier=self.family, **dict(self.changes))

    @property
    def name(self) -> str:
        return self.family + "(" + ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                                             for k, v in self.changes) + ")"


def candidates(family: str) -> list[Candidate]:
    """The grid of ``family``, in tie-break order."""
    grid, weights = _GRIDS[family]
    return [Candidate(family, tuple(sorted({**g, "casting_weight": w}.items()))) for w in weights for g in grid]


def part_groups(ids: Sequence[str]) -> np.ndarray:
    """(n,) int group of each feature id ``"PART.step#feature"``: its part."""
    parts = [str(i).split("#", 1)[0] for i in ids]
    _, idx = np.unique(parts, return_inverse=True)
    return idx.astype(np.int64)


def grouped_folds(labels: Sequence[str], groups: np.ndarray, n_folds: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Stratified k-fold splits that keep each part on one side (``StratifiedGroupKFold``, shuffled)."""
    y = np.asarray(labels)
    skf = StratifiedGroupKFold(n_splits=n_folds, shuffle=True, random_state=seed)
    return [(np.asarray(tr, np.int64), np.asarray(te, np.int64)) for tr, te in skf.split(np.zeros(len(y)), y, groups)]


def _block_vectors(data: EvalData, bof: np.ndarray, rows: np.ndarray, params: Params) -> np.ndarray:
    shape = None if data.shape is None else data.shape[rows]
    casting = None if data.casting is None else data.casting[rows]
    return combined_vectors(params, bof, data.th[rows], shape, casting)


def _score_split(data: EvalData, train: np.ndarray, test: np.ndarray, cands: Sequence[Candidate], base: Params,
                 seconds: dict[str, float], confidences: dict[Candidate, np.ndarray] | None = None
                 ) -> dict[Candidate, np.ndarray]:
    """Predictions of every candidate on ``test``, trained on ``train`` (one codebook for all).

    ``confidences``, when given, receives each candidate's confidence (its vote for the predicted label).
    """
    fv = fold_bof_vectors(data.pfh, data.ids, train, test, base.n_words, base)
    y_tr = [data.labels[i] for i in train]
    out = {}
    for c in cands:
        p = c.params(base)
        t0 = time.perf_counter()
        clf = FeatureClassifier(p).fit_vectors(_block_vectors(data, fv.train, train, p), y_tr)
        x_te = _block_vectors(data, fv.test, test, p)
        out[c] = np.asarray(clf.predict_vectors(x_te), dtype=object)
        if confidences is not None:
            votes = clf.votes_vectors(x_te)
            confidences[c] = votes[np.arange(len(test)), np.searchsorted(clf.classes_, out[c].astype(str))]
        seconds[c.family] = seconds.get(c.family, 0.0) + time.perf_counter() - t0
    return out


def _inner_choice(data: EvalData, rows: np.ndarray, groups: np.ndarray, n_inner: int, seed: int, base: Params,
                  seconds: dict[str, float]) -> tuple[dict[str, Candidate], dict[str, float]]:
    """Per family, the candidate with the best inner-CV accuracy on ``rows``; and every candidate's accuracy."""
    all_c = [c for f in FAMILIES for c in candidates(f)]
    labels = [data.labels[i] for i in rows]
    right = {c: 0 for c in all_c}
    for tr, te in grouped_folds(labels, groups[rows], n_inner, seed):
        preds = _score_split(data, rows[tr], rows[te], all_c, base, seconds)
        truth = np.asarray([data.labels[i] for i in rows[te]], dtype=object)
        for c in all_c:
            right[c] += int((preds[c] == truth).sum())
    acc = {c.name: right[c] / len(rows) for c in all_c}
    best = {}
    for f in FAMILIES:
        fam = candidates(f)
        best[f] = fam[int(np.argmax([right[c] for c in fam]))]  # argmax: the first of equals
    return best, acc


def _summary(labels: Sequence[str], pred: np.ndarray, folds: Sequence[tuple[np.ndarray, np.ndarray]],
             classes: Sequence[str]) -> dict[str, Any]:
    y = np.asarray(labels, dtype=object)
    recall = {c: float(np.mean(pred[y == c] == c)) for c in classes}
    return {"accuracy": float(np.mean(pred == y)),
            "fold_accuracy": [float(np.mean(pred[te] == y[te])) for _, te in folds],
            "recall": recall, "min_recall": min(recall.values()),
            "confusion": [[int(np.sum((y == t) & (pred == p))) for p in classes] for t in classes]}


def nested_selection(data: EvalData, base: Params, *, outer: int = 5, inner: int = 3, seed: int = 0,
                     reference: Params | None = None,
                     tick: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the nested cross-validation and choose the shipped recipe.

    Args:
        data: the described training set (with ``shape`` and ``casting`` blocks).
        base: the descriptor and codebook parameters (N_w, seeds, shape weight ...) the grid varies.
        outer: outer folds.
        inner: inner folds.
        seed: shuffling seed of the folds.
        reference: a fixed recipe (e.g. the previous bundled one) also scored on the outer folds.
        tick: called with a message after each outer fold.

    Returns:
        JSON-ready dict: ``families`` (outer scores, each fold's choice, the calibration of the
        out-of-fold confidences at ``base.abstain_below``), ``reference``,
        ``winner``, ``chosen`` (the winner's recipe from the inner procedure on all the data, and
        every candidate's accuracy there), ``seconds``.
    """
    t_start = time.perf_counter()
    groups = part_groups(data.ids)
    classes = class_order(data.labels)
    folds = grouped_folds(data.labels, groups, outer, seed)
    preds = {f: np.empty(len(data), dtype=object) for f in FAMILIES}
    conf = {f: np.zeros(len(data)) for f in FAMILIES}
    ref_pred = np.empty(len(data), dtype=object)
    choices: dict[str, list[str]] = {f: [] for f in FAMILIES}
    seconds: dict[str, float] = {}
    for k, (tr, te) in enumerate(folds):
        best, _ = _inner_choice(data, tr, groups, inner, seed, base, seconds)
        fams = list(best.values())
        got_conf: dict[Candidate, np.ndarray] = {}
        got = _score_split(data, tr, te, fams, base, seconds, got_conf)
        for f, c in best.items():
            preds[f][te] = got[c]
            conf[f][te] = got_conf[c]
            choices[f].append(c.name)
        if reference is not None:
            fv = fold_bof_vectors(data.pfh, data.ids, tr, te, reference.n_words, reference)
            clf = FeatureClassifier(reference).fit_vectors(_block_vectors(data, fv.train, tr, reference),
                                                           [data.labels[i] for i in tr])
            ref_pred[te] = clf.predict_vectors(_block_vectors(data, fv.test, te, reference))
        if tick:
            tick(f"outer fold {k + 1}/{outer}: " + ", ".join(f"{f} {np.mean(preds[f][te] == np.asarray(data.labels, dtype=object)[te]):.3f}"
                                                          for f in FAMILIES))
    y = np.asarray(data.labels, dtype=object)
    fam_out = {f: {**_summary(data.labels, preds[f], folds, classes), "chosen_per_fold": choices[f],
                   "calibration": calibration_block(conf[f], preds[f] == y, base.abstain_below)} for f in FAMILIES}
    # the winner: best outer accuracy; ties go to the family listed first (the paper's k-NN)
    winner = max(FAMILIES, key=lambda f: (fam_out[f]["accuracy"], -FAMILIES.index(f)))
    best_all, acc_all = _inner_choice(data, np.arange(len(data)), groups, inner, seed, base, seconds)
    chosen = best_all[winner].params(base)
    return json_safe({
        "n_features": len(data), "n_parts": int(groups.max() + 1), "classes": classes,
        "outer_folds": outer, "inner_folds": inner, "seed": seed, "grouped_by": "part",
        "grid": {f: [c.name for c in candidates(f)] for f in FAMILIES},
        "families": fam_out,
        "reference": None if reference is None else {**_summary(data.labels, ref_pred, folds, classes),
                                                     "recipe": _recipe(reference)},
        "winner": winner,
        "chosen": {"candidate": best_all[winner].name, "recipe": _recipe(chosen),
                   "inner_accuracy_on_all": acc_all},
        "seconds": {"total": time.perf_counter() - t_start, "fit_predict_by_family": seconds},
    })


def _recipe(p: Params) -> dict[str, Any]:
    from ffc_cad.params import CLASSIFIER_FIELDS

    d = p.to_dict()
    return {k: d[k] for k in CLASSIFIER_FIELDS}
