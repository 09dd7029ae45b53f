"""What the evaluation compares: configurations, TH variants and the sweep's per-column parameters."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Sequence

from ffc_cad.evaluation.classifiers import CLASSIFIERS, PAPER_CLASSIFIER, SHIPPED_LEARNER
from ffc_cad.evaluation.crossval import Config
from ffc_cad.evaluation.vectors import shipped_kind
from ffc_cad.params import Params, ThicknessSign

__all__ = ["N_WORDS_GRID", "TH_WEIGHTS", "KNN_GRID_N_WORDS", "KNN_GRID_TH_WEIGHTS", "th_variant_key", "th_variant_params", "sweep_params", "build_configs"]

#: N_w values compared on the same folds (besides the params' N_w).
N_WORDS_GRID: tuple[int, ...] = (4, 6, 8, 10, 12, 15, 20, 30)
#: Factors on the TH block of the combined vector compared with k-NN (``FeatureClassifier.th_weight``).
TH_WEIGHTS: tuple[float, ...] = (0.25, 0.5, 2.0, 4.0, 8.0)
#: The joint grid of the paper's k-NN (what ``FeatureClassifier(n_words, th_weight)`` can be set to).
KNN_GRID_N_WORDS: tuple[int, ...] = (6, 8, 10, 12)
KNN_GRID_TH_WEIGHTS: tuple[float, ...] = (1.0, 1.5, 2.0, 3.0)
#: Classifiers also run on the N_w and TH variants.
_VARIANT_CLASSIFIERS: tuple[str, ...] = ("knn", "svm-rbf")


def th_variant_key(sign: ThicknessSign | str, th_max_mm: float) -> str:
    """``"material-60"`` style key of a TH variant."""
    return f"{ThicknessSign(sign).value}-{int(round(float(th_max_mm)))}"


def th_variant_params(params: Params) -> dict[str, Params]:
    """The TH variants compared: every sign rule at the params' range, and ranges 30/60/120 mm at its sign.

    Args:
        params: the base parameters.

    Returns:
        key -> parameters, excluding the base's own variant.
    """
    out: dict[str, Params] = {}
    for sign in ThicknessSign:
        out[th_variant_key(sign, params.th_max_mm)] = replace(params, th_sign=sign)
    for mx in (30.0, 60.0, 120.0):
        out[th_variant_key(params.th_sign, mx)] = replace(params, th_max_mm=mx)
    out.pop(th_variant_key(params.th_sign, params.th_max_mm), None)
    return out


def sweep_params(params: Params, vertices_per_keypoint: int) -> Params:
    """Parameters of one Figure-10 column.

    ``min_keypoints`` (the floor on a feature's key point count) scales with the density too, so the
    key point count of every feature, small ones included, falls with the density (never below 1).

    Args:
        params: base parameters (the densest column).
        vertices_per_keypoint: the column's N_v / N_f.

    Returns:
        The column's parameters.
    """
    scale = params.vertices_per_keypoint / max(int(vertices_per_keypoint), 1)
    return replace(params, vertices_per_keypoint=int(vertices_per_keypoint),
                   min_keypoints=max(1, min(params.min_keypoints, int(math.floor(params.min_keypoints * scale)))))


def build_configs(params: Params, th_keys: Sequence[str] = (), n_words_grid: Sequence[int] = N_WORDS_GRID,
                  classifiers: Sequence[str] = tuple(CLASSIFIERS)) -> list[Config]:
    """The configurations evaluated on the same folds.

    Args:
        params: base parameters (N_w, TH variant ``"default"``).
        th_keys: other TH variants available.
        n_words_grid: other N_w values.
        classifiers: classifier names.

    Returns:
        Table 2 (k-NN on bof/th/combined, and on combined+shape: the shipped vector), every classifier on
        the three vectors, N_w and TH variants with k-NN and SVM. Every row's weights and K_N come from
        ``params``, except where the row says otherwise (its name and ``config``).
    """
    nw, tw, sw = params.n_words, params.th_weight, params.shape_weight
    # the paper's Table 2 vectors, with the k-NN vote of the shipped classifier at the params' K_N, and
    # (when the params have a shape block) the shipped vector itself: this row is the shipped recipe
    cfgs = [Config(f"{k}/{PAPER_CLASSIFIER}", k, PAPER_CLASSIFIER, nw, tw, sw, group="table2")
            for k in ("bof", "th", "combined")]
    if sw:
        cfgs.append(Config(f"combined+shape/{PAPER_CLASSIFIER}", "combined+shape", PAPER_CLASSIFIER, nw, tw, sw,
                           group="table2"))
    kind = shipped_kind(params)
    if kind == "combined+shape+casting" or params.classifier != PAPER_CLASSIFIER:
        # the shipped recipe's vector and learner: this row is the shipped recipe
        cfgs.append(Config(f"{kind}/{params.classifier}", kind, SHIPPED_LEARNER, nw, tw, sw, group="shipped"))
    cfgs += [Config(f"{k}/{c}", k, c, nw, tw, sw, group="classifiers")
             for k in ("bof", "th", "combined") for c in classifiers if c != PAPER_CLASSIFIER]
    cfgs += [Config(f"combined-sqrt/{c}", "combined-sqrt", c, nw, tw, sw, group="transforms")
             for c in ("knn", "knn-std", "svm-rbf", "svm-rbf-balanced") if c in classifiers]
    if sw:
        cfgs += [Config(f"{k}/{c}", k, c, nw, tw, sw, group="extensions") for k in ("shape", "combined+shape")
                 for c in ("knn-std", "svm-rbf", "svm-rbf-balanced", "random-forest", "logreg-balanced")
                 if c in classifiers]
    cfgs += [Config(f"combined/{c}/thw{w:g}", "combined", c, nw, w, sw, group="th_weight")
             for w in TH_WEIGHTS if w != tw for c in ("knn",) if c in classifiers]
    if PAPER_CLASSIFIER in classifiers:  # joint N_w x TH weight grid of the shipped k-NN
        cfgs += [Config(f"combined/knn/Nw{w}/thw{t:g}", "combined", PAPER_CLASSIFIER, w, t, sw, group="knn_grid")
                 for w in KNN_GRID_N_WORDS for t in KNN_GRID_TH_WEIGHTS if not (w == nw and t == tw)
                 and (w in n_words_grid or w == nw)]
    var_clfs = [c for c in _VARIANT_CLASSIFIERS if c in classifiers]
    cfgs += [Config(f"{k}/{c}/Nw{w}", k, c, w, tw, sw, group="n_words")
             for w in n_words_grid if w != nw for k in ("bof", "combined") for c in var_clfs]
    cfgs += [Config(f"{k}/{c}/{t}", k, c, nw, tw, sw, th_variant=t, group="th")
             for t in th_keys for k in ("th", "combined") for c in var_clfs]
    return cfgs
