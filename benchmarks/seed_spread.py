"""How far do the hold-out figures move with the training set's seed alone?

The bundled model is trained (``make model``) on ``ffc synth --preset large --seed 2026``, and every
hold-out figure in the README is that one model's. The learners are deterministic given their data, so
a figure moves between releases because the training set changed (another generator, another draw),
not because of a random state. This command measures that spread for the shipped recipe: it trains
``FeatureClassifier(Params())`` (what ``ffc train`` does) on the ``large`` preset drawn with a few seeds,
the shipped one first, and scores each on the hold-out sets the README reports. Seed 2026 is the
bundled model's training set; its row reproduces the bundled model's figures only when the evaluation
cache holds the descriptions ``ffc train`` had (a feature meshed by another strategy in another run
makes the two differ: README, *Known limits*). Nothing is chosen by these numbers, and the shipped model stays the
seed-2026 one whatever they give: they say how much one model's figure can be trusted to a digit.

Writes ``OUT/seed-spread.json`` and ``OUT/seed-spread.md``. Descriptions go through the evaluation cache
(``$FFC_EVAL_CACHE``, default ``build/figures/eval-cache``, shared with ``make figures``). The real
parts are left out with a message when ``../shared/realparts`` is absent.

    FFC_WORKERS=2 .venv/bin/python benchmarks/seed_spread.py --out docs/evaluation/seed-spread
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PRESET, SHIPPED_SEED = "large", 2026
SEEDS = (2026, 2027, 2028)
COMMAND = "FFC_WORKERS=2 .venv/bin/python benchmarks/seed_spread.py --out docs/evaluation/seed-spread"
SETS = (("holdout", ROOT / "benchmarks" / "holdout" / "parts"),
        ("holdout2", ROOT / "benchmarks" / "holdout2" / "parts"),
        ("holdout3", ROOT / "benchmarks" / "holdout3" / "parts"),
        ("realparts", ROOT / "benchmarks" / "realparts"))


def _training_set(seed: int) -> Path:
    """The ``large`` preset drawn with ``seed``: ``make model``'s folder for the shipped seed (the bundled
    model's own set), else ``build/seed-spread/s<seed>``, drawn once per generator."""
    from ffc_cad.synth.dataset import cached_dataset

    if seed == SHIPPED_SEED:
        return ROOT / "build" / "model-data"
    return cached_dataset(ROOT / "build" / f"seed-spread/s{seed}", seed, PRESET)


def _score(labels: list[str], predicted: list[str]) -> dict:
    classes = sorted(set(labels))
    right = [p == t for p, t in zip(predicted, labels)]
    recall = {c: sum(r for r, t in zip(right, labels) if t == c) / labels.count(c) for c in classes}
    return {"accuracy": sum(right) / len(right), "recall": recall, "n": len(labels)}


def run(seeds: tuple[int, ...], workers: int | None) -> dict:
    """Train the shipped recipe on each seed's set and score it on every hold-out set there is."""
    from ffc_cad.evaluation.loading import load_eval_data
    from ffc_cad.learning.classifier import FeatureClassifier
    from ffc_cad.params import Params

    params = Params()
    cache = os.environ.get("FFC_EVAL_CACHE", str(ROOT / "build" / "figures" / "eval-cache"))
    tests = {}
    for name, folder in SETS:
        if not any(folder.glob("*.features.json")):
            print(f"skipped {name}: no feature maps in {folder}", flush=True)
            continue
        tests[name] = load_eval_data(folder, params, cache_dir=cache, workers=workers)
    runs = []
    for seed in seeds:
        t0 = time.perf_counter()
        train = load_eval_data(_training_set(seed), params, cache_dir=cache, workers=workers)
        clf = FeatureClassifier(params).fit(list(train.descriptors), list(train.labels))
        scores = {name: _score(list(d.labels), [str(p) for p in clf.predict(list(d.descriptors))])
                  for name, d in tests.items()}
        runs.append({"seed": seed, "n_train": len(train), "scores": scores,
                     "seconds": round(time.perf_counter() - t0, 1)})
        print(f"seed {seed}: " + ", ".join(f"{n} {s['accuracy']:.3f}" for n, s in scores.items()), flush=True)
    spread = {}
    for name in tests:
        acc = [r["scores"][name]["accuracy"] for r in runs]
        spread[name] = {"mean": statistics.fmean(acc), "sd": statistics.stdev(acc) if len(acc) > 1 else 0.0,
                        "min": min(acc), "max": max(acc)}
    return {"schema": "ffc-seed-spread/1", "command": COMMAND, "preset": PRESET, "shipped_seed": SHIPPED_SEED,
            "params": params.to_dict(), "runs": runs, "spread": spread}


def render_md(r: dict) -> str:
    """The report as Markdown."""
    names = list(r["spread"])
    lines = ["# Hold-out figures against the training set's seed", "", f"`{r['command']}`", "",
             f"The shipped recipe (`FeatureClassifier(Params())`, learner `{r['params']['classifier']}`) trained on "
             f"`ffc synth --preset {r['preset']}` drawn with each seed, scored on each hold-out set. Seed "
             f"{r['shipped_seed']} is the bundled model's training set. Nothing is chosen by these numbers.", "",
             "| training seed | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for run_ in r["runs"]:
        cells = []
        for n in names:
            s = run_["scores"][n]
            rec = " / ".join(f"{s['recall'][c]:.2f}" for c in ("boss", "rib", "other") if c in s["recall"])
            cells.append(f"{s['accuracy']:.3f} ({rec})")
        mark = " (shipped)" if run_["seed"] == r["shipped_seed"] else ""
        lines.append(f"| {run_['seed']}{mark} | " + " | ".join(cells) + " |")
    lines.append("| mean ± sd (min-max) | " + " | ".join(
        f"{r['spread'][n]['mean']:.3f} ± {r['spread'][n]['sd']:.3f} ({r['spread'][n]['min']:.3f}-{r['spread'][n]['max']:.3f})"
        for n in names) + " |")
    lines += ["", "Recalls are boss / rib / other. Features per set: "
              + ", ".join(f"{n} {r['runs'][0]['scores'][n]['n']}" for n in names) + "."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="folder for seed-spread.json|md")
    ap.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS), help="training-set seeds (default: %(default)s)")
    args = ap.parse_args(argv)
    workers = int(os.environ["FFC_WORKERS"]) if os.environ.get("FFC_WORKERS") else None
    r = run(tuple(args.seeds), workers)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "seed-spread.json").write_text(json.dumps(r, indent=1, sort_keys=True) + "\n")
    (args.out / "seed-spread.md").write_text(render_md(r))
    print(f"wrote {args.out / 'seed-spread.json'}|md", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
