"""Choose the bundled model's learner and vector blocks by nested cross-validation on its training data.

Describes the training set of ``make model`` once (through the evaluation cache, ``$FFC_EVAL_CACHE``,
default ``build/figures/eval-cache``), then runs :func:`ffc_cad.evaluation.selection.nested_selection`
(k-NN, random forest, SVM, gradient boosting; each with a small grid, with and without the
casting-engineer block; folds grouped by part) and writes

* ``docs/evaluation/classifier-selection/selection.json``: every family's outer-fold scores, its
  per-fold choice, the previous recipe's outer score, the winner and the recipe chosen for it;
* ``docs/evaluation/classifier-selection/selection.md``: the same as tables.

No held-out, second-generator or real-part set is read: the choice uses training data only.

    FFC_WORKERS=1 .venv/bin/python benchmarks/select_classifier.py [--data build/model-data]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "evaluation" / "classifier-selection"


def previous_recipe(base):
    """The recipe the bundled model had before this selection: [BoF | TH | 2·shape], k-NN K_N 5."""
    return replace(base, classifier="knn", k_neighbors=5, casting_weight=0.0, shape_weight=2.0, th_weight=1.0,
                   bof_weight=1.0)


def render_md(res: dict[str, Any], data_name: str) -> str:
    """The selection as Markdown tables."""
    classes = res["classes"]
    lines = [f"# Learner chosen by nested cross-validation on `{data_name}`", "",
             f"{res['n_features']} features of {res['n_parts']} parts; {res['outer_folds']} outer x "
             f"{res['inner_folds']} inner folds, stratified and grouped by part (no part on both sides), "
             f"seed {res['seed']}. Each family's grid (crossed with the casting block's weight, 0 = without it) "
             "is searched by the inner folds of each outer training part; the outer folds score the choice.",
             "Written by `benchmarks/select_classifier.py`; no held-out or real-part set was read.", "",
             "| Family | Outer accuracy | Folds | " + " | ".join(f"Recall {c}" for c in classes) + " | Chosen per fold |",
             "|" + "---|" * (4 + len(classes))]
    rows = [(f, res["families"][f]) for f in res["families"]]
    if res.get("reference"):
        rows.append(("previous recipe (fixed, no selection)", res["reference"]))
    for name, r in rows:
        folds = ", ".join(f"{a:.3f}" for a in r["fold_accuracy"])
        chosen = "; ".join(r.get("chosen_per_fold", [])) or ", ".join(f"{k}={v}" for k, v in r["recipe"].items()
                                                                     if k in ("classifier", "k_neighbors", "shape_weight",
                                                                              "casting_weight"))
        mark = "**" if name == res["winner"] else ""
        lines.append(f"| {mark}{name}{mark} | {mark}{r['accuracy']:.3f}{mark} | {folds} | "
                     + " | ".join(f"{r['recall'][c]:.3f}" for c in classes) + f" | {chosen} |")
    ch = res["chosen"]
    lines += ["", f"**Winner: {res['winner']}** (best outer accuracy; a tie would go to the family listed first).",
              f"Its recipe for the bundled model, from the inner procedure on all the training data: `{ch['candidate']}`.",
              "", "Inner-CV accuracy of every candidate on all the training data:", "",
              "| Candidate | Accuracy |", "|---|---|"]
    lines += [f"| {k} | {v:.3f} |" for k, v in sorted(ch["inner_accuracy_on_all"].items(), key=lambda kv: -kv[1])]
    from ffc_cad.evaluation.calibration import calibration_md

    lines += [""] + calibration_md(res["families"][res["winner"]]["calibration"],
                                   f"Calibration of the winner's outer-fold confidences ({res['winner']})")
    lines += ["![reliability](reliability.png)", "",
              "ECE of every family's outer-fold confidences: "
              + ", ".join(f"{f} {r['calibration']['ece']:.3f}" for f, r in res["families"].items()) + ".", ""]
    lines += [f"Run time {res['seconds']['total']:.0f} s."]
    return "\n".join(lines) + "\n"


def write(res: dict[str, Any], out: Path, data_name: str) -> None:
    """Write ``selection.json`` and ``selection.md`` into ``out``."""
    from ffc_cad.fileio import atomic_write_text

    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "selection.json", json.dumps({"data": data_name, **res}, indent=1) + "\n")
    atomic_write_text(out / "selection.md", render_md(res, data_name))
    from ffc_cad.evaluation.calibration import ReliabilityBin, plot_reliability

    bins = [ReliabilityBin(**b) for b in res["families"][res["winner"]]["calibration"]["bins"]]
    plot_reliability(bins, out / "reliability.png", f"{res['winner']}, outer folds of {data_name}")


def _rel(p: Path) -> str:
    """``p`` relative to the repository when it is inside it (a symlinked build/model-data included)."""
    p = Path(os.path.abspath(p))
    return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=ROOT / "build" / "model-data",
                    help="the training set (make model's build/model-data)")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--outer", type=int, default=5)
    ap.add_argument("--inner", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    from threadpoolctl import threadpool_limits

    from ffc_cad.evaluation.loading import load_eval_data
    from ffc_cad.evaluation.selection import nested_selection
    from ffc_cad.params import Params

    base = Params()
    cache = os.environ.get("FFC_EVAL_CACHE", str(ROOT / "build" / "figures" / "eval-cache"))
    t0 = time.perf_counter()
    data = load_eval_data(args.data, base, cache_dir=cache)
    print(f"described {len(data)} features in {time.perf_counter() - t0:.0f} s", flush=True)
    with threadpool_limits(1):  # the machine is shared: one thread for boosting and BLAS
        res = nested_selection(data, base, outer=args.outer, inner=args.inner, seed=args.seed,
                               reference=previous_recipe(base), tick=lambda m: print(m, flush=True))
    write(res, args.out, _rel(args.data))
    print(f"winner {res['winner']}: {res['chosen']['candidate']}; wrote {args.out}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
