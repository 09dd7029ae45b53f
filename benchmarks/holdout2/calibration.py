#!/usr/bin/env python
"""Calibration and abstain rate of scored hold-out features (the ``--json`` of benchmarks/holdout/score.py).

    python benchmarks/holdout2/calibration.py SCORE.json [--png OUT.png] [--below 0.5] [--title T]

Prints the reliability table (confidence bins: count, mean confidence, accuracy), the expected
calibration error (ECE) and, for the abstain threshold, the share of features marked uncertain and the
accuracy of those kept and of those abstained on.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from ffc_cad.evaluation.calibration import (  # noqa: E402
    abstain_summary,
    expected_calibration_error,
    plot_reliability,
    reliability,
)
from ffc_cad.params import Params  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="calibration of scored features")
    ap.add_argument("score_json", type=Path)
    ap.add_argument("--png", type=Path, default=None)
    ap.add_argument("--below", type=float, default=Params().abstain_below, help="abstain threshold")
    ap.add_argument("--title", default="")
    ap.add_argument("--bins", type=int, default=5)
    a = ap.parse_args(argv)
    rows = [r for r in json.loads(a.score_json.read_text())["rows"] if r.get("conf") is not None]
    conf = [float(r["conf"]) for r in rows]
    ok = [r["truth"] == r["pred"] for r in rows]
    bins = reliability(conf, ok, a.bins)
    print(f"features {len(rows)}, accuracy {sum(ok) / max(len(ok), 1):.3f}")
    print("confidence bin   count  mean conf  accuracy")
    for b in bins:
        print(f"[{b.lo:.1f}, {b.hi:.1f}{']' if b.hi >= 1 else ')'}    {b.count:5d}     {b.mean_confidence:.3f}     {b.accuracy:.3f}")
    print(f"ECE ({a.bins} bins): {expected_calibration_error(conf, ok, a.bins):.3f}")
    s = abstain_summary(conf, ok, a.below)
    print(f"abstain below {a.below:.2f}: uncertain {s['abstain_rate']:.3f} of features; accuracy of the rest "
          f"{s['accuracy_kept']:.3f}, of the uncertain {s['accuracy_uncertain']:.3f}")
    if a.png:
        plot_reliability(bins, a.png, a.title or a.score_json.stem)
        print(f"wrote {a.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
