"""``ffc evaluate --model``: score a trained model on a labelled folder it never saw (no cross-validation).

The folder is read by the training loader (:func:`ffc_cad.pipeline.describe_dataset`), described with
the model's own parameters and classified by the model, so the figure is that of the model as shipped.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ffc_cad.errors import OutputError
from ffc_cad.evaluation.metrics import summarise
from ffc_cad.evaluation.report_md import fmt
from ffc_cad.evaluation.runner import json_safe
from ffc_cad.evaluation.vectors import shipped_kind, vector_label

__all__ = ["HOLDOUT_SCHEMA", "score_model", "score_described", "render_holdout_md", "feature_kinds"]

HOLDOUT_SCHEMA = "ffc-holdout/1"


def score_model(clf: Any, dataset_dir: str | Path, *, model_name: str, report_dir: str | Path | None = None,
                workers: int | None = None, progress: Callable[[int, int, str], None] | None = None) -> dict[str, Any]:
    """Classify every labelled feature of ``dataset_dir`` with ``clf`` and compare with the labels.

    Args:
        clf: a fitted :class:`~ffc_cad.learning.classifier.FeatureClassifier`.
        dataset_dir: folder of ``PART.step`` + ``PART.features.json`` pairs with labels.
        model_name: what the report calls the model (its file, or ``bundled``).
        report_dir: when given, ``holdout.json`` and ``holdout.md`` are written there.
        workers: worker processes for the description.
        progress: called as ``progress(done, total, part)``.

    Returns:
        The report dict: accuracy, confusion, recall and precision per class, every feature's prediction.

    Raises:
        InputError: no maps, unlabelled features, bad parts or face references (as ``ffc train``).
        OutputError: the report folder cannot be written.
    """
    from ffc_cad.pipeline import describe_dataset

    if report_dir is not None:
        report_dir = Path(report_dir)
        try:
            report_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot create the report folder ({exc.strerror})", report_dir) from None
    data = describe_dataset(dataset_dir, clf.params_, progress=progress, workers=workers)
    return score_described(clf, data, model_name=model_name, dataset=str(dataset_dir), report_dir=report_dir,
                           kinds=feature_kinds(dataset_dir))


def feature_kinds(dataset_dir: str | Path) -> dict[str, str]:
    """What each labelled feature is, for reading a report: ``PART#id`` -> the ``kind`` string of its map
    entry, or the kind ``ffc synth``'s ``manifest.json`` gives it. Features with neither are left out.

    Args:
        dataset_dir: folder of ``PART.step`` + ``PART.features.json`` pairs.

    Returns:
        ``{"PART#id": kind}``, ``PART`` the part file's name as the reports name it. Unreadable maps are
        skipped: the description reports them.
    """
    out: dict[str, str] = {}
    folder = Path(dataset_dir)
    manifest = folder / "manifest.json"
    if manifest.is_file():
        try:
            for r in json.loads(manifest.read_text())["records"]:
                out.update({f"{Path(r['step']).name}#{fid}": str(k) for fid, k in r.get("kinds", {}).items()})
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            pass
    for path in sorted(folder.glob("*.features.json")):
        try:
            fmap = json.loads(path.read_text())
            part = Path(str(fmap["part"])).name
            out.update({f"{part}#{f['id']}": str(f["kind"]) for f in fmap["features"] if "kind" in f})
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            continue
    return out


def score_described(clf: Any, data: Any, *, model_name: str, dataset: str,
                    report_dir: Path | None = None, kinds: dict[str, str] | None = None) -> dict[str, Any]:
    """:func:`score_model` on features already described with the model's parameters.

    Args:
        clf: the fitted classifier.
        data: a :class:`ffc_cad.pipeline.DatasetDescriptors` (described with ``clf.params_``' descriptor settings).
        model_name: what the report calls the model.
        dataset: what the report calls the folder.
        report_dir: an existing folder for ``holdout.json`` and ``holdout.md``, or None.
        kinds: ``PART#id`` -> what the feature is (:func:`feature_kinds`), shown beside each error.

    Returns:
        The report dict (see :func:`score_model`).
    """
    params = clf.params_
    known = [str(c) for c in clf.classes_]
    classes = known + sorted(set(data.labels) - set(known))  # a class the model lacks counts as an error
    pred = [str(p) for p in clf.predict(data.descriptors)] if data.descriptors else []
    kind = shipped_kind(params)
    res = summarise(data.labels, [np.arange(len(pred))], pred, classes, model_name,
                    {"vector": vector_label(kind, params), "classifier": "FeatureClassifier",
                     "k_neighbors": params.k_neighbors, "learner": params.classifier}).to_dict()
    report = {
        "schema": HOLDOUT_SCHEMA, "dataset": dataset, "model": model_name, "params": params.to_dict(),
        "n_features": len(pred), "classes": classes, "accuracy": res["accuracy"], "recall": res["recall"],
        "precision": res["precision"], "confusion": res["confusion"], "config": res["config"],
        "features": [{"id": i, "label": t, "predicted": p, **({"kind": kinds[i]} if kinds and i in kinds else {})}
                     for i, t, p in zip(data.ids, data.labels, pred)],
        "skipped": [{"id": i, "reason": r} for i, r in data.skipped],
    }
    report = json_safe(report)
    if report_dir is not None:
        from ffc_cad.fileio import atomic_write_text

        atomic_write_text(report_dir / "holdout.json", json.dumps(report, indent=1, allow_nan=False) + "\n")
        atomic_write_text(report_dir / "holdout.md", render_holdout_md(report))
    return report


def render_holdout_md(report: dict[str, Any]) -> str:
    """The hold-out report as Markdown: the confusion matrix, recall and the misclassified features."""
    classes = report["classes"]
    c = report["config"]
    lines = [f"# Hold-out score of `{report['model']}` on `{report['dataset']}`", "",
             f"{report['n_features']} features; model: `FeatureClassifier`, vector {c['vector']}, "
             f"learner {c.get('learner', 'knn')}, K_N {c['k_neighbors']}. **Accuracy {fmt(report['accuracy'])}**.", "",
             "| True \\ Predicted | " + " | ".join(classes) + " | Recall |",
             "|" + "---|" * (len(classes) + 2)]
    for i, t in enumerate(classes):
        lines.append(f"| {t} | " + " | ".join(str(v) for v in report["confusion"][i])
                     + f" | {fmt(report['recall'].get(t))} |")
    wrong = [f for f in report["features"] if f["label"] != f["predicted"]]
    lines += ["", f"Misclassified ({len(wrong)}):", ""]
    lines += [f"- `{f['id']}`: {f['label']} -> {f['predicted']}" + (f" ({f['kind']})" if f.get("kind") else "")
              for f in wrong]
    if report["skipped"]:
        lines += ["", f"Left out ({len(report['skipped'])}):", ""]
        lines += [f"- `{s['id']}`: {s['reason']}" for s in report["skipped"]]
    return "\n".join(lines) + "\n"
