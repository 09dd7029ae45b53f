"""``ffc evaluate``: cross-validation, comparisons, optional Figure-10 sweep, and the report folder."""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ffc_cad.errors import OutputError
from ffc_cad.evaluation.calibration import calibration_block
from ffc_cad.evaluation.classifiers import PAPER_CLASSIFIER
from ffc_cad.evaluation.configs import (N_WORDS_GRID, TH_WEIGHTS, build_configs, sweep_params, th_variant_key,
                                        th_variant_params)
from ffc_cad.evaluation.crossval import CVOutput, cross_validate
from ffc_cad.evaluation.data import EvalData
from ffc_cad.evaluation.folds import Fold, check_class_counts, class_order, make_folds
from ffc_cad.evaluation.metrics import summarise
from ffc_cad.evaluation.progress import ProgressBar
from ffc_cad.evaluation.report_md import render_report_md
from ffc_cad.evaluation.sweep import SWEEP_N_WORDS, paper_densities, run_sweep
from ffc_cad.evaluation.timing import timing_table
from ffc_cad.evaluation.vectors import BoFFactory, shipped_kind, single_init_bof_factory, vector_label
from ffc_cad.params import Params

__all__ = ["SCHEMA", "N_WORDS_GRID", "TH_WEIGHTS", "th_variant_key", "th_variant_params", "sweep_params", "build_configs",
           "evaluate_data", "run_evaluation"]

SCHEMA = "ffc-evaluation/1"


def _shipped(data: EvalData, folds: Sequence[Fold], params: Params) -> dict[str, Any] | None:
    """``FeatureClassifier(params)`` fitted per fold on the training descriptors (its own codebook).

    With the bundled model's parameters (``ffc evaluate``'s default) this is the shipped recipe; it
    must agree with the ``combined+shape/knn`` row, which builds the same vectors fold by fold.
    """
    from ffc_cad.learning.classifier import FeatureClassifier

    if data.descriptors is None:
        return None
    y = np.asarray(data.labels, dtype=object)
    pred = np.empty(len(y), dtype=object)
    conf = np.zeros(len(y))
    fit_s = pred_s = 0.0
    for f in folds:
        clf = FeatureClassifier(params)
        t0 = time.perf_counter()
        clf.fit([data.descriptors[i] for i in f.train], [data.labels[i] for i in f.train])
        t1 = time.perf_counter()
        test_desc = [data.descriptors[i] for i in f.test]
        pred[f.test] = [str(p) for p in clf.predict(test_desc)]
        pred_s += time.perf_counter() - t1
        conf[f.test] = clf.votes(test_desc).max(axis=1)  # the vote fraction the report calls confidence
        fit_s += t1 - t0
    kind = shipped_kind(params)
    r = summarise(data.labels, [f.test for f in folds], pred, class_order(data.labels), "shipped",
                  {"kind": kind, "vector": vector_label(kind, params), "classifier": "FeatureClassifier",
                   "k_neighbors": params.k_neighbors, "n_words": params.n_words, "th_variant": "default",
                   "group": "shipped", "bof_weight": params.bof_weight, "th_weight": params.th_weight,
                   "shape_weight": params.shape_weight, "casting_weight": params.casting_weight,
                   "learner": params.classifier})
    r.seconds = {"fit_per_fold": fit_s / len(folds), "predict_per_feature": pred_s / max(len(y), 1)}
    out = r.to_dict()
    out["calibration"] = calibration_block(conf, pred == y, params.abstain_below)
    return out


def _goals(report: dict[str, Any]) -> list[dict[str, Any]]:
    t2 = report["table2"]
    comb = t2["combined"]
    min_rec = min(v for v in comb["recall"].values() if v is not None)
    goals = [
        {"goal": "combined (k-NN) accuracy >= 0.97", "value": f"{comb['accuracy_mean']:.3f}", "met": comb["accuracy_mean"] >= 0.97},
        {"goal": "combined (k-NN) every class recall >= 0.90", "value": f"{min_rec:.3f}", "met": min_rec >= 0.90},
        {"goal": "combined better than BoF alone", "value": f"{comb['accuracy_mean']:.3f} vs {t2['bof']['accuracy_mean']:.3f}",
         "met": comb["accuracy_mean"] > t2["bof"]["accuracy_mean"]},
        {"goal": "combined better than TH alone", "value": f"{comb['accuracy_mean']:.3f} vs {t2['th']['accuracy_mean']:.3f}",
         "met": comb["accuracy_mean"] > t2["th"]["accuracy_mean"]},
    ]
    best = report.get("recommended")
    if best:
        goals.append({"goal": f"best combined ({best['name']}) accuracy >= 0.97, recall >= 0.90",
                      "value": f"{best['accuracy_mean']:.3f} / {best['min_recall']:.3f}",
                      "met": best["accuracy_mean"] >= 0.97 and best["min_recall"] >= 0.90})
    sw = report.get("sweep")
    if sw:
        for kind, acc in sw["accuracy"].items():
            rows = [i for i, w in enumerate(sw["n_words"]) if w >= 8]
            a = np.array([[np.nan if v is None else v for v in acc[i]] for i in rows], dtype=float)
            low = float(np.nanmin(a)) if rows and not np.isnan(a).all() else float("nan")
            goals.append({"goal": f"sweep ({kind}) accuracy >= 0.90 for N_w >= 8 at every density",
                          "value": f"min {low:.3f}", "met": bool(low >= 0.90)})
    return goals


def _per_class_sizes(data: EvalData, classes: Sequence[str], area_mm2: np.ndarray | None) -> dict[str, Any]:
    """Mean key points (and mesh area, when known) per class."""
    y = np.asarray(data.labels)
    k = data.n_keypoints.astype(float)
    out: dict[str, Any] = {}
    for c in classes:
        m = y == c
        out[c] = {"mean_keypoints": float(k[m].mean()),
                  "mean_area_mm2": None if area_mm2 is None else float(np.asarray(area_mm2)[m].mean())}
    return out


def _min_recall(r: dict[str, Any]) -> float:
    return min((v for v in r["recall"].values() if v is not None), default=0.0)


def _recommend(comparison: list[dict[str, Any]], classifier: str | None = None) -> dict[str, Any] | None:
    """Best combined configuration by fold-mean accuracy (ties: the higher minimum class recall).

    Args:
        comparison: result dicts.
        classifier: only this classifier (``"knn"``: what ``FeatureClassifier`` can be set to).

    Returns:
        ``{"name", "config", "accuracy_mean", "accuracy_std", "min_recall"}`` or None.
    """
    cands = [r for r in comparison if r["config"]["kind"].startswith("combined")
             and (classifier is None or r["config"]["classifier"] == classifier)]
    if not cands:
        return None
    best = max(cands, key=lambda r: (round(r["accuracy_mean"], 6), _min_recall(r)))
    return {"name": best["name"], "config": best["config"], "accuracy_mean": best["accuracy_mean"],
            "accuracy_std": best["accuracy_std"], "min_recall": _min_recall(best)}


def json_safe(x: Any) -> Any:
    """``x`` with NumPy values as plain Python ones and NaN as None (strict JSON)."""
    if isinstance(x, dict):
        return {str(k): json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if isinstance(x, np.ndarray):
        return json_safe(x.tolist())
    if isinstance(x, (np.floating, float)):
        return None if math.isnan(float(x)) else float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


def _figures(report_dir: Path, report: dict[str, Any], data: EvalData, cv: CVOutput, params: Params) -> dict[str, str]:
    from ffc_cad.evaluation.plots import plot_confusions, plot_sweep, plot_visual_words

    figs: dict[str, str] = {}
    t2 = report["table2"]
    plot_confusions({k: np.asarray(v["confusion"]) for k, v in t2.items()}, report["classes"],
                    report_dir / "confusion.png", {k: v["accuracy"] for k, v in t2.items()})
    figs["confusion matrices"] = "confusion.png"
    sw = report.get("sweep")
    if sw:
        cols = [f"{d:.2f}\n({v})" for d, v in zip(sw["relative_density"], sw["vertices_per_keypoint"])]
        for kind, acc in sw["accuracy"].items():
            name = f"sweep_{kind}.png"
            plot_sweep(np.asarray(acc), sw["n_words"], cols, report_dir / name,
                       f"Figure 10: {kind} vector, k-NN accuracy ({report['folds']}-fold)")
            figs[f"sweep ({kind})"] = name
    bof = cv.first_fold_codebooks.get(params.n_words)
    if bof is not None:
        test = cv.folds[0].test
        picks: list[int] = []
        for c in report["classes"]:  # per class the held-out feature with the most key points
            members = [int(i) for i in test if data.labels[i] == c]
            picks += sorted(members, key=lambda i: -len(data.pfh[i]))[:1]
        picks = picks[:4]
        words = [np.asarray(bof.assign(data.pfh[i])) for i in picks]
        plot_visual_words([data.keypoint_xyz[i] for i in picks], words,
                          [f"{data.ids[i]} ({data.labels[i]})" for i in picks], params.n_words,
                          report_dir / "visual_words.png")
        figs["visual words (Figure 6)"] = "visual_words.png"
    return figs


def evaluate_data(
    data: EvalData,
    *,
    folds: int = 10,
    seed: int = 0,
    report_dir: str | Path,
    params: Params | None = None,
    th_variants: dict[str, np.ndarray] | None = None,
    describe_at: Callable[[int], EvalData] | None = None,
    sweep_densities: Sequence[int] | None = None,
    sweep_n_words: Sequence[int] = SWEEP_N_WORDS,
    n_words_grid: Sequence[int] = N_WORDS_GRID,
    classifiers: Sequence[str] | None = None,
    area_mm2: np.ndarray | None = None,
    bof_factory: BoFFactory | None = None,
    progress: bool = True,
    dataset_label: str = "",
    shipped: bool = True,
    notes: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Cross-validate already described features and write the report folder.

    Args:
        data: descriptors of every feature.
        folds: number of folds.
        seed: fold shuffling seed (codebooks and classifiers use ``params.seed``).
        report_dir: output folder (created).
        params: method parameters (default :class:`Params`).
        th_variants: TH variant key -> (n, N_th) matrix, compared on the same folds.
        describe_at: ``vertices_per_keypoint -> EvalData``; given, the Figure-10 sweep runs.
        sweep_densities: sweep columns (default :func:`paper_densities` of ``params``).
        sweep_n_words: sweep rows.
        n_words_grid: N_w values compared besides ``params.n_words``.
        classifiers: classifier names compared (default: all of ``CLASSIFIERS``).
        area_mm2: feature areas (key points per mm^2 in the sweep).
        bof_factory: codebook factory (tests).
        progress: show a progress bar when stderr is a terminal.
        dataset_label: folder named in the report.
        shipped: also evaluate ``ffc_cad.learning.classifier.FeatureClassifier`` when importable.
        notes: extra entries stored in the report (e.g. why the TH variants are missing).

    Returns:
        The report dict (as written to report.json), with a one-paragraph ``summary``.

    Raises:
        InputError: a class has fewer members than folds, or no features.
        OutputError: the report folder cannot be created.
    """
    params = params or Params()
    counts = check_class_counts(data.labels, folds, dataset_label or None)
    report_dir = Path(report_dir)
    try:
        report_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the report folder ({exc.strerror})", report_dir) from None
    t_start = time.perf_counter()
    splits = make_folds(data.labels, folds, seed)
    th_variants = dict(th_variants or {})
    configs = build_configs(params, sorted(th_variants), n_words_grid,
                            **({} if classifiers is None else {"classifiers": tuple(classifiers)}))
    cols = list(sweep_densities) if sweep_densities is not None else paper_densities(params.vertices_per_keypoint)
    n_steps = folds + (folds * len(cols) if describe_at else 0) + (folds if shipped else 0)
    bar = ProgressBar(n_steps, "cross-validation", enabled=None if progress else False)
    try:
        cv = cross_validate(data, splits, configs, params=params, th_variants=th_variants, bof_factory=bof_factory,
                            tick=bar)
        results = {n: r.to_dict() for n, r in cv.results.items()}
        classes = class_order(data.labels)
        report: dict[str, Any] = {
            "schema": SCHEMA,
            "dataset": {"path": dataset_label, "n_features": len(data), "class_counts": counts,
                        "mean_keypoints": float(np.mean(data.n_keypoints)),
                        "skipped": list(data.extra.get("skipped", [])),
                        "per_class": _per_class_sizes(data, classes, area_mm2)},
            "folds": folds, "seed": seed, "params": params.to_dict(), "classes": classes,
            "th_default_variant": th_variant_key(params.th_sign, params.th_max_mm),
            "fold_test_ids": [[data.ids[i] for i in f.test] for f in splits],
            "table2": {k: results[f"{k}/{PAPER_CLASSIFIER}"] for k in ("bof", "th", "combined")},
            "comparison": list(results.values()),
        }
        report["recommended"] = _recommend(report["comparison"])
        report["recommended_knn"] = _recommend(report["comparison"], PAPER_CLASSIFIER)
        report["timings"] = timing_table(data, cv, params.n_words, f"combined/{PAPER_CLASSIFIER}")
        if shipped:
            bar.set_label("shipped FeatureClassifier")
            try:
                report["shipped"] = _shipped(data, splits, params)
            except Exception as exc:  # report, do not fail the evaluation
                report["shipped"] = None
                report["shipped_error"] = f"{type(exc).__name__}: {exc}"
            bar.update(folds)
        if describe_at is not None:
            bar.set_label("Figure-10 sweep")
            sw = run_sweep(describe_at, splits, densities=cols, n_words=sweep_n_words, params=params,
                           area_mm2=area_mm2, bof_factory=bof_factory or single_init_bof_factory,
                           tick=bar)
            report["sweep"] = sw.to_dict()
        report.update(notes or {})
        report["goals"] = _goals(report)
        report["elapsed_s"] = time.perf_counter() - t_start
        report = json_safe(report)
        report["figures"] = _figures(report_dir, report, data, cv, params)
    finally:
        bar.close()
    comb = report["table2"]["combined"]
    report["summary"] = (
        f"{len(data)} features, {folds}-fold CV: accuracy BoF {report['table2']['bof']['accuracy_mean']:.3f}, "
        f"TH {report['table2']['th']['accuracy_mean']:.3f}, combined {comb['accuracy_mean']:.3f} ± "
        f"{comb['accuracy_std']:.3f} (k-NN); best combined: "
        + (f"{report['recommended']['name']} {report['recommended']['accuracy_mean']:.3f}" if report.get("recommended") else "-")
    )
    from ffc_cad.fileio import atomic_write_text

    atomic_write_text(report_dir / "report.json", json.dumps(report, indent=1, allow_nan=False) + "\n")
    atomic_write_text(report_dir / "report.md", render_report_md(report))
    return report


def run_evaluation(
    dataset_dir: str | Path,
    *,
    folds: int = 10,
    seed: int = 0,
    report_dir: str | Path,
    sweep: bool = False,
    params: Params | None = None,
    progress: bool = True,
    cache_dir: str | Path | None = None,
    n_words_grid: Sequence[int] = N_WORDS_GRID,
    classifiers: Sequence[str] | None = None,
) -> dict[str, Any]:
    """Describe a labelled dataset folder once and cross-validate it (``ffc evaluate``).

    Args:
        dataset_dir: folder of ``PART.step`` + ``PART.features.json`` pairs.
        folds: number of stratified folds.
        seed: fold shuffling seed.
        report_dir: output folder for report.md, report.json and the PNGs.
        sweep: also run the Figure-10 grid (N_w 2..15 x ten key point densities; slow).
        params: method parameters (default :class:`Params`).
        progress: progress bars on stderr (only when it is a terminal).
        cache_dir: on-disk descriptor cache (default: ``$FFC_EVAL_CACHE`` if set, else memory only).
        n_words_grid: N_w values compared besides ``params.n_words``.
        classifiers: classifier names compared (default: all).

    Returns:
        The report dict (see :func:`evaluate_data`).

    Raises:
        InputError: missing/empty dataset folder, unlabelled features, a class smaller than ``folds``.
        OutputError: the report folder cannot be written.
    """
    from threadpoolctl import threadpool_limits

    from ffc_cad.evaluation.loading import load_eval_data, mesh_areas, recompute_th, redescribe
    from ffc_cad.pipeline import find_feature_maps

    params = params or Params()
    dataset_dir = Path(dataset_dir)
    if cache_dir is None and os.environ.get("FFC_EVAL_CACHE"):
        cache_dir = Path(os.environ["FFC_EVAL_CACHE"])
    maps = find_feature_maps(dataset_dir)  # InputError on a missing or empty folder
    from ffc_cad.featuremap import load_feature_map

    declared = [f.label for m in maps for f in load_feature_map(m).features if f.label is not None]
    check_class_counts(declared, folds, dataset_dir)  # fail before any tessellation
    with threadpool_limits(limits=1):
        with ProgressBar(len(maps), "describing features", enabled=None if progress else False) as bar:
            data = load_eval_data(dataset_dir, params, tick=bar, cache_dir=cache_dir)
        check_class_counts(data.labels, folds, dataset_dir)
        th_variants: dict[str, np.ndarray] = {}
        th_error = None
        for key, p in th_variant_params(params).items():
            try:
                th_variants[key] = recompute_th(data, p)
            except Exception as exc:  # noqa: BLE001 - reported, the rest of the evaluation goes on
                th_error = f"{type(exc).__name__}: {exc}"
                th_variants = {}
                break
        describe_at = None
        if sweep:
            memo = (str(dataset_dir.resolve()), "")

            def describe_at(vpk: int) -> EvalData:
                if vpk == params.vertices_per_keypoint:
                    return data
                with ProgressBar(len(data), f"describing at {vpk} vertices/key point",
                                 enabled=None if progress else False) as b:
                    return redescribe(data, sweep_params(params, vpk), memo, tick=b, cache_dir=cache_dir)

        report = evaluate_data(data, folds=folds, seed=seed, report_dir=report_dir, params=params,
                               th_variants=th_variants, describe_at=describe_at, area_mm2=mesh_areas(data),
                               progress=progress, dataset_label=str(dataset_dir), n_words_grid=n_words_grid,
                               classifiers=classifiers,
                               notes={"th_variants_error": th_error} if th_error else None)
    return report
