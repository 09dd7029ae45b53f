"""Benchmark: cost per feature against feature size (not a test).

1. Size sweep: the same boss family (a hollow, filleted boss on a plate), rib family (a filleted rib
   on a plate) and flange family (the boss with a ring of 20 chamfered holes: about 65 faces) at 20,
   60, 150 and 300 mm across, built with build123d.
2. Real parts: every feature of the maps in benchmarks/holdout/realparts/ and benchmarks/realparts/
   whose STEP is in ../shared/realparts (skipped when absent); the slowest feature of each part.

Each feature is identified the way ``ffc classify`` does it, stage by stage in this process: read the
STEP, size the mesh (Params.max_vertices), mesh with the first strategy of the fallback chain,
describe, classify with the bundled model. Wall seconds per stage, and CPU seconds of the whole
(the machine is shared: CPU seconds are the steadier figure).

    .venv/bin/python benchmarks/size_sweep.py [--out docs/benchmarks/size_sweep] [--repeat 3]

writes OUT.json and OUT.md.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SIZES_MM = (20, 60, 150, 300)
STAGES = ("read", "tessellate", "keypoints", "pfh", "th", "shape", "casting", "classify")


def boss_part(size: float, path: Path) -> None:
    """A hollow boss ``size`` across (outer R = size/2, bore R = size/4, height size/5), 2 fillets."""
    from build123d import Align, Box, Cylinder, Pos, export_step, fillet

    r, h, t = size / 2, size / 5, max(size / 8, 2.0)
    plate = Box(3 * size, 3 * size, t, align=(Align.CENTER, Align.CENTER, Align.MAX))
    boss = Cylinder(r, h, align=(Align.CENTER, Align.CENTER, Align.MIN))
    body = plate + boss
    # the boss's foot circle: on the plate top (z = 0), within the boss radius of the axis
    foot = [e for e in body.edges() if abs(e.center().Z) < 1e-6 and abs(e.center().X) < r * 1.01
            and abs(e.center().Y) < r * 1.01 and e.length < 2 * 3.1416 * r * 1.01]
    body = fillet(foot, radius=size / 40)
    body = body - Pos(0, 0, -t) * Cylinder(r / 2, h + t, align=(Align.CENTER, Align.CENTER, Align.MIN))
    export_step(body, str(path))


def flange_part(size: float, path: Path) -> None:
    """:func:`boss_part` with a ring of 20 chamfered blind holes in its top: about 65 faces."""
    import math

    from build123d import Align, Cylinder, Pos, chamfer, export_step, import_step

    boss_part(size, path)
    body = import_step(str(path))
    r, h, hole = size / 2, size / 5, size / 40
    for k in range(20):
        a = 2 * math.pi * k / 20
        body = body - Pos(0.75 * r * math.cos(a), 0.75 * r * math.sin(a), h - h / 2) * Cylinder(
            hole, h / 2, align=(Align.CENTER, Align.CENTER, Align.MIN))
    rims = [e for e in body.edges() if abs(e.center().Z - h) < 1e-6 and e.length < 2 * math.pi * hole * 1.01]
    body = chamfer(rims, length=hole / 3)
    export_step(body, str(path))


def rib_part(size: float, path: Path) -> None:
    """A rib ``size`` long, size/5 high, size/20 thick, with fillets at its foot."""
    from build123d import Align, Box, export_step, fillet

    t = max(size / 8, 2.0)
    plate = Box(2 * size, size, t, align=(Align.CENTER, Align.CENTER, Align.MAX))
    rib = Box(size, size / 20, size / 5, align=(Align.CENTER, Align.CENTER, Align.MIN))
    body = plate + rib
    foot = body.edges().filter_by(lambda e: abs(e.center().Z) < 1e-6 and abs(e.center().X) < size / 2)
    body = fillet(foot, radius=size / 80)
    export_step(body, str(path))


def feature_faces(step: Path) -> list[int]:
    """Faces above the plate top (z > 0)."""
    from ffc_cad.cad.reader import load_part
    from ffc_cad.cad.tessellate import _face_props

    part = load_part(step)
    return [i for i, f in enumerate(part.faces, start=1) if _face_props(f)[1][2] > 1e-6]


def time_feature(step: Path, faces: list[int], clf, params) -> dict:
    """Identify one feature of ``step`` stage by stage; seconds per stage, sizes."""
    from ffc_cad.cad.reader import load_part
    from ffc_cad.featuremap import Feature
    from ffc_cad.featurejobs import feature_jobs, run_feature_job
    from ffc_cad.cad.tessellate import MESH_CHAIN

    c0 = time.process_time()
    t0 = time.perf_counter()
    part = load_part(step)
    t_read = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        (job,) = feature_jobs(part, [Feature("f", tuple(faces))], params, Path(tmp), str(step), keep_mesh=False)
        t_prep = time.perf_counter() - t0
        res = run_feature_job(job, MESH_CHAIN[0].value)
    t0 = time.perf_counter()
    vec = clf.transform([res.descriptor])
    votes = clf.votes_vectors(vec)[0]
    label = str(clf.decide(votes[None, :], vec)[0])
    t_cls = time.perf_counter() - t0
    cpu = time.process_time() - c0
    st = {"read": t_read + t_prep, **{k: res.timings.get(k, 0.0) for k in STAGES[1:-1]}, "classify": t_cls}
    return {"faces": len(faces), "area_mm2": job.area_mm2, "edge_mm": job.edge_mm, "n_vertices": res.n_vertices,
            "n_keypoints": int(len(res.descriptor.keypoints)), "label": label, "stages_s": st,
            "total_s": sum(st.values()), "cpu_s": cpu}


def median_run(step: Path, faces: list[int], clf, params, repeat: int) -> dict:
    runs = [time_feature(step, faces, clf, params) for _ in range(repeat)]
    best = sorted(runs, key=lambda r: r["total_s"])[len(runs) // 2]
    best["runs_total_s"] = [round(r["total_s"], 3) for r in runs]
    return best


def sweep(clf, params, repeat: int, tmp: Path) -> list[dict]:
    rows = []
    for family, build in (("boss", boss_part), ("rib", rib_part), ("flange", flange_part)):
        for size in SIZES_MM:
            step = tmp / f"{family}_{size}.step"
            build(size, step)
            r = median_run(step, feature_faces(step), clf, params, repeat)
            rows.append({"family": family, "size_mm": size, **r})
            print(f"  {family:4s} {size:4d} mm  {r['area_mm2']:9.0f} mm2  {r['faces']:3d} faces  "
                  f"edge {r['edge_mm']:.2f}  {r['n_vertices']:6d} v  {r['total_s']:6.2f} s  cpu {r['cpu_s']:5.2f} s",
                  flush=True)
    return rows


def real_parts(clf, params, repeat: int) -> list[dict]:
    from ffc_cad.featuremap import load_feature_map

    maps = sorted(p for d in ("benchmarks/holdout/realparts", "benchmarks/realparts")
                  for p in (REPO / d).glob("*.features.json"))
    rows = []
    for m in maps:
        fmap = load_feature_map(m)
        step = fmap.part_path()
        if not Path(step).is_file():
            continue
        for feat in fmap.features:
            r = median_run(Path(step), list(feat.faces), clf, params, repeat)
            rows.append({"map": str(m.relative_to(REPO)), "part": Path(step).name, "feature": feat.id,
                         "truth": feat.label, **r})
            print(f"  {Path(step).name[:34]:34s} {feat.id:10s} {r['area_mm2']:9.0f} mm2 {r['faces']:3d} faces "
                  f"{r['n_vertices']:6d} v  {r['total_s']:6.2f} s  cpu {r['cpu_s']:5.2f} s", flush=True)
    return rows


def write_md(out: Path, data: dict) -> None:
    lines = [f"# Cost per feature against feature size", "",
             f"`{data['command']}` on {data['cores']} cores ({data['note']}). Seconds per stage (median of "
             f"{data['repeat']} runs), one feature identified in one process: read = STEP read + sizing.", "",
             "| family | size mm | area mm² | faces | edge mm | vertices | key points | " +
             " | ".join(STAGES) + " | total s | CPU s |", "|" + "---|" * (len(STAGES) + 9)]
    for r in data["sweep"]:
        lines.append(f"| {r['family']} | {r['size_mm']} | {r['area_mm2']:.0f} | {r['faces']} | {r['edge_mm']:.2f} | "
                     f"{r['n_vertices']} | {r['n_keypoints']} | " +
                     " | ".join(f"{r['stages_s'][k]:.2f}" for k in STAGES) + f" | {r['total_s']:.2f} | {r['cpu_s']:.2f} |")
    if data["realparts"]:
        lines += ["", "Real parts (../shared/realparts, features of the committed maps): slowest feature per part", "",
                  "| part | feature | area mm² | faces | vertices | total s | CPU s |", "|---|---|---|---|---|---|---|"]
        by_part: dict[str, dict] = {}
        for r in data["realparts"]:
            if r["part"] not in by_part or r["total_s"] > by_part[r["part"]]["total_s"]:
                by_part[r["part"]] = r
        for r in by_part.values():
            lines.append(f"| {r['part']} | {r['feature']} | {r['area_mm2']:.0f} | {r['faces']} | {r['n_vertices']} | "
                         f"{r['total_s']:.2f} | {r['cpu_s']:.2f} |")
        s = data["realparts_summary"]
        lines += ["", f"All {s['n']} real-part features: median {s['median_s']:.2f} s, max {s['max_s']:.2f} s "
                  f"(CPU: median {s['median_cpu_s']:.2f} s, max {s['max_cpu_s']:.2f} s)."]
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "benchmarks" / "size_sweep")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-sweep", action="store_true")
    ap.add_argument("--note", default="shared machine")
    a = ap.parse_args()
    from ffc_cad import api

    clf = api.load_model()
    params = api.model_params(clf)
    data = {"command": "make bench (benchmarks/size_sweep.py)", "cores": os.cpu_count(), "repeat": a.repeat,
            "note": a.note, "params": {k: params.to_dict()[k] for k in ("target_edge_mm", "max_vertices", "max_keypoints")}}
    with tempfile.TemporaryDirectory(prefix="ffc-sweep-") as tmp:
        print("Size sweep (boss and rib families):")
        data["sweep"] = [] if a.skip_sweep else sweep(clf, params, a.repeat, Path(tmp))
    print("Real parts:")
    data["realparts"] = real_parts(clf, params, a.repeat)
    if data["realparts"]:
        tot = [r["total_s"] for r in data["realparts"]]
        cpu = [r["cpu_s"] for r in data["realparts"]]
        data["realparts_summary"] = {"n": len(tot), "median_s": statistics.median(tot), "max_s": max(tot),
                                     "median_cpu_s": statistics.median(cpu), "max_cpu_s": max(cpu)}
        print("  " + json.dumps(data["realparts_summary"]))
    else:
        print("  (../shared/realparts absent: skipped)")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.with_suffix(".json").write_text(json.dumps(data, indent=1) + "\n")
    write_md(a.out, data)
    print(f"wrote {a.out.with_suffix('.json')} and {a.out.with_suffix('.md')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
