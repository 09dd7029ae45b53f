#!/usr/bin/env python
"""Score the real ``ffc classify`` CLI on labelled feature maps (hold-out generalisation check).

    python benchmarks/holdout/score.py DIR [DIR ...] [--model M] [--ffc PATH] [--json OUT]

Every ``*.features.json`` under the folders (recursively) is classified with a subprocess
``ffc classify PART --features MAP --report TMP.json`` (the bundled model unless ``--model``); the
map's labels are the truth. Prints per-class recall, accuracy, a confusion matrix (rows = truth,
columns = prediction), the misclassified features and the time per part. Exit 0 (also when parts
fail: failures are listed).
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_FFC = HERE.parents[1] / ".venv" / "bin" / "ffc"


def run_one(ffc: str, fmap: Path, model: str | None, tmp: Path):
    data = json.loads(fmap.read_text())
    part = (fmap.parent / data["part"]).resolve()
    rep = tmp / (fmap.name + ".report.json")
    cmd = shlex.split(ffc) + ["classify", str(part), "--features", str(fmap), "--report", str(rep)]
    if model:
        cmd += ["--model", model]
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.time() - t0
    if p.returncode != 0:
        return data, None, dt, (p.stderr.strip().splitlines() or ["exit %d" % p.returncode])[-1]
    return data, json.loads(rep.read_text()), dt, None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="score ffc classify on labelled feature maps")
    ap.add_argument("dirs", nargs="+", type=Path)
    ap.add_argument("--model", default=None, help="model .npz (default: the bundled model)")
    ap.add_argument("--ffc", default=str(DEFAULT_FFC) if DEFAULT_FFC.exists() else "ffc",
                    help="the ffc command (a command line, split with shlex), e.g. "
                         "'env PYTHONPATH=/tmp/ffc_head .venv/bin/python -m ffc_cad' to score a frozen snapshot")
    ap.add_argument("--json", type=Path, default=None, help="also write all per-feature results here")
    a = ap.parse_args(argv)

    maps = sorted({m for d in a.dirs for m in (d.rglob("*.features.json") if d.is_dir() else [d])})
    if not maps:
        print("no *.features.json found", file=sys.stderr)
        return 0
    rows, failures, times = [], [], []
    with tempfile.TemporaryDirectory() as td:
        for m in maps:
            data, rep, dt, err = run_one(a.ffc, m, a.model, Path(td))
            times.append(dt)
            if err:
                failures.append((m, err))
                print(f"FAIL {m}: {err}", file=sys.stderr)
                continue
            pred = {f["id"]: f for f in rep["features"]}
            for f in data["features"]:
                r = pred.get(f["id"])
                rows.append({"map": str(m), "id": f["id"], "truth": f["label"], "kind": f.get("kind", ""), "dims": f.get("dims_mm", {}),
                             "pred": r["label"] if r else "?", "conf": r.get("confidence") if r else None,
                             "votes": r.get("votes") if r else None, "n_faces": len(f["faces"])})
            print(f"{m.name:45s} {dt:5.1f}s  " + " ".join(
                f"{f['id']}:{pred[f['id']]['label']}" + ("" if pred[f["id"]]["label"] == f["label"] else "(X)")
                for f in data["features"] if f["id"] in pred), file=sys.stderr, flush=True)

    classes = sorted({r["truth"] for r in rows} | {r["pred"] for r in rows})
    conf = defaultdict(Counter)
    for r in rows:
        conf[r["truth"]][r["pred"]] += 1
    n = len(rows)
    ok = sum(r["truth"] == r["pred"] for r in rows)
    print(f"\n== {' '.join(str(d) for d in a.dirs)}  model={a.model or 'bundled'}  ffc={a.ffc}")
    try:
        info = json.loads(subprocess.run(shlex.split(a.ffc) + ["model"] + ([a.model] if a.model else []),
                                         capture_output=True, text=True).stdout)
        print(f"model: source={info.get('source')} classes={info.get('classes')} "
              f"n_training_features={info.get('n_training_features')}")
    except Exception:
        pass
    print(f"parts {len(maps)} (failed {len(failures)}), features {n}, accuracy {ok / n if n else 0:.3f} ({ok}/{n})")
    print("recall: " + ", ".join(
        f"{c} {conf[c][c] / sum(conf[c].values()):.3f} ({conf[c][c]}/{sum(conf[c].values())})"
        for c in classes if sum(conf[c].values())))
    w = max(8, max(len(c) for c in classes) + 2)
    print("confusion (rows truth, cols predicted):")
    print(" " * w + "".join(f"{c:>{w}s}" for c in classes))
    for t in classes:
        if sum(conf[t].values()):
            print(f"{t:<{w}s}" + "".join(f"{conf[t][p]:>{w}d}" for p in classes))
    kinds = defaultdict(Counter)
    for r in rows:
        if r["kind"] and " " not in r["kind"]:
            kinds[r["truth"] + ":" + r["kind"].split("-")[0]][r["pred"]] += 1
    if kinds:
        print("by kind (truth:kind -> predictions):")
        for k in sorted(kinds):
            c = kinds[k]
            print(f"  {k:16s} n={sum(c.values()):3d}  " + "  ".join(f"{p}={c[p]}" for p in classes if c[p]))
    bad = [r for r in rows if r["truth"] != r["pred"]]
    print(f"misclassified ({len(bad)}):")
    for r in bad:
        v = r["votes"] or {}
        print(f"  {Path(r['map']).name:40s} {r['id']:10s} {r['kind']:28s} truth={r['truth']:6s} pred={r['pred']:6s} "
              f"votes={ {k: round(x, 2) for k, x in v.items()} } {r['dims'] or ''}")
    for m, e in failures:
        print(f"  FAILED {m}: {e}")
    if times:
        print(f"time per part: mean {sum(times) / len(times):.1f}s, max {max(times):.1f}s, total {sum(times):.0f}s")
    if a.json:
        a.json.write_text(json.dumps({"rows": rows, "failures": [(str(m), e) for m, e in failures]}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
