"""report.md: the paper's Tables 2-3 and Figure 10 laid out with our numbers, plus the comparisons."""

from __future__ import annotations

from typing import Any

from ffc_cad.evaluation.paper import PAPER_FIGURE10_ROW_MEAN, PAPER_TABLE2, PAPER_TABLE3

__all__ = ["render_report_md", "fmt"]

_KIND_TITLES = {"bof": "(a) BoF feature vector", "th": "(b) TH feature vector", "combined": "(c) Combined feature vector"}
_STAGE_TITLES = {
    "tessellation": "Tessellation", "keypoint_sampling": "Keypoint sampling", "pfh": "PFH calculation",
    "th": "TH calculation", "codebook_construction": "Codebook construction", "bof_vector": "BF feature vector evaluation",
    "classifier_fit": "Classifier fit (k-NN database)", "class_identification": "Feature class identification",
    "total": "Total / model",
}


def fmt(x: Any, digits: int = 3) -> str:
    """A number as report.md prints it (``-`` for missing)."""
    if x is None:
        return "-"
    if isinstance(x, (int,)) and not isinstance(x, bool):
        return str(x)
    try:
        return f"{float(x):.{digits}f}"
    except (TypeError, ValueError):
        return str(x)


def _seconds(x: Any) -> str:
    if x is None:
        return "-"
    x = float(x)
    return f"{x * 1000:.2f} ms" if x < 1 else f"{x:.2f} s"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out + [""]


def _confusion_block(res: dict[str, Any], title: str) -> list[str]:
    classes = res["classes"]
    rows = []
    for i, c in enumerate(classes):
        rows.append([c] + [str(v) for v in res["confusion"][i]] + [fmt(res["recall"][c])])
    rows.append(["Precision"] + [fmt(res["precision"][c]) for c in classes] + [""])
    rows.append(["Accuracy", fmt(res["accuracy"])] + [""] * len(classes))
    lines = [f"### {title}", ""]
    lines += _table(["True \\ Predicted"] + classes + ["Recall"], rows)
    lines.append(f"Fold accuracy: {fmt(res['accuracy_mean'])} ± {fmt(res['accuracy_std'])} (mean ± std over folds); "
                 "recall per class over folds: "
                 + ", ".join(f"{c} {fmt(res['recall_mean'][c])} ± {fmt(res['recall_std'][c])}" for c in classes))
    return lines + [""]


def render_report_md(report: dict[str, Any]) -> str:
    """Render the report dict (the content of report.json) as Markdown.

    Args:
        report: as built by :func:`ffc_cad.evaluation.runner.run_evaluation`.

    Returns:
        The Markdown text.
    """
    L: list[str] = ["# ffc-cad evaluation report", ""]
    ds = report["dataset"]
    L += [f"- Dataset: `{ds['path']}` — {ds['n_features']} features: "
          + ", ".join(f"{c} {n}" for c, n in ds["class_counts"].items()),
          f"- {report['folds']}-fold stratified cross-validation, shuffled with seed {report['seed']}; "
          "each fold learns its codebook from its own training features only.",
          f"- Parameters: " + ", ".join(f"{k}={v}" for k, v in report["params"].items()),
          f"- Classifier of Tables 2 and 10: the shipped k-NN vote, K_N = {report['params']['k_neighbors']}, "
          "majority vote (paper), ties to the nearest class.", ""]
    pc = ds.get("per_class") or {}
    if pc:
        L += ["- Size per class: " + "; ".join(
            f"{c} {fmt(v['mean_keypoints'], 1)} key points" + (f", {fmt(v['mean_area_mm2'], 0)} mm²" if v.get("mean_area_mm2") else "")
            for c, v in pc.items()) + " (means)", ""]
    skipped = ds.get("skipped") or []
    if skipped:
        L += [f"- **{len(skipped)} feature(s) left out** (could not be described):"]
        L += [f"  - `{x['id']}` ({x['label']}): {x['reason']}" for x in skipped] + [""]

    L += ["## Table 2: confusion matrices, recall and accuracy", ""]
    for kind in ("bof", "th", "combined"):
        if kind in report["table2"]:
            L += _confusion_block(report["table2"][kind], _KIND_TITLES[kind])
    L += ["### Paper vs ours (Table 2)", ""]
    rows = []
    for kind in ("bof", "th", "combined"):
        if kind not in report["table2"]:
            continue
        r, p = report["table2"][kind], PAPER_TABLE2[kind]
        rec = r["recall"]
        ours_rec = "/".join(fmt(rec.get(c), 2) for c in ("boss", "rib", "other") if c in rec)
        rows.append([kind, fmt(p["accuracy"], 2), fmt(r["accuracy"]), "/".join(fmt(x, 2) for x in p["recall"]), ours_rec])
    L += _table(["Vector", "Paper accuracy", "Our accuracy", "Paper recall boss/rib/other", "Our recall"], rows)

    if report.get("shipped"):
        c = report["shipped"]["config"]
        L += _confusion_block(report["shipped"], f"Shipped recipe: `FeatureClassifier`, vector {c.get('vector')}, "
                                                 f"K_N {c.get('k_neighbors')} (its own codebook per fold)")
        if report["shipped"].get("calibration"):
            from ffc_cad.evaluation.calibration import calibration_md

            L += calibration_md(report["shipped"]["calibration"], "Calibration of the shipped classifier's confidence "
                                "(out-of-fold votes)")

    t = report["timings"]
    L += ["## Table 3: processing time", "",
          f"Per feature (mean over {ds['n_features']} features, {fmt(t.get('mean_keypoints'), 1)} key points each) "
          "unless stated; codebook construction is per codebook fitted on a fold's training set.", ""]
    for phase, title in (("learning", "(a) Learning phase"), ("identification", "(b) Identification phase (per model)")):
        rows = [[_STAGE_TITLES.get(k, k), _seconds(v), _seconds(PAPER_TABLE3[phase].get(k))] for k, v in t[phase].items()]
        L += [f"### {title}", ""] + _table(["Stage", "Ours", "Paper"], rows)

    comp = report.get("comparison", [])
    if comp:
        L += ["## Beyond the paper: classifiers, N_w and TH variants on the same folds", "",
              "Accuracy = mean ± std over folds; recall = pooled over folds. Picking the best of many "
              "configurations on the same folds is optimistic: confirm a choice on another fold seed or dataset.", ""]
        classes = report["classes"]
        for group, title in (("table2", "Paper's configuration"),
                             ("shipped", "Shipped vector and learner (chosen by nested CV: "
                                         "docs/evaluation/classifier-selection)"),
                             ("classifiers", "Classifiers"),
                             ("transforms", "Vector transforms (Hellinger: square-rooted histograms)"),
                             ("th_weight", "Weight of the TH block in the combined vector"),
                             ("knn_grid", "Paper's k-NN: joint N_w x TH weight grid"),
                             ("extensions", "Extension (not the paper's): the orientation-and-proportion block "
                                            "(descriptors/proportions.py)"),
                             ("n_words", "Visual words N_w"), ("th", "Thickness histogram variants")):
            rows = []
            for r in comp:
                if r["config"]["group"] != group:
                    continue
                c = r["config"]
                th_name = report.get("th_default_variant", "default") if c["th_variant"] == "default" else c["th_variant"]
                clf = c["classifier"] + (f", K_N {c['k_neighbors']}" if c.get("k_neighbors") else "")
                rows.append([r["name"], c.get("vector", c["kind"]), clf, fmt(c["n_words"]), str(th_name or "-"),
                             f"{fmt(r['accuracy_mean'])} ± {fmt(r['accuracy_std'])}"]
                            + [fmt(r["recall"][k]) for k in classes])
            if rows:
                L += [f"### {title}", ""]
                L += _table(["Configuration", "Vector", "Classifier", "N_w", "TH", "Accuracy"]
                            + [f"Recall {k}" for k in classes], rows)
        for key, label in (("recommended", "Best combined configuration (any classifier)"),
                           ("recommended_knn", "Best combined configuration with the paper's k-NN (settable in "
                                               "`FeatureClassifier` / `Params`)")):
            best = report.get(key)
            if best:
                L += [f"**{label}:** `{best['name']}` — accuracy {fmt(best['accuracy_mean'])} ± "
                      f"{fmt(best['accuracy_std'])}, minimum class recall {fmt(best['min_recall'])}.", ""]

    sw = report.get("sweep")
    if sw:
        cols = [f"{fmt(d, 2)} ({v})" for d, v in zip(sw["relative_density"], sw["vertices_per_keypoint"])]
        for kind in sw["accuracy"]:
            label = "BoF feature vector (as the paper)" if kind == "bof" else f"{kind} feature vector"
            L += [f"## Figure 10: accuracy vs N_w and key point density — {label}", "",
                  "k-NN on the same folds; each fold's codebook (one k-means++ initialisation) is fitted on its "
                  "training features at that density. Columns: density relative to the densest (vertices per key point); "
                  + ("measured key points/mm²: " + ", ".join(fmt(x, 4) for x in sw["keypoints_per_mm2"])
                     if all(x is not None for x in sw["keypoints_per_mm2"]) else
                     "mean key points per feature: " + ", ".join(fmt(x, 1) for x in sw["mean_keypoints"])) + ".", ""]
            rows = []
            for i, w in enumerate(sw["n_words"]):
                rows.append([str(w)] + [fmt(a, 2) for a in sw["accuracy"][kind][i]]
                            + [fmt(sw["row_mean"][kind][i], 2), fmt(sw["row_std"][kind][i], 2),
                               fmt(PAPER_FIGURE10_ROW_MEAN.get(w), 2) if kind == "bof" else "-"])
            L += _table(["N_w"] + cols + ["Average", "Std", "Paper average"], rows)
            for vpk, msg in sw.get("errors", {}).items():
                L += [f"- column {vpk} vertices/key point not described: {msg}"]
            if sw.get("errors"):
                L.append("")

    g = report.get("goals")
    if g:
        L += ["## Goals", ""]
        L += _table(["Goal", "Value", "Met"], [[x["goal"], x["value"], "yes" if x["met"] else "NO"] for x in g])
    figs = report.get("figures", {})
    if figs:
        L += ["## Figures", ""] + [f"![{k}]({v})" for k, v in figs.items()] + [""]
    return "\n".join(L)
