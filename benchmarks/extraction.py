"""Benchmark of automatic feature extraction (:mod:`ffc_cad.cad.extract`): real development set and generated parts.

Usage::

    python benchmarks/extraction.py [--dev benchmarks/realparts] [--steps ../shared/realparts]
        [--parts 8] [--seeds 11 22 33 44 55] [--data DIR] [--independent DIR ...] [--out docs/benchmarks/extraction]

* **Real development set** (``--dev``): every ``*.features.json`` there is a hand-labelled map of a real
  part (its ``part`` path relative to the JSON; when that file is missing, the part of the same name in
  ``--steps`` is used). A labelled feature is *found* when some proposed group has face Jaccard (IoU)
  >= 0.5 with it. Recall is reported per part and over the set. Precision is not measured there (the
  labels need not cover every protrusion of a real part): the proposals left unmatched are counted.
* **Generated parts**: for each seed a dataset of ``--parts`` parts made by :func:`ffc_cad.synth.generate_dataset`
  (into ``DIR/seed-<seed>``, reused when there); the ground truth is complete, so precision = proposals
  matching a true feature / all proposals, recall = true features found / all true features.
* **Independent generators** (``--independent``, default ``benchmarks/holdout/parts``,
  ``benchmarks/holdout2/parts`` and ``benchmarks/holdout3/parts``): parts of the generators written apart
  from ``ffc synth`` for the classifier's hold-out tests, with complete maps: precision and recall as for
  generated parts.
* **Survey**: every STEP file in ``--steps``: faces, proposals, seconds; a part with no proposal is flagged.

``--out PREFIX`` writes ``PREFIX.json`` (all numbers) and ``PREFIX.md`` (the tables). Nothing in this
benchmark chooses a setting: it measures the shipped defaults of :class:`ffc_cad.cad.extract.ExtractParams`.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from ffc_cad.cad.extract import extract_with_detail
from ffc_cad.cad.reader import load_part
from ffc_cad.errors import InputError
from ffc_cad.featuremap import Feature, load_feature_map

__all__ = ["iou", "match_features", "score_part", "score_dev_set", "score_generated", "score_independent", "survey",
           "write_report", "main"]

IOU_MIN = 0.5
REPO = Path(__file__).resolve().parents[1]
STEP_SUFFIXES = (".step", ".stp", ".brep")


def iou(a: tuple[int, ...], b: tuple[int, ...]) -> float:
    """Face-set intersection over union (Jaccard index)."""
    sa, sb = set(a), set(b)
    return len(sa & sb) / max(len(sa | sb), 1)


def match_features(truth: list[Feature], found: list[Feature], iou_min: float = IOU_MIN
                   ) -> tuple[list[bool], list[bool]]:
    """Which true features are found and which extracted groups match a true feature.

    Args:
        truth: ground-truth features.
        found: extracted features.
        iou_min: the IoU needed for a match.

    Returns:
        (found flag per true feature, matched flag per extracted group).
    """
    m = np.array([[iou(t.faces, f.faces) for f in found] for t in truth]).reshape(len(truth), len(found))
    hit = m >= iou_min
    return hit.any(axis=1).tolist(), hit.any(axis=0).tolist()


def score_part(step: Path, truth: list[Feature], **kw: Any) -> dict[str, Any]:
    """Extract the features of one part and match them with its labelled features.

    Args:
        step: the part file.
        truth: its labelled features.
        **kw: passed to :func:`extract_with_detail` (fields of ``ExtractParams``).

    Returns:
        counts, per-label hits, best IoU per labelled feature, misses and seconds.
    """
    part = load_part(step)
    t0 = time.perf_counter()
    det = extract_with_detail(part, **kw)
    dt = time.perf_counter() - t0
    t_hit, f_hit = match_features(truth, det.features)
    best = [max((iou(t.faces, f.faces) for f in det.features), default=0.0) for t in truth]
    return {"part": step.name, "n_faces": part.n_faces, "n_true": len(truth), "n_found": len(det.features),
            "true_hit": int(sum(t_hit)), "found_hit": int(sum(f_hit)),
            "labels": dict(Counter(t.label or "?" for t in truth)),
            "label_hits": dict(Counter(t.label or "?" for t, h in zip(truth, t_hit) if h)),
            "exact": int(sum(b == 1.0 for b in best)), "best_iou": [round(b, 3) for b in best],
            "misses": [{"id": t.id, "label": t.label, "faces": list(t.faces), "best_iou": round(b, 3)}
                       for t, h, b in zip(truth, t_hit, best) if not h],
            "seconds": round(dt, 3)}


def repo_relative(p: Path) -> str:
    """``p`` relative to the repository when it is inside it (symlinks not followed), else as given."""
    a = Path(os.path.abspath(p))
    return str(a.relative_to(REPO)) if a.is_relative_to(REPO) else str(p)


def add_dev_arguments(ap: argparse.ArgumentParser) -> None:
    """``--dev`` (the hand-labelled maps) and ``--steps`` (where their STEP files are), as every real-set
    benchmark takes them."""
    ap.add_argument("--dev", default=str(REPO / "benchmarks" / "realparts"),
                    help="folder of hand-labelled maps of real parts (default benchmarks/realparts)")
    ap.add_argument("--steps", default=str(REPO.parent / "shared" / "realparts"),
                    help="folder of the real STEP files (default ../shared/realparts)")


def dev_parts(dev: Path, steps: Path) -> tuple[list[tuple[Path, Path]], list[str]]:
    """(STEP, map) of every map in ``dev``, and the names of the maps whose STEP file is not found."""
    pairs = [(_resolve_part(fm, steps), fm) for fm in sorted(Path(dev).glob("*.features.json"))]
    return pairs, [fm.name for step, fm in pairs if not step.is_file()]


def _resolve_part(fmap_path: Path, steps: Path) -> Path:
    fmap = load_feature_map(fmap_path)
    p = fmap.part_path()
    if not p.is_file():
        p = steps / Path(fmap.part).name
    return p


def _totals(rows: list[dict[str, Any]]) -> dict[str, Any]:
    n_true = sum(r["n_true"] for r in rows)
    n_found = sum(r["n_found"] for r in rows)
    t_hit = sum(r["true_hit"] for r in rows)
    f_hit = sum(r["found_hit"] for r in rows)
    labels: Counter[str] = Counter()
    hits: Counter[str] = Counter()
    for r in rows:
        labels.update(r["labels"])
        hits.update(r["label_hits"])
    return {"parts": len(rows), "n_true": n_true, "n_found": n_found, "true_hit": t_hit, "found_hit": f_hit,
            "recall": round(t_hit / max(n_true, 1), 4), "precision": round(f_hit / max(n_found, 1), 4),
            "exact": sum(r["exact"] for r in rows),
            "recall_by_label": {k: [hits[k], labels[k]] for k in sorted(labels)},
            "seconds_mean": round(float(np.mean([r["seconds"] for r in rows])), 3) if rows else 0.0,
            "seconds_max": round(float(np.max([r["seconds"] for r in rows])), 3) if rows else 0.0}


def score_dev_set(dev: Path, steps: Path) -> dict[str, Any] | None:
    """Recall per part and over the labelled real parts in ``dev`` (None when there are none)."""
    maps = sorted(dev.glob("*.features.json")) if dev.is_dir() else []
    if not maps:
        return None
    rows, missing = [], []
    for fm in maps:
        step = _resolve_part(fm, steps)
        n = len(load_feature_map(fm).features)
        if not step.is_file():
            missing.append({"map": fm.name, "features": n, "problem": "part file not found"})
            continue
        try:
            rows.append(score_part(step, load_feature_map(fm).features))
        except InputError as exc:  # e.g. a surface model the reader does not load yet
            missing.append({"map": fm.name, "features": n, "problem": str(exc).split(": ")[-1]})
    shown = dev.resolve().relative_to(REPO) if dev.resolve().is_relative_to(REPO) else dev  # no machine paths
    return {"folder": str(shown), "rows": rows, "missing_parts": missing, "total": _totals(rows)}


def _dataset(root: Path, seed: int, parts: int) -> Path:
    out = root / f"seed-{seed}-parts-{parts}"  # a run with fewer parts must not leave a short cache behind
    if not (out / "manifest.json").is_file():
        from ffc_cad.synth import generate_dataset

        generate_dataset(out, parts, seed=seed)
    return out


def _synth_hash() -> str:
    """Short SHA-256 of the generator's source (``ffc_cad/synth/*.py``)."""
    from ffc_cad.evaluation.cache import source_hash

    return source_hash(*sorted((REPO / "ffc_cad" / "synth").glob("*.py")))[:12]


def score_generated(data: Path, seeds: list[int], parts: int) -> dict[str, Any]:
    """Precision and recall on ``ffc synth`` parts (complete ground truth)."""
    rows = []
    for seed in seeds:
        d = _dataset(data, seed, parts)
        for fm in sorted(d.glob("part_*.features.json"))[:parts]:
            r = score_part(fm.with_name(fm.name.replace(".features.json", ".step")), load_feature_map(fm).features)
            r["part"] = f"seed-{seed}/{r['part']}"
            rows.append(r)
    return {"seeds": seeds, "parts_per_seed": parts, "rows": rows, "total": _totals(rows)}


def score_independent(folders: list[Path]) -> list[dict[str, Any]]:
    """Precision and recall on the parts of generators written apart from ``ffc synth`` (complete ground
    truth: every protrusion they build is labelled), one entry per folder that holds maps."""
    out = []
    for folder in folders:
        maps = sorted(folder.glob("*.features.json")) if folder.is_dir() else []
        if not maps:
            continue
        rows = [score_part(m.part_path(), m.features) for m in map(load_feature_map, maps)]
        shown = folder.resolve().relative_to(REPO) if folder.resolve().is_relative_to(REPO) else folder
        out.append({"folder": str(shown), "rows": rows, "total": _totals(rows)})
    return out


def survey(steps: Path) -> list[dict[str, Any]]:
    """Every part file in ``steps``: faces, proposals, seconds (or why it could not be read)."""
    out = []
    for p in sorted(q for q in steps.glob("*") if q.suffix.lower() in STEP_SUFFIXES):
        try:
            part = load_part(p)
        except InputError as exc:
            out.append({"part": p.name, "error": str(exc).split(": ", 1)[-1]})
            continue
        t0 = time.perf_counter()
        det = extract_with_detail(part)
        out.append({"part": p.name, "n_faces": part.n_faces, "n_solids": part.n_solids,
                    "n_found": len(det.features), "faces_per_feature_max": max((len(f.faces) for f in det.features),
                                                                              default=0),
                    "seconds": round(time.perf_counter() - t0, 3)})
    return out


def _markdown(res: dict[str, Any]) -> str:
    lines = ["# Automatic feature extraction: benchmark", "",
             f"Written by `{res['command']}` (machine: {res['machine']}). A labelled feature is found when a",
             f"proposed group has face Jaccard >= {IOU_MIN} with it.", ""]
    dev = res.get("dev")
    if dev:
        t = dev["total"]
        lines += [f"## Real development set ({dev['folder']})", "",
                  f"**Recall {t['recall']:.3f}** ({t['true_hit']}/{t['n_true']} labelled features of {t['parts']} "
                  f"parts read; {sum(m['features'] for m in dev['missing_parts'])} more on parts not read); "
                  f"exact face sets {t['exact']}/{t['n_true']}; {t['n_found']} proposals, {t['found_hit']} of them "
                  f"match a label (labels need not cover every protrusion, so this is no precision).", "",
                  "| part | faces | labelled | found | recall | proposals | s |", "|---|---|---|---|---|---|---|"]
        for r in dev["rows"]:
            lines.append(f"| {r['part']} | {r['n_faces']} | {r['n_true']} | {r['true_hit']} | "
                         f"{r['true_hit'] / max(r['n_true'], 1):.2f} | {r['n_found']} | {r['seconds']:.2f} |")
        for m in dev["missing_parts"]:
            lines.append(f"| {m['map']} | - | {m['features']} | not scored: {m['problem']} | | | |")
        lines += ["", "Recall by label: " + ", ".join(f"{k} {h}/{n}" for k, (h, n) in t["recall_by_label"].items()), ""]
        misses = [(r["part"], m) for r in dev["rows"] for m in r["misses"]]
        if misses:
            lines += ["Missed:", ""] + [f"- {p}: {m['id']} ({m['label']}), best Jaccard {m['best_iou']}" for p, m in misses]
            lines.append("")
    gen = res["generated"]["total"]
    lines += ["## Generated parts (`ffc synth`)", "",
              f"Seeds {res['generated']['seeds']}, {res['generated']['parts_per_seed']} parts each: **precision "
              f"{gen['precision']:.3f}** ({gen['found_hit']}/{gen['n_found']}), recall {gen['recall']:.3f} "
              f"({gen['true_hit']}/{gen['n_true']}), exact face sets {gen['exact']}/{gen['n_true']}; "
              f"seconds per part mean {gen['seconds_mean']}, max {gen['seconds_max']}.", ""]
    if res.get("independent"):
        lines += ["## Parts of the independent generators", "",
                  "Written apart from `ffc synth` for the classifier's hold-out tests (every protrusion they build is "
                  "labelled, so precision is measured). One rule was written after looking at them: a thin-wall rib "
                  "owns its top (holdout2's zigzag ribs came out cut into their straight stretches: precision 0.925 "
                  "before it); holdout3 was added after the rules were written.", "",
                  "| folder | parts | precision | recall | exact face sets |", "|---|---|---|---|---|"]
        for ind in res["independent"]:
            t = ind["total"]
            lines.append(f"| {ind['folder']} | {t['parts']} | **{t['precision']:.3f}** ({t['found_hit']}/{t['n_found']}) | "
                         f"{t['recall']:.3f} ({t['true_hit']}/{t['n_true']}) | {t['exact']}/{t['n_true']} |")
        lines.append("")
    if res.get("survey"):
        lines += ["## All parts in the shared folder", "", "| part | faces | proposals | largest (faces) | s |",
                  "|---|---|---|---|---|"]
        for r in res["survey"]:
            if "error" in r:
                lines.append(f"| {r['part']} | - | not read: {r['error']} | | |")
            else:
                lines.append(f"| {r['part']} | {r['n_faces']} | {r['n_found']} | {r['faces_per_feature_max']} | "
                             f"{r['seconds']:.2f} |")
        lines.append("")
    return "\n".join(lines)


def write_report(out: Path, res: dict[str, Any], md: str) -> None:
    """Writes ``out``.json (``res``) and ``out``.md (``md``), making the folder."""
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(res, indent=1) + "\n")
    out.with_suffix(".md").write_text(md + "\n")


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; prints the tables, optionally writes ``--out``.json/.md. Returns the exit code."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_dev_arguments(ap)
    ap.add_argument("--parts", type=int, default=8, help="generated parts per seed")
    ap.add_argument("--seeds", type=int, nargs="+", default=[11, 22, 33, 44, 55])
    ap.add_argument("--data", default="/tmp/ffc-extraction-bench", help="where generated parts are cached")
    ap.add_argument("--independent", nargs="*", default=[str(REPO / "benchmarks" / "holdout" / "parts"),
                                                          str(REPO / "benchmarks" / "holdout2" / "parts"),
                                                          str(REPO / "benchmarks" / "holdout3" / "parts")],
                    help="folders of parts with complete maps from generators other than ffc synth")
    ap.add_argument("--out", help="write OUT.json and OUT.md")
    ap.add_argument("--no-survey", action="store_true", help="skip the survey of all real parts")
    ap.add_argument("--no-dev", action="store_true", help="skip the real development set")
    args = ap.parse_args(argv)
    res: dict[str, Any] = {"command": "python benchmarks/extraction.py " + " ".join(argv if argv is not None else sys.argv[1:]),
                           "machine": f"{platform.machine()}, {platform.python_version()}"}
    res["dev"] = None if args.no_dev else score_dev_set(Path(args.dev), Path(args.steps))
    if res["dev"] is None and not args.no_dev:
        print(f"real development set: no *.features.json in {args.dev}, skipped")
    # the cached parts are those of the generator as it is now: a cache made by an older ffc_cad.synth
    # (other kinds, other draws) must not be scored as if it were today's
    res["generated"] = score_generated(Path(args.data) / f"synth-{_synth_hash()}", args.seeds, args.parts)
    res["independent"] = score_independent([Path(f) for f in args.independent])
    steps = Path(args.steps)
    res["survey"] = survey(steps) if steps.is_dir() and not args.no_survey else []
    md = _markdown(res)
    print(md)
    if args.out:
        write_report(Path(args.out), res, md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
