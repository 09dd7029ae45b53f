"""Benchmark of automatic feature extraction (:mod:`ffc_cad.cad.extract`) against synthetic ground truth.

Usage::

    python benchmarks/extraction.py [--parts 8] [--seeds 11 22] [--data DIR] [--realparts DIR]

For each seed a dataset of ``--parts`` parts is generated with :func:`ffc_cad.synth.generate_dataset`
into ``DIR/seed-<seed>`` (reused when already there). A ground-truth feature is *found* when some
extracted group has face-IoU >= 0.5 with it; precision = extracted groups matching a true feature /
all extracted; recall = true features found / all true features. Per label recall is printed too.
Real parts (no ground truth) get counts, sizes and timings; they are skipped when the folder is absent.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

from ffc_cad.cad.extract import extract_with_detail, group_extent
from ffc_cad.cad.reader import load_part
from ffc_cad.featuremap import Feature, load_feature_map

__all__ = ["iou", "match_features", "score_part", "main"]

IOU_MIN = 0.5


def iou(a: tuple[int, ...], b: tuple[int, ...]) -> float:
    """Face-set intersection over union."""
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


def score_part(step: Path, fmap_path: Path, **kw: float) -> dict[str, object]:
    """Extract features of one synthetic part and match them with its ground truth.

    Args:
        step: the part file.
        fmap_path: its ``ffc-features/1`` ground truth.
        **kw: passed to :func:`extract_with_detail`.

    Returns:
        counts, per-label hits and seconds.
    """
    truth = load_feature_map(fmap_path).features
    part = load_part(step)
    t0 = time.perf_counter()
    det = extract_with_detail(part, **kw)
    dt = time.perf_counter() - t0
    t_hit, f_hit = match_features(truth, det.features)
    best = [max((iou(t.faces, f.faces) for f in det.features), default=0.0) for t in truth]
    misses = [(t.label, t.faces) for t, h in zip(truth, t_hit) if not h]
    extra = [f.faces for f, h in zip(det.features, f_hit) if not h]
    return {"part": step.name, "n_true": len(truth), "n_found": len(det.features), "true_hit": sum(t_hit),
            "found_hit": sum(f_hit), "labels": Counter(t.label for t in truth),
            "label_hits": Counter(t.label for t, h in zip(truth, t_hit) if h), "seconds": dt,
            "exact": sum(b == 1.0 for b in best), "best_iou": best,
            "misses": misses, "extra": extra, "n_faces": part.n_faces}


def _dataset(root: Path, seed: int, parts: int) -> Path:
    out = root / f"seed-{seed}"
    if not (out / "manifest.json").is_file():
        from ffc_cad.synth import generate_dataset

        generate_dataset(out, parts, seed=seed)
    return out


def _synthetic(args: argparse.Namespace) -> None:
    rows = []
    for seed in args.seeds:
        d = _dataset(Path(args.data), seed, args.parts)
        for fm in sorted(d.glob("part_*.features.json"))[: args.parts]:
            rows.append(score_part(fm.with_name(fm.name.replace(".features.json", ".step")), fm))
    n_true = sum(r["n_true"] for r in rows)
    n_found = sum(r["n_found"] for r in rows)
    t_hit = sum(r["true_hit"] for r in rows)
    f_hit = sum(r["found_hit"] for r in rows)
    labels: Counter[str] = Counter()
    hits: Counter[str] = Counter()
    for r in rows:
        labels.update(r["labels"])
        hits.update(r["label_hits"])
    print(f"synthetic: {len(rows)} parts (seeds {args.seeds}), {n_true} true features, {n_found} extracted")
    print(f"  precision {f_hit / max(n_found, 1):.3f} ({f_hit}/{n_found})   recall {t_hit / max(n_true, 1):.3f}"
          f" ({t_hit}/{n_true})   IoU >= {IOU_MIN}")
    best = [b for r in rows for b in r["best_iou"]]
    exact = sum(r["exact"] for r in rows)
    print(f"  exact face-set match {exact / max(n_true, 1):.3f} ({exact}/{n_true}), mean best IoU {np.mean(best):.3f}")
    for lab in sorted(labels):
        print(f"  recall {lab:6s} {hits[lab] / labels[lab]:.3f} ({hits[lab]}/{labels[lab]})")
    secs = [r["seconds"] for r in rows]
    print(f"  seconds per part: mean {np.mean(secs):.3f}, max {np.max(secs):.3f}")
    if args.verbose:
        for r in rows:
            if r["misses"] or r["extra"]:
                print(f"  {r['part']}: missed {r['misses']} extra {r['extra']}")


def _real(folder: Path) -> None:
    files = sorted(p for p in folder.glob("*") if p.suffix.lower() in (".step", ".stp", ".brep"))
    if not files:
        print(f"real parts: {folder} absent or empty, skipped")
        return
    print(f"real parts ({folder}):")
    for p in files:
        try:
            part = load_part(p)
        except Exception as exc:  # noqa: BLE001 - report and go on: the benchmark surveys files
            print(f"  {p.name}: unreadable ({exc})")
            continue
        t0 = time.perf_counter()
        det = extract_with_detail(part)
        dt = time.perf_counter() - t0
        sizes = sorted(group_extent(det.graph, [n - 1 for n in f.faces]) for f in det.features)
        nf = [len(f.faces) for f in det.features]
        print(f"  {p.name}: {part.n_faces} faces, {part.n_solids} solids, base {int(det.base.sum())} faces, "
              f"{len(det.features)} features (faces/feature median {np.median(nf) if nf else 0:.0f}, max "
              f"{max(nf, default=0)}; extent mm min {min(sizes, default=0):.1f} median "
              f"{np.median(sizes) if sizes else 0:.1f} max {max(sizes, default=0):.1f}), "
              f"rejected {dict(Counter(r[2] for r in det.rejected))}, {dt:.2f} s")


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; prints the numbers. Returns the exit code."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", type=int, default=8, help="parts per seed")
    ap.add_argument("--seeds", type=int, nargs="+", default=[11, 22])
    ap.add_argument("--data", default="/tmp/ffc-extraction-bench")
    ap.add_argument("--realparts", default="/work/shared/realparts")
    ap.add_argument("--no-real", action="store_true")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args(argv)
    _synthetic(args)
    if not args.no_real:
        _real(Path(args.realparts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
