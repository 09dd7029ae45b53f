"""The real development set through the bundled model, with the kinds of each feature's nearest training features.

Usage::

    FFC_WORKERS=1 .venv/bin/python benchmarks/real_neighbours.py [--dev benchmarks/realparts]
        [--steps ../shared/realparts] [--train build/model-data] [--out docs/evaluation/real-neighbours]

For every hand-labelled feature of ``--dev`` this runs what ``ffc classify PART --features MAP --report``
runs (:func:`ffc_cad.api.classify` with the bundled model), and names the generator kind (``boss-post``,
``other-lug`` ...) of each of the report's nearest training features, read from the training set's
manifest (``make model``'s ``build/model-data/manifest.json``, checked to be the model's own training set
feature by feature). It says, for each error of the learner, what the training set holds nearest to it:
a kind the generator lacks (neighbours of the wrong class), or a learner that overrides neighbours of
the right class. Nothing is chosen by it: it is a diagnostic, reported once per bundled model.

``--out PREFIX`` writes ``PREFIX/real-neighbours.json`` (per feature) and ``PREFIX/real-neighbours.md``.
Exits 2 with a one-line error when a part, the manifest, or a training feature's kind is missing.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from extraction import REPO, add_dev_arguments, dev_parts, repo_relative  # noqa: E402 - the real set's part lookup

from ffc_cad import api  # noqa: E402
from ffc_cad.api import default_model_path, load_model  # noqa: E402

__all__ = ["training_kinds", "neighbour_majority", "main"]

COMMAND = "FFC_WORKERS=1 .venv/bin/python benchmarks/real_neighbours.py --out docs/evaluation/real-neighbours"


def training_kinds(manifest: Path, feature_ids: list[str]) -> dict[str, str]:
    """``{"part_0001.step#boss-1": "boss-round", ...}`` for every training feature of the model.

    Args:
        manifest: ``ffc synth``'s ``manifest.json`` of the model's training set.
        feature_ids: the model's ``feature_ids_``.

    Raises:
        ValueError: a training feature of the model has no kind in the manifest (another training set).
    """
    m = json.loads(Path(manifest).read_text())
    kinds = {f"{r['step']}#{fid}": k for r in m["records"] for fid, k in r["kinds"].items()}
    missing = [f for f in feature_ids if f not in kinds]
    if missing:
        raise ValueError(f"{len(missing)} of the model's {len(feature_ids)} training features have no kind there "
                         f"(first: {missing[0]}): not the model's training set")
    return kinds


def neighbour_majority(labels: list[str]) -> str | None:
    """The label most of ``labels`` carry, or None when two labels tie for most."""
    counts = Counter(labels).most_common()
    if not counts or (len(counts) > 1 and counts[0][1] == counts[1][1]):
        return None
    return counts[0][0]


def _rows(step: Path, fmap: Path, kinds: dict[str, str]) -> list[dict[str, Any]]:
    report = api.classify(step, fmap)
    rows = []
    for f in report.features:
        near = [{"id": n["id"], "label": n["label"], "kind": kinds[n["id"]]} for n in f.neighbours]
        rows.append({"part": step.name, "id": f.id, "label": f.true_label, "predicted": f.label,
                     "confidence": round(float(f.confidence), 3),
                     "votes": {k: round(float(v), 3) for k, v in f.votes.items()},
                     "neighbours": near,
                     "neighbour_majority": neighbour_majority([n["label"] for n in near])})
    return rows


def _summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [r for r in rows if r["predicted"] is not None]
    learner = [r["predicted"] == r["label"] for r in ok]
    near = [r["neighbour_majority"] == r["label"] for r in ok]
    return {"features": len(rows), "classified": len(ok),
            "learner_right": sum(learner), "neighbours_right": sum(near),
            "both_right": sum(a and b for a, b in zip(learner, near)),
            "learner_only": sum(a and not b for a, b in zip(learner, near)),
            "neighbours_only": sum(b and not a for a, b in zip(learner, near)),
            "neither": sum(not a and not b for a, b in zip(learner, near))}


def _markdown(res: dict[str, Any]) -> str:
    s = res["summary"]
    lines = ["# The real development set and its nearest training features", "", f"`{res['command']}`", "",
             f"Model: `{res['model']}` (learner `{res['learner']}`; the report's {res['k']} nearest training "
             f"features by the combined vector, their generator kinds from `{res['train_manifest']}`). "
             "*Neighbour majority* is the label most of them carry (none on a tie). Nothing is chosen by "
             "these numbers.", "",
             "| features | learner right | neighbour majority right | both | learner only | neighbours only | neither |",
             "|---|---|---|---|---|---|---|",
             f"| {s['classified']} | {s['learner_right']} | {s['neighbours_right']} | {s['both_right']} | "
             f"{s['learner_only']} | {s['neighbours_only']} | {s['neither']} |", "",
             "Errors of the learner (true -> predicted, its votes; the neighbours' kinds, nearest first):", ""]
    for r in res["features"]:
        if r["predicted"] == r["label"]:
            continue
        votes = ", ".join(f"{k} {v:.2f}" for k, v in sorted(r["votes"].items()))
        kinds = ", ".join(n["kind"] for n in r["neighbours"])
        lines.append(f"- `{r['part']}#{r['id']}`: {r['label']} -> {r['predicted']} ({votes}); {kinds}")
    lines += ["", "Kinds nearest to the errors, by the error's true label (count over their neighbour lists):", ""]
    by_truth: dict[str, Counter[str]] = {}
    for r in res["features"]:
        if r["predicted"] != r["label"]:
            by_truth.setdefault(str(r["label"]), Counter()).update(n["kind"] for n in r["neighbours"])
    for lab in sorted(by_truth):
        lines.append(f"- true {lab}: " + ", ".join(f"{k} {c}" for k, c in by_truth[lab].most_common()))
    lines += ["", f"Machine: {res['machine']}; {res['seconds']:.0f} s."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the diagnostic; prints the tables, optionally writes ``--out``. Returns the exit code."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_dev_arguments(ap)
    ap.add_argument("--train", default=str(REPO / "build" / "model-data"),
                    help="the bundled model's training set (make model's folder, with manifest.json)")
    ap.add_argument("--out", help="write OUT/real-neighbours.json and OUT/real-neighbours.md")
    args = ap.parse_args(argv)
    manifest = Path(args.train) / "manifest.json"
    if not manifest.is_file():
        print(f"error: {manifest}: no training manifest (run make model)", file=sys.stderr)
        return 2
    clf = load_model(default_model_path())
    try:
        kinds = training_kinds(manifest, list(clf.feature_ids_))
    except ValueError as e:
        print(f"error: {manifest}: {e}", file=sys.stderr)
        return 2
    steps, missing = dev_parts(Path(args.dev), Path(args.steps))
    if missing:
        print(f"error: {args.steps}: part files not found for {', '.join(missing)}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    rows = [r for step, fm in steps for r in _rows(step, fm, kinds)]
    res = {"command": COMMAND, "model": repo_relative(default_model_path()),
           "learner": clf.params_.classifier, "k": clf.params_.k_neighbors,
           "train_manifest": repo_relative(manifest),
           "machine": f"{platform.machine()}, {platform.python_version()}",
           "seconds": time.perf_counter() - t0, "summary": _summary(rows), "features": rows}
    md = _markdown(res)
    print(md)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "real-neighbours.json").write_text(json.dumps(res, indent=1) + "\n")
        (out / "real-neighbours.md").write_text(md + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
