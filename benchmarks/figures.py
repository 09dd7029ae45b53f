"""``make figures``: measure every number the README shows and write the committed artefacts.

Writes, with the bundled model's recipe (the shipped one) and the paper's recipe ([BoF | TH], K_N 3):

* ``docs/evaluation/paper-like-s{0,1}/`` and ``...-paper/``: ``ffc evaluate`` reports (10-fold CV) on the
  generated ``paper-like`` sets of seeds 0 and 1 (generated into ``build/figures/`` unless present);
* ``docs/evaluation/holdout-*/``: the bundled model (and its paper-recipe twin: same codebook, the
  stored blocks re-weighted, identical to training with that recipe) scored on data it never saw:
  the paper-like set of seed 1, ``benchmarks/holdout/parts`` (an independent generator),
  ``benchmarks/holdout2/parts`` (a second generator), ``benchmarks/holdout3/parts`` (a third, by other
  hands), ``benchmarks/realparts`` (the hand-labelled real-part
  development set, when ``../shared/realparts`` exists) and ``samples/``;
* ``docs/benchmarks/pipeline.json|md``: ``benchmarks/pipeline.py``'s identification timings;
* ``docs/evaluation/figures.json|md``: the numbers of the README tables, and the tables;
* README.md: each table between its ``<!-- figures:NAME -->`` markers.

    FFC_WORKERS=2 .venv/bin/python benchmarks/figures.py [--folds 10] [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "build" / "figures"
SEEDS = (0, 1)


def _paper_like(seed: int) -> Path:
    """The generated paper-like set of ``seed`` (drawn once per generator; same seed, same files)."""
    from ffc_cad.synth.dataset import cached_dataset

    return cached_dataset(BUILD / f"paper-like-s{seed}", seed, "paper-like")


def _rel(p: Path) -> str:
    try:
        return str(p.resolve().relative_to(ROOT))
    except ValueError:
        return str(p)


def _cv(eval_dir: Path, folds: int, shipped, paper) -> dict:
    from ffc_cad.evaluation import run_evaluation

    rows = {"bof": {"label": "[BoF], k-NN K_N 3 (paper's method)", "paper": "bof", "by_seed": {}},
            "th": {"label": "[TH], k-NN K_N 3 (paper's method)", "paper": "th", "by_seed": {}},
            "combined": {"label": "[BoF \\| TH], k-NN K_N 3 (paper's method)", "paper": "combined", "by_seed": {}},
            "shipped": {"label": "", "paper": None, "by_seed": {}}}
    reports = {}
    for seed in SEEDS:
        data = _paper_like(seed)
        t0 = time.perf_counter()
        rep_p = run_evaluation(data, folds=folds, seed=0, report_dir=eval_dir / f"paper-like-s{seed}-paper",
                               params=paper, progress=sys.stderr.isatty(), n_words_grid=(), classifiers=("knn",))
        rep_s = run_evaluation(data, folds=folds, seed=0, report_dir=eval_dir / f"paper-like-s{seed}",
                               params=shipped, progress=sys.stderr.isatty())
        print(f"cross-validated {data.name} in {time.perf_counter() - t0:.0f} s", flush=True)
        for kind in ("bof", "th", "combined"):
            rows[kind]["by_seed"][str(seed)] = _cv_row(rep_p["table2"][kind])
        ship = rep_s["shipped"]
        rows["shipped"]["by_seed"][str(seed)] = _cv_row(ship)
        c = ship["config"]
        vector = c["vector"].replace("|", "\\|")  # a literal bar inside a Markdown table cell
        learner = c.get("learner", "knn")
        how = f"k-NN K_N {c['k_neighbors']}" if learner == "knn" else f"{learner} (nested CV)"
        rows["shipped"]["label"] = f"**shipped: {vector}, {how}**"
        reports[str(seed)] = {"paper": _rel(eval_dir / f"paper-like-s{seed}-paper" / "report.json"),
                              "shipped": _rel(eval_dir / f"paper-like-s{seed}" / "report.json"),
                              "n_features": rep_s["dataset"]["n_features"]}
    return {"seeds": list(SEEDS), "folds": folds, "rows": list(rows.values()), "reports": reports}


def _cv_row(r: dict) -> dict:
    return {k: r[k] for k in ("accuracy", "accuracy_mean", "accuracy_std", "recall", "confusion", "config")}


def _described(folder: Path, params, workers: int | None):
    """The training loader's description of ``folder``, through the evaluation's cache and memo."""
    from ffc_cad.evaluation.loading import load_eval_data
    from ffc_cad.pipeline import DatasetDescriptors

    d = load_eval_data(folder, params, cache_dir=os.environ.get("FFC_EVAL_CACHE"), workers=workers)
    return DatasetDescriptors(list(d.descriptors), list(d.labels), list(d.ids), [len(m.vertices) for m in d.meshes],
                              list(d.timings), [(s["id"], s["reason"]) for s in d.extra.get("skipped", [])])


def _generalisation(eval_dir: Path, model, shipped, paper, workers: int | None) -> dict:
    from ffc_cad.evaluation.holdout import feature_kinds, score_described
    from ffc_cad.learning.recipe import with_recipe

    sets = [("paper-like-s1", "generated paper-like set, seed 1", BUILD / "paper-like-s1"),
            ("independent-generator", "independent generator, `benchmarks/holdout/parts` (written without reading ours)",
             ROOT / "benchmarks" / "holdout" / "parts"),
            ("holdout2", "second generator, `benchmarks/holdout2/parts` (other families and ranges)",
             ROOT / "benchmarks" / "holdout2" / "parts"),
            ("holdout3", "third generator, `benchmarks/holdout3/parts` (other hands: written without reading ours)",
             ROOT / "benchmarks" / "holdout3" / "parts"),
            ("realparts", "real-part development set, `benchmarks/realparts` (hand-labelled, 19 parts)",
             ROOT / "benchmarks" / "realparts"),
            ("samples", "`samples/`", ROOT / "samples")]
    out = []
    recipes = {"shipped": with_recipe(model, shipped), "paper": with_recipe(model, paper)}
    for slug, label, folder in sets:
        if slug == "realparts" and not (ROOT.parent / "shared" / "realparts").is_dir():
            print("skipped the real parts: ../shared/realparts is absent", flush=True)
            continue
        if not any(folder.glob("*.features.json")):
            print(f"skipped {_rel(folder)}: no feature maps there", flush=True)
            continue
        t0 = time.perf_counter()
        data = _described(folder, shipped, workers)
        entry = {"slug": slug, "label": label, "folder": _rel(folder), "n_features": len(data.labels)}
        for name, clf in recipes.items():
            rdir = eval_dir / (f"holdout-{slug}" + ("" if name == "shipped" else "-paper"))
            rdir.mkdir(parents=True, exist_ok=True)
            r = score_described(clf, data, model_name="bundled" if name == "shipped" else "bundled, paper's recipe",
                                dataset=_rel(folder), report_dir=rdir, kinds=feature_kinds(folder))
            entry[name] = {"accuracy": r["accuracy"], "recall": r["recall"], "confusion": r["confusion"],
                           "config": r["config"], "report": _rel(rdir / "holdout.json")}
        print(f"scored {_rel(folder)} ({entry['n_features']} features) in {time.perf_counter() - t0:.0f} s", flush=True)
        out.append(entry)
    return {"paper_k": paper.k_neighbors, "sets": out}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--folds", type=int, default=10, help="cross-validation folds (default %(default)s)")
    ap.add_argument("--repeat", type=int, default=5, help="benchmark runs (default %(default)s)")
    ap.add_argument("--workers", type=int, default=None, help="description workers (default FFC_WORKERS or CPUs)")
    args = ap.parse_args()

    from ffc_cad import api
    from ffc_cad.evaluation.figures import render_tables, splice_readme
    from ffc_cad.evaluation.recipes import paper_params

    t_all = time.perf_counter()
    eval_dir, bench_dir = ROOT / "docs" / "evaluation", ROOT / "docs" / "benchmarks"
    eval_dir.mkdir(parents=True, exist_ok=True)
    model = api.load_model()
    shipped = model.params_
    paper = paper_params(shipped)
    meta = model.metadata_
    figures = {
        "schema": "ffc-figures/1",
        "command": "make figures",
        "model": {"file": "ffc_cad/data/default_model.npz", "n_train": int(len(model.vectors_)),
                  "class_counts": meta.get("class_counts"), "dataset": meta.get("dataset"),
                  "params": shipped.to_dict()},
        "paper_recipe": paper.to_dict(),
    }
    figures["cv"] = _cv(eval_dir, args.folds, shipped, paper)
    figures["generalisation"] = _generalisation(eval_dir, model, shipped, paper, args.workers)

    t0 = time.perf_counter()
    bench_json = bench_dir / "pipeline.json"
    subprocess.run([sys.executable, str(ROOT / "benchmarks" / "pipeline.py"), "--skip-learning",
                    "--repeat", str(args.repeat), "--json", str(bench_json)], check=True, cwd=ROOT)
    bench = json.loads(bench_json.read_text())
    print(f"benchmark in {time.perf_counter() - t0:.0f} s", flush=True)
    figures["elapsed_s"] = round(time.perf_counter() - t_all, 1)

    tables = render_tables(figures, bench)
    (eval_dir / "figures.json").write_text(json.dumps(figures, indent=1, allow_nan=False) + "\n")
    (eval_dir / "figures.md").write_text(
        "# README figures (written by `make figures`)\n\n"
        + "\n\n".join(f"## {name}\n\n{tables[name]}" for name in ("evaluation", "generalisation")) + "\n")
    (bench_dir / "pipeline.md").write_text(
        f"# Identification benchmark (written by `make figures`: `benchmarks/pipeline.py`)\n\n"
        f"{bench['feature']}: {bench['n_vertices']} vertices, {bench['n_keypoints']} key points, median of "
        f"{bench['repeat']} runs, {bench['cores']} cores, Python {bench['python']}.\n\n{tables['benchmark']}\n")
    readme = ROOT / "README.md"
    readme.write_text(splice_readme(readme.read_text(), tables))
    print(f"figures written in {figures['elapsed_s']:.0f} s: docs/evaluation, docs/benchmarks, README.md", flush=True)
    return 0


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    # descriptors are cached per part file, parameters and descriptor code: a rerun after a change
    # elsewhere (classifier, model) skips the tessellation; a change of the descriptor code recomputes
    os.environ.setdefault("FFC_EVAL_CACHE", str(BUILD / "eval-cache"))
    sys.exit(main())
