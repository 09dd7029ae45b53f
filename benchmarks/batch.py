"""Benchmark: ``ffc batch`` throughput (features per second) on 1 and 2 local workers and a 2-worker
Dask LocalCluster, on the same 20 generated parts (not a test).

Each run starts from an empty output folder and is timed from the call to the summary written, pool
start-up included (what a user waits for); the LocalCluster is started before its run (a cluster
exists before a batch is sent to it) and its start-up is reported apart. The machine's load average
is recorded before and after each run, because the throughput depends on what else runs.

    .venv/bin/python benchmarks/batch.py [--parts 20] [--seed 7] [--out docs/benchmarks]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def one_run(name: str, src: Path, work: Path, **kw) -> dict:
    from ffc_cad.batch import PartStatus, run_batch

    out = work / name
    shutil.rmtree(out, ignore_errors=True)
    before = load()
    t0 = time.perf_counter()
    res = run_batch(src, out, progress=False, **kw)
    wall = time.perf_counter() - t0
    labels = {r.part: r.labels for r in res.rows}
    row = {"run": name, "parts": len(res.rows), "ok": res.count(PartStatus.OK), "failed": res.failed,
           "features": res.n_features, "wall_s": round(wall, 2),
           "features_per_s": round(res.n_features / wall, 4),
           # the parts' own time (in their worker): wall - part_s_sum / workers is the batch's overhead
           "part_s_sum": round(sum(r.seconds for r in res.rows), 2),
           "loadavg_before": before, "loadavg_after": load()}
    print(f"{name:<16} {row['features']} features in {wall:7.1f} s: {row['features_per_s']:.3f} features/s "
          f"(load {before[0]} -> {row['loadavg_after'][0]})", flush=True)
    return {**row, "_labels": labels}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", type=int, default=20)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "benchmarks")
    args = ap.parse_args(argv)

    from distributed import LocalCluster

    from ffc_cad.synth import generate_dataset

    work = Path(tempfile.mkdtemp(prefix="ffc-bench-batch-"))
    src = work / "parts"
    generate_dataset(src, count=args.parts, seed=args.seed)
    runs = [one_run("local-1", src, work, workers=1), one_run("local-2", src, work, workers=2)]
    t0 = time.perf_counter()
    import dask

    # workers must not be daemonic: ffc-cad meshes each feature in a child process it can kill
    with dask.config.set({"distributed.worker.daemon": False}), \
            LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                         dashboard_address=None, env={"PYTHONPATH": str(REPO)}) as lc:
        start_s = time.perf_counter() - t0
        runs.append(one_run("dask-local-2", src, work, scheduler=lc.scheduler_address))
    same = all(r["_labels"] == runs[0]["_labels"] for r in runs)
    for r in runs:
        del r["_labels"]
    by = {r["run"]: r for r in runs}
    result = {
        "command": "make bench (benchmarks/batch.py)",
        "parts": args.parts, "seed": args.seed, "cpus": os.cpu_count(), "python": sys.version.split()[0],
        "runs": runs, "dask_cluster_start_s": round(start_s, 2), "same_labels_in_all_runs": same,
        "speedup_2_vs_1": round(by["local-2"]["features_per_s"] / by["local-1"]["features_per_s"], 3),
        "dask_vs_local_2": round(by["dask-local-2"]["features_per_s"] / by["local-2"]["features_per_s"], 3),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "batch.json").write_text(json.dumps(result, indent=2) + "\n")
    lines = [
        "# `ffc batch` throughput", "",
        f"{args.parts} generated parts (`ffc synth --count {args.parts} --seed {args.seed}`), bundled model, "
        f"{os.cpu_count()} CPUs. Written by `make bench` (`benchmarks/batch.py`).", "",
        "| run | features | wall s | sum of part s | features/s | load avg before -> after (1 min) |",
        "|---|---|---|---|---|---|",
    ]
    lines += [f"| {r['run']} | {r['features']} | {r['wall_s']} | {r['part_s_sum']} | {r['features_per_s']:.3f} | "
              f"{r['loadavg_before'][0]} -> {r['loadavg_after'][0]} |" for r in runs]
    lines += ["", f"- 2 local workers vs 1: **{result['speedup_2_vs_1']:.2f}x**",
              f"- Dask LocalCluster (2 workers) vs 2 local workers: **{result['dask_vs_local_2']:.2f}x** "
              f"(cluster start-up {start_s:.1f} s, not in its run)",
              f"- same labels in all runs: {same}", ""]
    (args.out / "batch.md").write_text("\n".join(lines))
    print("\n".join(lines[-4:]))
    shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
