"""Time the descriptor and learning stages on analytic meshes (a Table-3-like table).

Run: ``python benchmarks/descriptors.py [--naive]``. Not a test: numbers depend on the machine.
``--naive`` also times the straightforward key point sampling (sklearn ``KMeans(k)`` defaults over
all vertices) and compares the key point uniformity.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.spatial import cKDTree
from sklearn.cluster import KMeans

from ffc_cad.descriptors import FeatureDescriptor, describe
from ffc_cad.descriptors.analytic import cylinder_shell, sphere
from ffc_cad.learning import FeatureClassifier
from ffc_cad.mesh.surface import SurfaceMesh
from ffc_cad.params import Params


def _mesh(v: np.ndarray, t: np.ndarray, n: np.ndarray) -> SurfaceMesh:
    return SurfaceMesh(v, t, n, np.zeros(len(v), np.int64))


def _uniformity(v: np.ndarray, idx: np.ndarray) -> str:
    tree = cKDTree(v[idx])
    d, _ = tree.query(v[idx], k=2)
    cover, _ = tree.query(v)
    s = d[:, 1]
    return f"spacing {s.mean():.2f} mm (cv {s.std() / s.mean():.3f}), vertex->key point mean {cover.mean():.2f} max {cover.max():.2f}"


def _training_set(params: Params, n_features: int = 185) -> tuple[list[FeatureDescriptor], list[str]]:
    """Descriptors of a few analytic shapes, resampled (150-450 key points each, as N_v/100 of
    15-45k-vertex features) into ``n_features`` labelled features."""
    shapes = {"boss": [cylinder_shell(r, h, 0.5) for r, h in ((4, 10), (6, 15), (8, 12))],
              "rib": [cylinder_shell(r, h, 0.5, caps=False) for r, h in ((20, 3), (30, 4))],
              "other": [sphere(r, 0.5) for r in (6, 9)]}
    base = {lab: [describe(_mesh(*m), params) for m in ms] for lab, ms in shapes.items()}
    rng = np.random.default_rng(0)
    labels = rng.choice(["boss"] * 75 + ["rib"] * 87 + ["other"] * 23, size=n_features, replace=False)
    out = []
    for lab in labels:
        d = base[lab][rng.integers(len(base[lab]))]
        keep = np.sort(rng.choice(len(d.keypoints), size=int(rng.integers(150, 450)), replace=True))
        out.append(FeatureDescriptor(d.keypoints[keep], d.keypoint_xyz[keep], d.pfh[keep], d.th, {}))
    return out, [str(x) for x in labels]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--naive", action="store_true", help="also time sklearn KMeans(k) defaults")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    args = ap.parse_args()
    params = Params()

    t0 = time.perf_counter()
    train, labels = _training_set(params)
    t_desc = time.perf_counter() - t0
    t0 = time.perf_counter()
    clf = FeatureClassifier(params).fit(train, labels)
    t_learn = time.perf_counter() - t0
    n_desc = sum(len(d.pfh) for d in train)
    print(f"learning: codebook (N_w={params.n_words}) + database over {len(train)} features, "
          f"{n_desc} PFHs: {t_learn:.3f} s   (building the toy set's descriptors: {t_desc:.2f} s)")

    meshes = {"20k": cylinder_shell(10.0, 70.0, 0.5), "50k": cylinder_shell(15.0, 118.0, 0.5)}
    rows = []
    for name, (v, t, n) in meshes.items():
        mesh = _mesh(v, t, n)
        best: dict[str, float] = {}
        for _ in range(args.repeat):
            c0 = time.process_time()
            d = describe(mesh, params)
            cpu = time.process_time() - c0
            t0 = time.perf_counter()
            vec = clf.transform([d])
            t1 = time.perf_counter()
            clf.predict_vectors(vec)
            t2 = time.perf_counter()
            times = {**d.timings, "bof": t1 - t0, "knn": t2 - t1, "cpu": cpu}
            best = {k: min(best.get(k, np.inf), x) for k, x in times.items()}
        best["total"] = sum(x for key, x in best.items() if key != "cpu")
        rows.append((name, len(v), len(d.keypoints), best))
        print(f"{name}: {len(v)} vertices, {len(d.keypoints)} key points; {_uniformity(v, d.keypoints)}")
        fp = describe(mesh, Params(local_descriptor="fpfh"))
        print(f"   FPFH instead of PFH: {fp.timings['pfh']:.3f} s")
        if args.naive:
            t0 = time.perf_counter()
            km = KMeans(n_clusters=len(d.keypoints), random_state=0).fit(v)
            t_naive = time.perf_counter() - t0
            idx = np.unique(cKDTree(v).query(km.cluster_centers_)[1])
            print(f"   naive KMeans({len(d.keypoints)}): {t_naive:.2f} s, {km.n_iter_} iterations; {_uniformity(v, idx)}")

    cols = ["keypoints", "pfh", "th", "bof", "knn", "total", "cpu"]
    print("\nidentification time per feature [s] (best of %d; wall clock; cpu = process CPU time of"
          " describe, less sensitive to other users' load)" % args.repeat)
    print(f"{'mesh':>6} {'N_v':>7} {'N_f':>5} " + " ".join(f"{c:>10}" for c in cols))
    for name, nv, nf, best in rows:
        print(f"{name:>6} {nv:>7} {nf:>5} " + " ".join(f"{best[c]:>10.4f}" for c in cols))
    print("paper (Core i9, per model): key points 10 s, PFH 20 s, TH 1 s, BoF 0.1 s, k-NN 0.05 s")


if __name__ == "__main__":
    main()
