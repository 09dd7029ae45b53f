"""End to end on the real development set: automatic extraction, then the bundled model, as a user runs it.

Usage::

    python benchmarks/end_to_end.py [--dev benchmarks/realparts] [--steps ../shared/realparts]
        [--out docs/benchmarks/end_to_end]

For every hand-labelled part of ``--dev`` this runs what ``ffc classify PART --features auto`` runs
(:func:`ffc_cad.api.classify` with ``features="auto"`` and the bundled model) and scores each labelled
feature against the proposals, as :mod:`benchmarks.extraction` matches them: a labelled feature is
*found* when a proposal has face Jaccard >= 0.5 with it (the best one is its match), and *right* when
that proposal is labelled with the feature's class. The same model on the hand-picked faces is the
*Generalisation* table's real-set row (``make figures``); the difference is what extraction costs the
classification. Nothing here chooses a setting.

``--out PREFIX`` writes ``PREFIX.json`` (per feature) and ``PREFIX.md`` (the tables).
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from extraction import IOU_MIN, add_dev_arguments, dev_parts, iou, write_report  # noqa: E402 - the extraction benchmark's matching

from ffc_cad import api  # noqa: E402
from ffc_cad.featuremap import load_feature_map  # noqa: E402

__all__ = ["score_part", "main"]


def score_part(step: Path, fmap: Path) -> dict[str, Any]:
    """Each labelled feature of ``fmap`` matched to the proposals of ``classify(step, "auto")``."""
    truth = load_feature_map(fmap).features
    t0 = time.perf_counter()
    report = api.classify(step, "auto")
    seconds = time.perf_counter() - t0
    props = [(tuple(int(n[4:]) for n in r.faces), r.label) for r in report.features]
    rows = []
    for t in truth:
        best = max(props, key=lambda p: iou(t.faces, p[0]), default=((), None))
        j = iou(t.faces, best[0]) if best[0] else 0.0
        found = j >= IOU_MIN
        rows.append({"id": t.id, "label": t.label, "jaccard": round(j, 3), "found": found,
                     "predicted": best[1] if found else None, "right": found and best[1] == t.label})
    return {"part": step.name, "proposals": len(props), "seconds": round(seconds, 1), "features": rows}


def _markdown(res: dict[str, Any]) -> str:
    feats = [f for p in res["parts"] for f in p["features"]]
    n = len(feats)
    found = sum(f["found"] for f in feats)
    right = sum(f["right"] for f in feats)
    by = Counter(f["label"] for f in feats)
    ok = Counter(f["label"] for f in feats if f["right"])
    lines = ["# End to end on the real development set: `--features auto`, then the bundled model", "",
             f"Written by `{res['command']}` (machine: {res['machine']}). A labelled feature is found when a",
             f"proposal has face Jaccard >= {IOU_MIN} with it, and right when that proposal gets its class.", "",
             f"**{right}/{n} labelled features found and right ({right / max(n, 1):.3f})**; found {found}/{n}; "
             f"right among those found {right}/{found} ({right / max(found, 1):.3f}). "
             "Right by class: " + ", ".join(f"{k} {ok[k]}/{by[k]}" for k in sorted(by)) + ".", "",
             "| part | labelled | found | right | proposals | s |", "|---|---|---|---|---|---|"]
    for p in res["parts"]:
        fs = p["features"]
        lines.append(f"| {p['part']} | {len(fs)} | {sum(f['found'] for f in fs)} | {sum(f['right'] for f in fs)} | "
                     f"{p['proposals']} | {p['seconds']} |")
    wrong = [(p["part"], f) for p in res["parts"] for f in p["features"] if f["found"] and not f["right"]]
    if wrong:
        lines += ["", "Found but called otherwise:", ""]
        lines += [f"- {part}: {f['id']} ({f['label']}) -> {f['predicted']}, Jaccard {f['jaccard']}" for part, f in wrong]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; prints the tables, optionally writes ``--out``.json/.md. Returns the exit code."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_dev_arguments(ap)
    ap.add_argument("--out", help="write OUT.json and OUT.md")
    args = ap.parse_args(argv)
    steps, missing = dev_parts(Path(args.dev), Path(args.steps))
    if missing:
        print(f"error: {args.steps}: part files not found for {', '.join(missing)}", file=sys.stderr)
        return 2
    res: dict[str, Any] = {"command": "python benchmarks/end_to_end.py " + " ".join(argv if argv is not None else sys.argv[1:]),
                           "machine": f"{platform.machine()}, {platform.python_version()}",
                           "parts": [score_part(step, fm) for step, fm in steps]}
    md = _markdown(res)
    print(md)
    if args.out:
        write_report(Path(args.out), res, md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
