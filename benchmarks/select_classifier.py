"""Choose the bundled model's learner and vector blocks by nested cross-validation on its training data,
and fit the temperature of its votes.

Describes the training set of ``make model`` once (through the evaluation cache, ``$FFC_EVAL_CACHE``,
default ``build/figures/eval-cache``), then runs :func:`ffc_cad.evaluation.selection.nested_selection`
(k-NN, random forest, SVM, gradient boosting; each with a small grid, with and without the
casting-engineer block) twice:

* **grouped by part**, which decides: no part on both sides of a split;
* **grouped by feature kind**, reported: every kind of the generator (cored boss, drafted rib, stepped
  pad ...) in a held-out fold is absent from its training side, as kinds the generator does not build
  are on other generators' parts and real castings. Its outer scores are the harder estimate; its
  choice is not used (a model trained on it scored lower on the held-out sets: see the README).

Both runs also score the shipped recipe (``Params()``) as a fixed recipe. The temperature of its
out-of-fold votes grouped by feature kind is the one to put in ``Params.vote_temperature``: the model's
confidence is calibrated for kinds of feature it never saw.

It writes

* ``docs/evaluation/classifier-selection/selection.json``: per grouping, every family's outer-fold
  scores, its per-fold choice, the previous and the shipped recipe's outer scores, the temperatures,
  the winner and the recipe chosen for it (top level: grouped by part; ``by_kind``: the other);
* ``docs/evaluation/classifier-selection/selection.md``: the same as tables, with reliability plots.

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


def _family_table(res: dict[str, Any]) -> list[str]:
    """Each family's outer scores, then the fixed recipes', as a Markdown table (the winner in bold)."""
    classes = res["classes"]
    lines = ["| Family | Outer accuracy | Folds | " + " | ".join(f"Recall {c}" for c in classes) + " | Chosen per fold |",
             "|" + "---|" * (4 + len(classes))]
    rows = [(f, res["families"][f]) for f in res["families"]]
    if res.get("reference"):
        rows.append(("previous recipe (fixed, no selection)", res["reference"]))
    if res.get("shipped"):
        rows.append(("shipped recipe (fixed, no selection)", res["shipped"]))
    for name, r in rows:
        folds = ", ".join(f"{a:.3f}" for a in r["fold_accuracy"])
        chosen = "; ".join(r.get("chosen_per_fold", [])) or ", ".join(
            f"{k}={v}" for k, v in r["recipe"].items()
            if k in ("classifier", "k_neighbors", "shape_weight", "casting_weight", "learning_rate"))
        mark = "**" if name == res["winner"] else ""
        lines.append(f"| {mark}{name}{mark} | {mark}{r['accuracy']:.3f}{mark} | {folds} | "
                     + " | ".join(f"{r['recall'][c]:.3f}" for c in classes) + f" | {chosen} |")
    return lines


def _temperature_md(res: dict[str, Any]) -> list[str]:
    """The shipped recipe's calibration, untempered and tempered, and every learner's temperature."""
    from ffc_cad.evaluation.calibration import calibration_md

    ship = res.get("shipped") or {}
    lines = []
    if "temperature" in ship:
        lines += calibration_md(ship["calibration"], "Shipped recipe, untempered out-of-fold confidences")
        lines += [f"Temperature of its out-of-fold probabilities (fitted to all of them by likelihood): "
                  f"**T = {ship['temperature']:.2f}** (per outer fold, fitted to the other folds: "
                  + ", ".join(f"{t:.2f}" for t in ship["temperature_per_fold"]) + "). Each fold tempered "
                  "with the other folds' temperature:", ""]
        lines += calibration_md(ship["calibration_tempered"], "Shipped recipe, tempered out-of-fold confidences")
    lines += ["ECE of each family's outer-fold confidences: "
              + ", ".join(f"{f} {r['calibration']['ece']:.3f}" for f, r in res["families"].items())
              + "; tempered (cross-fitted): "
              + ", ".join(f"{f} {r['calibration_tempered']['ece']:.3f} (T {r['temperature']:.2f})"
                          for f, r in res["families"].items() if "temperature" in r) + ".", ""]
    return lines


def render_md(res: dict[str, Any], data_name: str) -> str:
    """The selection as Markdown tables."""
    from ffc_cad.evaluation.calibration import calibration_md

    lines = [f"# Learner chosen by nested cross-validation on `{data_name}`", "",
             f"{res['n_features']} features of {res['n_parts']} parts; {res['outer_folds']} outer x "
             f"{res['inner_folds']} inner folds, stratified, seed {res['seed']}. Each family's grid (crossed "
             "with the casting block's weight, 0 = without it) is searched by the inner folds of each outer "
             "training part; the outer folds score the choice.",
             "Written by `benchmarks/select_classifier.py`; no held-out or real-part set was read.", "",
             f"## Grouped by {res['grouped_by']}: decides", "",
             f"No {res['grouped_by']} on both sides of any split ({res['n_groups']} groups).", ""]
    lines += _family_table(res)
    ch = res["chosen"]
    lines += ["", f"**Winner: {res['winner']}** (best outer accuracy; a tie would go to the family listed first).",
              f"Its recipe, from the inner procedure on all the training data: `{ch['candidate']}`.",
              "", "Inner-CV accuracy of every candidate on all the training data:", "",
              "| Candidate | Accuracy |", "|---|---|"]
    lines += [f"| {k} | {v:.3f} |" for k, v in sorted(ch["inner_accuracy_on_all"].items(), key=lambda kv: -kv[1])]
    lines += [""] + calibration_md(res["families"][res["winner"]]["calibration"],
                                   f"Calibration of the winner's outer-fold confidences ({res['winner']})")
    lines += ["![reliability](reliability.png)", ""] + _temperature_md(res)
    kind = res.get("by_kind")
    if kind:
        lines += [f"## Grouped by {kind['grouped_by']}: reported", "",
                  f"No {kind['grouped_by']} on both sides of any split ({kind['n_groups']} groups): the kinds of a "
                  "held-out fold were never seen in training. Its choice is not used for the bundled model.", ""]
        lines += _family_table(kind)
        lines += ["", f"Best here: {kind['winner']}, recipe `{kind['chosen']['candidate']}`.", "",
                  "### Temperature: the shipped recipe on unseen kinds (this is `Params.vote_temperature`)", ""]
        lines += _temperature_md(kind)
        lines += ["![reliability, unseen kinds, tempered](reliability-tempered.png)", ""]
    total = res["seconds"]["total"] + (kind["seconds"]["total"] if kind else 0.0)
    lines += [f"Run time {total:.0f} s."]
    return "\n".join(lines) + "\n"


def write(res: dict[str, Any], out: Path, data_name: str) -> None:
    """Write ``selection.json``, ``selection.md`` and the reliability plots into ``out``."""
    from ffc_cad.fileio import atomic_write_text

    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "selection.json", json.dumps({"data": data_name, **res}, indent=1) + "\n")
    atomic_write_text(out / "selection.md", render_md(res, data_name))
    from ffc_cad.evaluation.calibration import ReliabilityBin, plot_reliability

    bins = [ReliabilityBin(**b) for b in res["families"][res["winner"]]["calibration"]["bins"]]
    plot_reliability(bins, out / "reliability.png", f"{res['winner']}, outer folds of {data_name}")
    ship = (res.get("by_kind") or {}).get("shipped") or {}
    if "calibration_tempered" in ship:
        bins = [ReliabilityBin(**b) for b in ship["calibration_tempered"]["bins"]]
        plot_reliability(bins, out / "reliability-tempered.png",
                         f"shipped, tempered (T {ship['temperature']:.2f}), unseen kinds of {data_name}")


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
    from ffc_cad.evaluation.selection import Grouping, kind_groups, nested_selection
    from ffc_cad.params import Params

    base = Params()
    cache = os.environ.get("FFC_EVAL_CACHE", str(ROOT / "build" / "figures" / "eval-cache"))
    t0 = time.perf_counter()
    data = load_eval_data(args.data, base, cache_dir=cache)
    print(f"described {len(data)} features in {time.perf_counter() - t0:.0f} s", flush=True)
    kinds = kind_groups(data.ids, args.data)
    with threadpool_limits(1):  # the machine is shared: one thread for boosting and BLAS
        res = nested_selection(data, base, outer=args.outer, inner=args.inner, seed=args.seed,
                               reference=previous_recipe(base), shipped=base,
                               tick=lambda m: print("by part:", m, flush=True))
        res["by_kind"] = nested_selection(data, base, outer=args.outer, inner=args.inner, seed=args.seed,
                                          reference=previous_recipe(base), shipped=base, groups=kinds,
                                          grouping=Grouping.FEATURE_KIND,
                                          tick=lambda m: print("by kind:", m, flush=True))
    write(res, args.out, _rel(args.data))
    print(f"winner {res['winner']}: {res['chosen']['candidate']}; wrote {args.out}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
