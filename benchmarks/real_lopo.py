"""Real parts, leave-one-part-out: would adding the labelled real parts to the training data help?

The bundled model is trained (``make model``) on the generated set ``ffc synth --preset large --seed
2026``. ``ffc train`` accepts several folders, so the hand-labelled real parts of
``benchmarks/realparts`` could be added to it. Scoring such a model on those parts would score it on its
training data, so this command repeats the shipped training (``ffc train``'s
:meth:`FeatureClassifier.fit`, default :class:`~ffc_cad.params.Params`: codebook, vectors and learner
refitted every time, no sample weights) once per real part, on the generated set plus every other real
part, and labels the held-out part (:func:`ffc_cad.evaluation.lopo.leave_one_part_out`). For
comparison it scores the model trained on the generated set alone (the training of the bundled
model) on the same features. Nothing is chosen by these numbers: they are reported once.

Writes ``OUT/real-lopo.json`` and ``OUT/real-lopo.md`` (per part, per class, confusion, the command,
the recipe). Skips with a message when ``../shared/realparts`` is absent. Descriptions go through the
evaluation cache (``$FFC_EVAL_CACHE``, default ``build/figures/eval-cache``, shared with ``make figures``
and ``benchmarks/select_classifier.py``).

    FFC_WORKERS=1 .venv/bin/python benchmarks/real_lopo.py --out docs/evaluation/real-lopo
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED_REALPARTS = ROOT.parent / "shared" / "realparts"
#: the generated half of the bundled model's training data (``make model``)
SYNTH_PRESET, SYNTH_SEED = "large", 2026
COMMAND = "FFC_WORKERS=1 .venv/bin/python benchmarks/real_lopo.py --out docs/evaluation/real-lopo"


def _rel(p: Path) -> str:
    try:
        return str(Path(p).resolve().relative_to(ROOT))
    except ValueError:
        return str(p)


def _synth_set(folder: Path) -> Path:
    """The ``make model`` generated set in ``folder`` (generated unless its manifest says it is there)."""
    from ffc_cad.synth import generate_dataset

    manifest = folder / "manifest.json"
    if manifest.is_file():
        m = json.loads(manifest.read_text())
        if m.get("preset") == SYNTH_PRESET and m.get("seed") == SYNTH_SEED:
            return folder
    t0 = time.perf_counter()
    generate_dataset(folder, None, SYNTH_SEED, preset=SYNTH_PRESET, overwrite=True)
    print(f"generated {folder} in {time.perf_counter() - t0:.0f} s", flush=True)
    return folder


def _scores(labels: list[str], predicted: list[str], classes: list[str]) -> dict:
    from ffc_cad.evaluation.metrics import confusion, recall_precision

    cm = confusion(labels, predicted, classes)
    recall, precision, acc = recall_precision(cm)
    return {"accuracy": float(acc), "confusion": cm.tolist(),
            "recall": {c: (None if r != r else float(r)) for c, r in zip(classes, recall)},
            "precision": {c: (None if p != p else float(p)) for c, p in zip(classes, precision)}}


def run(synth_dir: Path, real_dir: Path, workers: int | None) -> dict:
    """Describe both sets, score the generated-only model and the leave-one-part-out models."""
    from ffc_cad.evaluation.folds import class_order
    from ffc_cad.evaluation.loading import load_eval_data
    from ffc_cad.evaluation.lopo import leave_one_part_out, part_of
    from ffc_cad.learning.classifier import FeatureClassifier
    from ffc_cad.params import Params

    params = Params()  # what `ffc train` (and so `make model`) trains with
    # the cache `make figures` and benchmarks/select_classifier.py fill: the training set is described once
    cache = os.environ.get("FFC_EVAL_CACHE", str(ROOT / "build" / "figures" / "eval-cache"))
    timings = {}
    t0 = time.perf_counter()
    synth = load_eval_data(synth_dir, params, cache_dir=cache, workers=workers)
    timings["describe_synth_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    real = load_eval_data(real_dir, params, cache_dir=cache, workers=workers)
    timings["describe_real_s"] = time.perf_counter() - t0
    print(f"described {len(synth)} generated and {len(real)} real features", flush=True)

    t0 = time.perf_counter()
    synth_only = FeatureClassifier(params).fit(list(synth.descriptors), list(synth.labels))
    pred_synth = [str(p) for p in synth_only.predict(list(real.descriptors))]
    timings["synthetic_only_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    lopo = leave_one_part_out((list(synth.descriptors), list(synth.labels)),
                              (list(real.descriptors), list(real.labels), list(real.ids)), params,
                              progress=lambda n, total, part: print(f"  fold {n}/{total}: {part}", flush=True))
    timings["lopo_s"] = time.perf_counter() - t0

    labels = list(real.labels)
    classes = class_order(labels + list(synth.labels))
    per_part = []
    for fold in lopo["folds"]:
        rows = [i for i, fid in enumerate(real.ids) if part_of(fid) == fold["part"]]
        per_part.append({"part": fold["part"], "n_features": len(rows), "n_train": fold["n_train"],
                         "correct_lopo": sum(lopo["predicted"][i] == labels[i] for i in rows),
                         "correct_synthetic_only": sum(pred_synth[i] == labels[i] for i in rows)})
    return {
        "schema": "ffc-real-lopo/1",
        "command": COMMAND,
        "recipe": {"procedure": "FeatureClassifier(Params()).fit on the generated set + the real parts but one "
                                "(codebook, vectors, learner refitted per fold; no sample weights)",
                   "params": params.to_dict(),
                   "synthetic": {"folder": _rel(synth_dir), "preset": SYNTH_PRESET, "seed": SYNTH_SEED,
                                 "n_features": len(synth), "class_counts": {c: list(synth.labels).count(c) for c in classes}},
                   "real": {"folder": _rel(real_dir), "n_features": len(real), "n_parts": len(per_part),
                            "class_counts": {c: labels.count(c) for c in classes},
                            "skipped": list(real.extra.get("skipped", []))}},
        "classes": classes,
        "lopo": _scores(labels, lopo["predicted"], classes),
        "synthetic_only": _scores(labels, pred_synth, classes),
        "parts": per_part,
        "features": [{"id": i, "label": t, "lopo": a, "synthetic_only": b}
                     for i, t, a, b in zip(real.ids, labels, lopo["predicted"], pred_synth)],
        "timings": {k: round(v, 1) for k, v in timings.items()},
    }


def render_md(r: dict) -> str:
    """The report as Markdown."""
    from ffc_cad.evaluation.report_md import fmt

    classes = r["classes"]
    real, syn = r["recipe"]["real"], r["recipe"]["synthetic"]
    lines = ["# Real parts, leave-one-part-out", "",
             f"`{r['command']}`", "",
             f"{real['n_features']} hand-labelled features on {real['n_parts']} real parts (`{real['folder']}`). "
             f"For each part, a model is trained as `make model` trains the bundled one "
             f"(`ffc train`, default Params: learner `{r['recipe']['params']['classifier']}`, codebook, vectors and "
             f"learner refitted, no sample weights) on the generated set (`ffc synth --preset {syn['preset']} "
             f"--seed {syn['seed']}`, {syn['n_features']} features) plus the real features of the other parts, "
             "and labels the held-out part. *Generated only* is the model trained on the generated set alone "
             "(the bundled model's training), on the same features.", "",
             "| model | accuracy | " + " | ".join(f"recall {c}" for c in classes) + " |",
             "|---|---|" + "---|" * len(classes)]
    for key, name in (("lopo", "generated + other real parts (leave-one-part-out)"), ("synthetic_only", "generated only")):
        s = r[key]
        lines.append(f"| {name} | **{fmt(s['accuracy'])}** | " + " | ".join(fmt(s["recall"][c]) for c in classes) + " |")
    gained = sum(f["lopo"] == f["label"] != f["synthetic_only"] for f in r["features"])
    lost = sum(f["synthetic_only"] == f["label"] != f["lopo"] for f in r["features"])
    lines += ["", f"Paired: {gained} features are right only with the real parts added, {lost} only without them."]
    for key, name in (("lopo", "Leave-one-part-out"), ("synthetic_only", "Generated only")):
        lines += ["", f"{name}, confusion (rows true, columns predicted):", "",
                  "| true \\ predicted | " + " | ".join(classes) + " |", "|---|" + "---|" * len(classes)]
        lines += [f"| {c} | " + " | ".join(str(v) for v in row) + " |" for c, row in zip(classes, r[key]["confusion"])]
    lines += ["", "Per part (correct / features):", "", "| part | features | leave-one-part-out | generated only |",
              "|---|---|---|---|"]
    lines += [f"| {p['part']} | {p['n_features']} | {p['correct_lopo']} | {p['correct_synthetic_only']} |"
              for p in r["parts"]]
    wrong = [f for f in r["features"] if f["lopo"] != f["label"]]
    lines += ["", f"Misclassified under leave-one-part-out ({len(wrong)}):", ""]
    lines += [f"- `{f['id']}`: {f['label']} -> {f['lopo']} (generated only: {f['synthetic_only']})" for f in wrong]
    if real["skipped"]:
        lines += ["", f"Left out ({len(real['skipped'])}):", ""]
        lines += [f"- `{s['id']}`: {s['reason']}" for s in real["skipped"]]
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "evaluation" / "real-lopo", help="report folder")
    ap.add_argument("--synth", type=Path, default=ROOT / "build" / "model-data",
                    help="the generated training set (generated there unless present; default %(default)s)")
    ap.add_argument("--realparts", type=Path, default=ROOT / "benchmarks" / "realparts", help="labelled real parts")
    ap.add_argument("--workers", type=int, default=None, help="description workers (default FFC_WORKERS or CPUs)")
    args = ap.parse_args()
    if not SHARED_REALPARTS.is_dir():
        print(f"skipped: {SHARED_REALPARTS} is absent (the real parts are not in this checkout)")
        return 0
    from ffc_cad.errors import FFCError
    from ffc_cad.fileio import atomic_write_text

    try:
        report = run(_synth_set(args.synth), args.realparts, args.workers)
    except FFCError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out / "real-lopo.json", json.dumps(report, indent=1, allow_nan=False) + "\n")
    atomic_write_text(args.out / "real-lopo.md", render_md(report))
    print(f"leave-one-part-out accuracy {report['lopo']['accuracy']:.3f}, generated only "
          f"{report['synthetic_only']['accuracy']:.3f}; wrote {_rel(args.out)}/real-lopo.json|md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
