"""Does a busy machine change a feature's mesh and descriptors? One slow feature, idle and under load.

Which meshing attempt of :data:`ffc_cad.cad.tessellate.MESH_CHAIN` succeeds decides a feature's mesh and
so its descriptors. ``benchmarks/data/slow_bump.brep`` is the slowest feature of the bundled model's
training set (``make model``: part_0094's ``other-1``, a generated free-form bump that gmsh
Frontal-Delaunay meshes in 20-27 s, near the first attempt's 30 s share of the 120 s budget). This
command describes it as the pipeline does (:func:`ffc_cad.featurejobs.feature_jobs` and
:func:`ffc_cad.featurejobs.run_feature_jobs`: the real worker pool and fallback chain), once on an idle machine and once while
``--load`` CPU-bound processes per core run beside it, and reports for each the attempt that meshed it,
the failed attempts, its CPU and wall seconds in the worker (all attempts), and a digest of its
descriptor arrays. Run at an older commit (before the CPU-time budget) it reports no CPU seconds.

Usage::

    .venv/bin/python benchmarks/load_invariance.py [--load 2] --out docs/benchmarks/load_invariance

writes ``OUT.json`` and ``OUT.md``. Nothing is chosen by it.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BREP = ROOT / "benchmarks" / "data" / "slow_bump.brep"
_BUSY = "import time\nend = time.time() + 3600\nwhile time.time() < end: pass"


def _digest(desc: Any) -> str:
    h = hashlib.sha256()
    for name in ("keypoints", "keypoint_xyz", "pfh", "th", "shape", "casting"):
        h.update(np.ascontiguousarray(getattr(desc, name)).tobytes())
    return h.hexdigest()[:16]


def describe_once(brep: Path) -> dict[str, Any]:
    """Mesh and describe the feature in ``brep`` (all its faces) as the pipeline does: its job written
    and sized by :func:`ffc_cad.featurejobs.feature_jobs`, run along the shipped chain and budget by
    :func:`ffc_cad.featurejobs.run_feature_jobs`."""
    from ffc_cad.cad.reader import load_part
    from ffc_cad.featuremap import Feature
    from ffc_cad.featurejobs import feature_jobs, import_worker_modules, run_feature_jobs, temporary_folder
    from ffc_cad.params import Params
    from ffc_cad.workers import job_budget_s, worker_pool

    part = load_part(brep)
    feature = Feature("bump", tuple(range(1, part.n_faces + 1)))
    with temporary_folder() as tmp, worker_pool(1, initializer=import_worker_modules) as pool:
        jobs = feature_jobs(part, [feature], Params(), Path(tmp), brep.name, keep_mesh=False)
        (out,) = run_feature_jobs(pool, jobs)
    row: dict[str, Any] = {"attempt": out.attempt, "failed": [list(f) for f in out.failures],
                           "error": out.error, "wall_s": round(out.seconds, 1),
                           "cpu_s": round(getattr(out, "cpu_seconds", float("nan")), 1),
                           "budget_s": job_budget_s()}
    if out.ok:
        row.update(n_vertices=out.value.n_vertices, digest=_digest(out.value.descriptor))
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--load", type=int, default=2, help="CPU-bound processes per core beside the worker")
    ap.add_argument("--brep", default=str(BREP))
    ap.add_argument("--out", default=None, help="write OUT.json and OUT.md")
    args = ap.parse_args(argv)
    brep = Path(args.brep)
    runs = {"idle": describe_once(brep)}
    print("idle:", runs["idle"], flush=True)
    n = args.load * (os.cpu_count() or 1)
    busy = [subprocess.Popen([sys.executable, "-c", _BUSY]) for _ in range(n)]
    try:
        runs["loaded"] = describe_once(brep)
    finally:
        for p in busy:
            p.kill()
            p.wait()
    print("loaded:", runs["loaded"], flush=True)
    same = runs["idle"].get("digest") is not None and runs["idle"].get("digest") == runs["loaded"].get("digest")
    res = {"command": "python benchmarks/load_invariance.py " + " ".join(argv if argv is not None else sys.argv[1:]),
           "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
           "feature": str(brep.relative_to(ROOT)) if brep.resolve().is_relative_to(ROOT) else brep.name,
           "busy_processes": n, "runs": runs, "same_descriptors": same}
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.with_suffix(".json").write_text(json.dumps(res, indent=2) + "\n")
        lines = [f"# Load invariance of a feature's description\n",
                 f"Written by `{res['command']}` ({res['machine']['cpus']} CPUs). Feature: `{res['feature']}`; "
                 f"loaded = {n} CPU-bound processes beside the worker.\n",
                 "| run | meshed by | failed attempts | CPU s | wall s | vertices | descriptor digest |",
                 "|---|---|---|---|---|---|---|"]
        for name, r in runs.items():
            failed = "; ".join(f"{a}: {why}" for a, why in r["failed"]) or "-"
            lines.append(f"| {name} | {r['attempt']} | {failed} | {r['cpu_s']} | {r['wall_s']} | "
                         f"{r.get('n_vertices', '-')} | `{r.get('digest', '-')}` |")
        lines.append(f"\nSame descriptors idle and loaded: **{'yes' if same else 'no'}**.\n")
        out.with_suffix(".md").write_text("\n".join(lines))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
