"""Cost of the casting block's thickness rays at ``casting_reach`` 0 (60 mm rays) and 1 (the feature's
diameter), on the same feature meshes and key points, in one process, so the two are measured alike.

The meshes are the hand-labelled real-part features of ``benchmarks/realparts`` (the largest features this
repository has) as the evaluation cache holds them (``$FFC_EVAL_CACHE``, default ``build/figures/eval-cache``;
described on a miss). Writes ``docs/benchmarks/casting_reach_cost.json|md``.

    .venv/bin/python benchmarks/casting_reach_cost.py [--repeat 3]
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
OUT = ROOT / "docs" / "benchmarks" / "casting_reach_cost"


def _time(fn, repeat: int) -> float:
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from ffc_cad.descriptors.casting import casting_descriptor, ray_reach_mm
    from ffc_cad.evaluation.loading import load_eval_data
    from ffc_cad.params import Params

    params = Params()
    cache = Path(os.environ.get("FFC_EVAL_CACHE", ROOT / "build" / "figures" / "eval-cache"))
    data = load_eval_data(ROOT / "benchmarks" / "realparts", params, cache_dir=cache, workers=1)
    rows = []
    for fid, mesh, desc in zip(data.ids, data.meshes, data.descriptors):
        row = {"feature": fid, "n_vertices": int(len(mesh.vertices)), "n_keypoints": int(len(desc.keypoints))}
        for reach in (0.0, 1.0):
            reach_mm = ray_reach_mm(mesh.vertices, params.th_max_mm, reach)
            row[f"ray_mm_{reach:g}"] = reach_mm
            row[f"seconds_{reach:g}"] = _time(lambda r=reach_mm: casting_descriptor(
                mesh.vertices, mesh.triangles, mesh.normals, desc.keypoints, max_mm=r,
                wall_deg=params.casting_wall_deg, up_switch=params.up_switch), args.repeat)
        rows.append(row)
    summary = {}
    for reach in ("0", "1"):
        t = [r[f"seconds_{reach}"] for r in rows]
        summary[reach] = {"median_s": statistics.median(t), "max_s": max(t), "sum_s": sum(t)}
    longer = [r for r in rows if r["ray_mm_1"] > r["ray_mm_0"]]
    data_out = {"command": "python benchmarks/casting_reach_cost.py", "repeat": args.repeat,
                "n_features": len(rows), "n_longer_rays": len(longer), "summary": summary, "features": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(data_out, indent=1) + "\n")
    slow = sorted(rows, key=lambda r: -r["seconds_1"])[:5]
    md = ["# Casting block: cost of the thickness rays, 60 mm against the feature's diameter", "",
          f"`{data_out['command']}` (median of {args.repeat} runs per feature, one process, both reaches on the same "
          f"mesh and key points). {len(rows)} real-part features (`benchmarks/realparts`); "
          f"{len(longer)} of them are more than 60 mm across, so their rays get longer.", "",
          "| `casting_reach` | median s | max s | sum s |", "|---|---|---|---|"]
    for reach in ("0", "1"):
        s = summary[reach]
        md.append(f"| {reach} | {s['median_s']:.3f} | {s['max_s']:.3f} | {s['sum_s']:.2f} |")
    md += ["", "Slowest at reach 1:", "", "| feature | vertices | key points | ray mm (0 / 1) | s (0 / 1) |",
           "|---|---|---|---|---|"]
    for r in slow:
        md.append(f"| `{r['feature']}` | {r['n_vertices']} | {r['n_keypoints']} | {r['ray_mm_0']:.0f} / "
                  f"{r['ray_mm_1']:.0f} | {r['seconds_0']:.3f} / {r['seconds_1']:.3f} |")
    args.out.with_suffix(".md").write_text("\n".join(md) + "\n")
    print("\n".join(md[4:8]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
