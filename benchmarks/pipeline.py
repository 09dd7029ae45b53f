"""Benchmark: per-stage times per feature, like the paper's Table 3 (not a test).

Identification phase: a mid-size boss (20-50k vertices at the default 0.5 mm edge) read from STEP,
tessellated, described and classified with the bundled model, repeated; then STEP-to-labels through
the CLI path (report + labeled STEP). Learning phase: description of the generated ``paper-like`` set
(185 features) and the codebook / classifier fit.

    .venv/bin/python benchmarks/pipeline.py [--repeat 5] [--skip-learning]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def mid_size_boss(path: Path) -> list[int]:
    """A plate with a hollow boss, R 20 mm, hole R 10 mm, 36 mm tall, filleted: about 40k vertices."""
    from build123d import Align, Box, Cylinder, Pos, export_step, fillet  # noqa: F401

    from ffc_cad.cad.reader import load_part

    body = Box(160, 120, 12) + Pos(0, 0, 6) * Cylinder(20, 36, align=(Align.CENTER, Align.CENTER, Align.MIN))
    body = body - Pos(0, 0, 6) * Cylinder(10, 36, align=(Align.CENTER, Align.CENTER, Align.MIN))
    export_step(body, str(path))
    part = load_part(path)
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    faces = []
    for i, f in enumerate(part.faces, start=1):
        g = GProp_GProps()
        BRepGProp.SurfaceProperties_s(f, g)
        c = g.CentreOfMass()
        if c.Z() > 6.01 and abs(c.X()) < 21 and abs(c.Y()) < 21:
            faces.append(i)
    return faces


def fmt(xs: list[float]) -> str:
    return f"{statistics.median(xs):7.3f}" + (f" ± {statistics.pstdev(xs):.3f}" if len(xs) > 1 else "")


#: the stages of identifying one feature once it is meshed (the paper's Table 3 identification phase)
IDENTIFICATION = ("keypoints", "pfh", "th", "shape", "casting", "bof", "classify")


def identification(repeat: int) -> dict:
    from ffc_cad import api
    from ffc_cad.cad.reader import load_part
    from ffc_cad.featuremap import make_feature_map, save_feature_map

    tmp = Path(tempfile.mkdtemp(prefix="ffc-bench-"))
    step = tmp / "boss.step"
    faces = mid_size_boss(step)
    save_feature_map(make_feature_map("boss.step", [("boss-1", faces, None)]), tmp / "boss.features.json")
    # a process pays this once (the booster is fitted again from the stored vectors on load)
    t0 = time.perf_counter()
    clf = api.load_model()
    t_load = time.perf_counter() - t0
    stages: dict[str, list[float]] = {}
    totals, step_to_labels = [], []
    nv = nk = 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        part = load_part(step)
        t_read = time.perf_counter() - t0
        rep = api.classify(part, {"boss-1": faces}, model=clf)
        f = rep.features[0]
        nv, nk = f.n_vertices, f.n_keypoints
        stages.setdefault("read STEP", []).append(t_read)
        for k, v in f.timings_s.items():
            stages.setdefault(k, []).append(v)
        totals.append(sum(f.timings_s[k] for k in IDENTIFICATION))
        t0 = time.perf_counter()
        api.classify(step, tmp / "boss.features.json", model=clf, out_step=tmp / "out.step")
        step_to_labels.append(time.perf_counter() - t0)
    print(f"\nIdentification phase, one boss feature: {nv} vertices, {nk} key points, {repeat} runs (median ± sd, s)")
    print(f"  {'stage':<34} seconds")
    names = {
        "read STEP": "read STEP (OCP)",
        "tessellate": "dense tessellation (gmsh)",
        "keypoints": "key point sampling (k-means++/k-means)",
        "pfh": "PFH calculation",
        "th": "TH calculation",
        "shape": "orientation and proportions",
        "casting": "casting-engineer block",
        "bof": "BoF feature vector",
        "classify": "feature class identification (learner)",
    }
    for k, label in names.items():
        if k in stages:
            print(f"  {label:<34} {fmt(stages[k])}")
    print(f"  {'identification (all the above)':<34} {fmt(totals)}   (paper: ~31 s)")
    print(f"  {'model load (once per process)':<34} {t_load:8.3f}")
    print(f"  {'STEP-to-labels, incl. STEP output':<34} {fmt(step_to_labels)}")
    med = {k: statistics.median(v) for k, v in stages.items()}
    return {"schema": "ffc-benchmark-pipeline/1", "feature": "hollow boss on a plate (benchmarks/pipeline.py)",
            "n_vertices": nv, "n_keypoints": nk, "repeat": repeat, "cores": os.cpu_count(),
            "python": sys.version.split()[0], "median_s": med, "runs_s": stages,
            "identification_median_s": statistics.median(totals), "model_load_s": t_load,
            "step_to_labels_median_s": statistics.median(step_to_labels)}


def learning(workers: int | None) -> None:
    from ffc_cad.learning.classifier import FeatureClassifier
    from ffc_cad.params import Params
    from ffc_cad.pipeline import describe_dataset
    from ffc_cad.synth import generate_dataset

    data_dir = Path(os.environ.get("FFC_BENCH_DATA", Path(tempfile.gettempdir()) / "ffc-bench-paper-like"))
    if not any(data_dir.glob("*.features.json")):
        t0 = time.perf_counter()
        generate_dataset(data_dir, count=0, seed=1, preset="paper-like")
        print(f"\n(generated the paper-like set in {time.perf_counter() - t0:.1f} s)")
    params = Params()
    t0 = time.perf_counter()
    data = describe_dataset(data_dir, params, workers=workers)
    t_desc = time.perf_counter() - t0
    n = len(data.labels)
    per = {k: float(np.sum([t.get(k, 0.0) for t in data.timings])) for k in ("tessellate", "keypoints", "pfh", "th")}
    t0 = time.perf_counter()
    clf = FeatureClassifier(params).fit(data.descriptors, data.labels)
    t_fit = time.perf_counter() - t0
    counts = {c: data.labels.count(c) for c in sorted(set(data.labels))}
    print(f"\nLearning phase: {n} features {counts}, median {int(np.median(data.n_vertices))} vertices/feature")
    print(f"  {'tessellation (sum over features)':<34} {per['tessellate']:8.2f}")
    print(f"  {'key point sampling (sum)':<34} {per['keypoints']:8.2f}")
    print(f"  {'PFH calculation (sum)':<34} {per['pfh']:8.2f}")
    print(f"  {'TH calculation (sum)':<34} {per['th']:8.2f}")
    print(f"  {'codebook + BoF + k-NN index':<34} {t_fit:8.2f}   (paper: codebook ~20 s)")
    print(f"  {'wall time, all features':<34} {t_desc + t_fit:8.2f}   ({workers or os.cpu_count()} workers)")
    _ = clf


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--skip-learning", action="store_true")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--json", type=Path, default=None, help="also write the identification timings here (JSON)")
    args = ap.parse_args()
    print(f"ffc-cad benchmark on {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    result = identification(args.repeat)
    if args.json is not None:
        import json

        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1) + "\n")
    if not args.skip_learning:
        learning(args.workers)
    return 0


if __name__ == "__main__":
    sys.exit(main())
