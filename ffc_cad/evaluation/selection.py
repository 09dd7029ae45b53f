"""Nested cross-validation that chooses the learner and the vector blocks on training data only.

Candidates are :class:`~ffc_cad.params.Params` recipes, grouped in families (one per learner: the
paper's k-NN vote, random forest, SVM, gradient boosting); each family has a small grid of its
hyper-parameters crossed with the vector blocks (with and without the casting-engineer block).
Every candidate is scored by the shipped code: :meth:`FeatureClassifier.fit_vectors` and
:meth:`~FeatureClassifier.predict_vectors` on :func:`ffc_cad.learning.vectors.combined_vectors`.

* **outer loop** (``outer`` folds, stratified, grouped so that no group is on both sides): the
  held-out fold is touched once per family, by the candidate that the inner loop chose;
* **inner loop** (``inner`` folds of the outer training part, grouped the same way): each candidate's
  accuracy; the family's best (ties: the first in the grid) goes to the outer fold;
* every split fits its own BoF codebook on its training features' PFHs only.

The groups (:class:`Grouping`) say what "unseen" means. Grouped by **part**, the outer scores estimate
how each family, *with its selection procedure*, does on new parts of the training generator's own
families. Grouped by **feature kind** (the generator's construction recipe: cored boss, drafted rib,
stepped pad ...), every kind of a held-out fold is absent from its training side, so the scores
estimate how a family does on a kind of feature it never saw (harsher than other generators' parts
turned out to be: see the README, *Accuracy on unseen parts*). The family with the best outer accuracy wins; its
hyper-parameters for the shipped model come from the same inner procedure run on all the training
data, grouped the same way.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, replace
from enum import Enum
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from sklearn.model_selection import StratifiedGroupKFold

from ffc_cad.evaluation.calibration import calibration_block, fit_temperature
from ffc_cad.evaluation.data import EvalData
from ffc_cad.evaluation.folds import class_order
from ffc_cad.evaluation.runner import json_safe
from ffc_cad.evaluation.vectors import FoldVectors, fold_bof_vectors
from ffc_cad.learning.classifier import FeatureClassifier
from ffc_cad.learning.learners import KNN, temper
from ffc_cad.learning.vectors import combined_vectors
from ffc_cad.params import LEARNERS, Params

__all__ = ["Candidate", "FAMILIES", "Grouping", "candidates", "part_groups", "kind_groups", "grouped_folds",
           "nested_selection"]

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


class Grouping(str, Enum):
    """What the folds keep on one side: the unit that is "unseen" in a held-out fold."""

    PART = "part"  #: a part (all its features)
    FEATURE_KIND = "feature kind"  #: a construction recipe of the generator (all its features, on every part)


@dataclass(frozen=True)
class Candidate:
    """One recipe of the grid: a family and the Params fields it sets."""

    family: str
    changes: tuple[tuple[str, Any], ...]

    def params(self, base: Params) -> Params:
        # untempered votes: the temperature is fitted to them afterwards (whatever base's default is)
        return replace(base, classifier=self.family, vote_temperature=1.0, **dict(self.changes))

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


def kind_groups(ids: Sequence[str], dataset_dir: str | Path) -> np.ndarray:
    """(n,) int group of each feature id ``"PART.step#feature"``: its feature kind, from ``ffc synth``'s manifest.

    Args:
        ids: feature ids of a generated set.
        dataset_dir: the folder ``ffc synth`` wrote (its ``manifest.json`` lists each feature's kind).

    Returns:
        The index of each feature's kind among the sorted kinds.

    Raises:
        ValueError: no manifest, or a feature the manifest gives no kind.
    """
    path = Path(dataset_dir) / "manifest.json"
    if not path.is_file():
        raise ValueError(f"{path}: no manifest: feature kinds are known for ffc synth's sets only")
    kind = {f"{r['step']}#{fid}": k for r in json.loads(path.read_text())["records"]
            for fid, k in r.get("kinds", {}).items()}
    missing = [i for i in ids if str(i) not in kind]
    if missing:
        raise ValueError(f"{path}: no feature kind for {len(missing)} features, e.g. {missing[0]}")
    _, idx = np.unique([kind[str(i)] for i in ids], return_inverse=True)
    return idx.astype(np.int64)


def grouped_folds(labels: Sequence[str], groups: np.ndarray, n_folds: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Stratified k-fold splits that keep each group (a part, a kind) on one side (``StratifiedGroupKFold``,
    shuffled)."""
    y = np.asarray(labels)
    skf = StratifiedGroupKFold(n_splits=n_folds, shuffle=True, random_state=seed)
    return [(np.asarray(tr, np.int64), np.asarray(te, np.int64)) for tr, te in skf.split(np.zeros(len(y)), y, groups)]


def _block_vectors(data: EvalData, bof: np.ndarray, rows: np.ndarray, params: Params) -> np.ndarray:
    shape = None if data.shape is None else data.shape[rows]
    casting = None if data.casting is None else data.casting[rows]
    return combined_vectors(params, bof, data.th[rows], shape, casting)


def _score_split(data: EvalData, train: np.ndarray, test: np.ndarray, cands: Sequence[Candidate], base: Params,
                 seconds: dict[str, float], confidences: dict[Candidate, np.ndarray] | None = None,
                 votes: dict[Candidate, np.ndarray] | None = None, classes: Sequence[str] | None = None,
                 fv: FoldVectors | None = None) -> dict[Candidate, np.ndarray]:
    """Predictions of every candidate on ``test``, trained on ``train`` (one codebook for all: ``fv``, or
    fitted here with ``base``'s).

    ``confidences``, when given, receives each candidate's confidence (its vote for the predicted label);
    ``votes`` its (len(test), C) votes, columns in the order of ``classes``.
    """
    fv = fv or fold_bof_vectors(data.pfh, data.ids, train, test, base.n_words, base)
    y_tr = [data.labels[i] for i in train]
    out = {}
    for c in cands:
        p = c.params(base)
        t0 = time.perf_counter()
        clf = FeatureClassifier(p).fit_vectors(_block_vectors(data, fv.train, train, p), y_tr)
        x_te = _block_vectors(data, fv.test, test, p)
        out[c] = np.asarray(clf.predict_vectors(x_te), dtype=object)
        if confidences is not None or votes is not None:
            v = clf.votes_vectors(x_te)
            if confidences is not None:
                confidences[c] = v[np.arange(len(test)), np.searchsorted(clf.classes_, out[c].astype(str))]
            if votes is not None:
                votes[c] = _in_class_order(clf, v, classes)
        seconds[c.family] = seconds.get(c.family, 0.0) + time.perf_counter() - t0
    return out


def _in_class_order(clf: FeatureClassifier, votes: np.ndarray, classes: Sequence[str]) -> np.ndarray:
    """(n, C) ``votes`` of ``clf`` with their columns in the order of ``classes`` (0 for a class it lacks)."""
    cols = np.asarray([list(clf.classes_).index(k) if k in clf.classes_ else -1 for k in classes])
    return np.where(cols >= 0, votes[:, cols], 0.0)


def _codebook_key(p: Params) -> tuple[int, int, int]:
    """What a fold's codebook depends on (:func:`ffc_cad.evaluation.vectors.default_bof_factory`)."""
    return p.n_words, p.seed, p.codebook_n_init


def _fit_fixed(data: EvalData, train: np.ndarray, test: np.ndarray, recipe: Params, fv_base: FoldVectors,
               base: Params, classes: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """Labels and (len(test), C) votes of a fixed recipe trained on ``train`` (``fv_base`` reused when its
    codebook is the recipe's)."""
    fv = fv_base if _codebook_key(recipe) == _codebook_key(base) else fold_bof_vectors(
        data.pfh, data.ids, train, test, recipe.n_words, recipe)
    clf = FeatureClassifier(recipe).fit_vectors(_block_vectors(data, fv.train, train, recipe),
                                                [data.labels[i] for i in train])
    x_te = _block_vectors(data, fv.test, test, recipe)
    return clf.predict_vectors(x_te), _in_class_order(clf, clf.votes_vectors(x_te), classes)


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
                     reference: Params | None = None, shipped: Params | None = None,
                     groups: np.ndarray | None = None,
                     grouping: Grouping = Grouping.PART,
                     tick: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the nested cross-validation and choose the shipped recipe.

    Args:
        data: the described training set (with ``shape`` and ``casting`` blocks).
        base: the descriptor and codebook parameters (N_w, seeds, shape weight ...) the grid varies.
        outer: outer folds.
        inner: inner folds.
        seed: shuffling seed of the folds.
        reference: a fixed recipe (e.g. the previous bundled one) also scored on the outer folds.
        shipped: the bundled model's recipe, scored on the outer folds as a fixed recipe; the
            temperature of its untempered out-of-fold votes is fitted (``Params.vote_temperature``).
        groups: (n,) int group of each feature for the outer and inner folds; default: its part.
        grouping: what ``groups`` are (reported; :func:`kind_groups` gives :attr:`Grouping.FEATURE_KIND`).
        tick: called with a message after each outer fold.

    Returns:
        JSON-ready dict: ``families`` (outer scores, each fold's choice, the calibration of the
        out-of-fold confidences at ``base.abstain_below``; for a learner other than the k-NN, the
        temperature of its out-of-fold votes and their tempered calibration), ``reference``, ``shipped``,
        ``winner``, ``chosen`` (the winner's recipe from the inner procedure on all the data, and
        every candidate's accuracy there), ``seconds``.
    """
    t_start = time.perf_counter()
    if groups is None:
        if grouping is not Grouping.PART:
            raise ValueError(f"grouping by {grouping.value} needs the groups")
        groups = part_groups(data.ids)
    groups = np.asarray(groups, dtype=np.int64)
    if groups.shape != (len(data),):
        raise ValueError(f"groups has shape {groups.shape}, expected ({len(data)},)")
    classes = class_order(data.labels)
    folds = grouped_folds(data.labels, groups, outer, seed)
    preds = {f: np.empty(len(data), dtype=object) for f in FAMILIES}
    conf = {f: np.zeros(len(data)) for f in FAMILIES}
    oof_votes = {f: np.zeros((len(data), len(classes))) for f in FAMILIES}
    ref_pred = np.empty(len(data), dtype=object)
    ship = None if shipped is None else replace(shipped, vote_temperature=1.0)
    ship_pred = np.empty(len(data), dtype=object)
    ship_votes = np.zeros((len(data), len(classes)))
    choices: dict[str, list[str]] = {f: [] for f in FAMILIES}
    seconds: dict[str, float] = {}
    for k, (tr, te) in enumerate(folds):
        best, _ = _inner_choice(data, tr, groups, inner, seed, base, seconds)
        fams = list(best.values())
        got_conf: dict[Candidate, np.ndarray] = {}
        got_votes: dict[Candidate, np.ndarray] = {}
        fv = fold_bof_vectors(data.pfh, data.ids, tr, te, base.n_words, base)  # shared by every recipe
        got = _score_split(data, tr, te, fams, base, seconds, got_conf, got_votes, classes, fv)
        for f, c in best.items():
            preds[f][te] = got[c]
            conf[f][te] = got_conf[c]
            oof_votes[f][te] = got_votes[c]
            choices[f].append(c.name)
        if reference is not None:
            ref_pred[te], _ = _fit_fixed(data, tr, te, reference, fv, base, classes)
        if ship is not None:
            ship_pred[te], ship_votes[te] = _fit_fixed(data, tr, te, ship, fv, base, classes)
        if tick:
            tick(f"outer fold {k + 1}/{outer}: " + ", ".join(f"{f} {np.mean(preds[f][te] == np.asarray(data.labels, dtype=object)[te]):.3f}"
                                                          for f in FAMILIES))
    y = np.asarray(data.labels, dtype=object)
    fam_out = {f: {**_summary(data.labels, preds[f], folds, classes), "chosen_per_fold": choices[f],
                   "calibration": calibration_block(conf[f], preds[f] == y, base.abstain_below),
                   **({} if f == KNN else _tempered(oof_votes[f], preds[f], y, classes, folds, base))}
               for f in FAMILIES}
    # the winner: best outer accuracy; ties go to the family listed first (the paper's k-NN)
    winner = max(FAMILIES, key=lambda f: (fam_out[f]["accuracy"], -FAMILIES.index(f)))
    best_all, acc_all = _inner_choice(data, np.arange(len(data)), groups, inner, seed, base, seconds)
    chosen = best_all[winner].params(base)
    return json_safe({
        "n_features": len(data), "n_parts": int(part_groups(data.ids).max() + 1),
        "n_groups": int(len(np.unique(groups))), "classes": classes,
        "outer_folds": outer, "inner_folds": inner, "seed": seed, "grouped_by": grouping.value,
        "grid": {f: [c.name for c in candidates(f)] for f in FAMILIES},
        "families": fam_out,
        "reference": None if reference is None else {**_summary(data.labels, ref_pred, folds, classes),
                                                     "recipe": _recipe(reference)},
        "shipped": None if ship is None else _fixed_summary(data.labels, ship_pred, ship_votes, folds, classes,
                                                           ship, base),
        "winner": winner,
        "chosen": {"candidate": best_all[winner].name, "recipe": _recipe(chosen),
                   "inner_accuracy_on_all": acc_all},
        "seconds": {"total": time.perf_counter() - t_start, "fit_predict_by_family": seconds},
    })


def _fixed_summary(labels: Sequence[str], pred: np.ndarray, votes: np.ndarray,
                   folds: Sequence[tuple[np.ndarray, np.ndarray]], classes: Sequence[str], recipe: Params,
                   base: Params) -> dict[str, Any]:
    """Outer scores, calibration and (not for the k-NN vote) temperature of a fixed recipe."""
    y = np.asarray(labels, dtype=object)
    col = {c: i for i, c in enumerate(classes)}
    conf = votes[np.arange(len(y)), [col[str(p)] for p in pred]]
    out = {**_summary(labels, pred, folds, classes), "recipe": _recipe(recipe),
           "calibration": calibration_block(conf, pred == y, base.abstain_below)}
    if recipe.classifier != KNN:
        out.update(_tempered(votes, pred, y, classes, folds, base))
    return out


def _tempered(votes: np.ndarray, pred: np.ndarray, y: np.ndarray, classes: Sequence[str],
              folds: Sequence[tuple[np.ndarray, np.ndarray]], base: Params) -> dict[str, Any]:
    """The temperature of a family's out-of-fold votes, and their calibration once tempered.

    The temperature reported is fitted to all the out-of-fold votes (what the shipped model takes);
    the calibration of the tempered votes is cross-fitted: each outer fold's votes are tempered with
    the temperature fitted to the other folds', so that no vote is judged by a fit that saw it.
    """
    col = {c: i for i, c in enumerate(classes)}
    true_idx = np.asarray([col[str(v)] for v in y], dtype=np.int64)
    tempered_conf = np.zeros(len(y))
    per_fold = []
    pred_idx = np.asarray([col[str(v)] for v in pred], dtype=np.int64)
    for tr, te in folds:
        t_k = fit_temperature(votes[tr], true_idx[tr])
        per_fold.append(t_k)
        tempered_conf[te] = temper(votes[te], t_k)[np.arange(len(te)), pred_idx[te]]
    return {"temperature": fit_temperature(votes, true_idx), "temperature_per_fold": per_fold,
            "calibration_tempered": calibration_block(tempered_conf, pred == y, base.abstain_below)}


def _recipe(p: Params) -> dict[str, Any]:
    from ffc_cad.params import CLASSIFIER_FIELDS

    d = p.to_dict()
    return {k: d[k] for k in CLASSIFIER_FIELDS}
