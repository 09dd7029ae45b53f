"""Speed of ``ffc mesh``: meshing a sample part with its feature rules vs gmsh alone on the same part.

Run: ``python benchmarks/femesh.py`` (part of ``make bench``). Writes ``docs/benchmarks/femesh.json`` and
``docs/benchmarks/femesh.md``.

* ``rules``: :func:`ffc_cad.api.mesh_part` end to end with the bundled rules (find the rule edges,
  import, transfinite curves and size fields, mesh in the watched child process, write ``.msh``); the
  check is not included.
* ``gmsh``: gmsh's own run on the same part: import the BREP, ``Mesh.MeshSizeMax`` = the same global
  size, ``generate``, write ``.msh``; no rules.

Median of ``--repeat`` runs each, one after the other on one core (``Mesh.MaxNumThreads*`` = 1 in both).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import tempfile
import time
from pathlib import Path

import OCP  # noqa: F401  # OCP before gmsh
import gmsh
from OCP.BRepTools import BRepTools

from ffc_cad.api import mesh_part
from ffc_cad.cad.reader import load_part

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ("bracket", "housing", "lever")
LIMIT = 2.0  #: the issue's goal: rules at most 2x gmsh's own time


def gmsh_alone(part, size: float, volume: bool, tmp: Path) -> float:  # noqa: ANN001 - CadPart
    brep = tmp / "part.brep"
    BRepTools.Write_s(part.shape, str(brep))
    t0 = time.perf_counter()
    if not gmsh.isInitialized():
        gmsh.initialize(readConfigFiles=False, interruptible=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.clear()
    gmsh.model.occ.importShapes(str(brep), highestDimOnly=False)
    gmsh.model.occ.synchronize()
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    for k in ("Mesh.MaxNumThreads1D", "Mesh.MaxNumThreads2D", "Mesh.MaxNumThreads3D"):
        gmsh.option.setNumber(k, 1)
    gmsh.model.mesh.generate(3 if volume else 2)
    gmsh.write(str(tmp / "plain.msh"))
    seconds = time.perf_counter() - t0
    gmsh.clear()
    return seconds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--size", type=float, default=2.0)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "benchmarks")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory(prefix="ffc-bench-femesh-") as t:
        tmp = Path(t)
        for name in SAMPLES:
            step, labels = ROOT / "samples" / f"{name}.step", ROOT / "samples" / f"{name}.features.json"
            part = load_part(step)
            for volume in (False, True):
                ours, plain, nodes = [], [], 0
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    res = mesh_part(part, labels, out=tmp / "rules.msh", size_mm=args.size, volume=volume)
                    ours.append(time.perf_counter() - t0)
                    nodes = res.n_nodes
                    plain.append(gmsh_alone(part, args.size, volume, tmp))
                row = {"part": name, "mesh": "volume" if volume else "surface", "nodes": nodes,
                       "rules_s": round(statistics.median(ours), 3), "gmsh_s": round(statistics.median(plain), 3)}
                row["ratio"] = round(row["rules_s"] / row["gmsh_s"], 2)
                rows.append(row)
                print(row, flush=True)
    worst = max(r["ratio"] for r in rows)
    data = {"benchmark": "femesh", "command": "python benchmarks/femesh.py", "size_mm": args.size,
            "repeat": args.repeat, "limit_ratio": LIMIT, "worst_ratio": worst, "met": worst <= LIMIT,
            "machine": {"python": platform.python_version(), "gmsh": gmsh.__version__, "cpu": platform.processor()},
            "rows": rows}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "femesh.json").write_text(json.dumps(data, indent=2) + "\n")
    md = ["# ffc mesh speed: with feature rules vs gmsh alone", "",
          f"`{data['command']}`, global size {args.size} mm, median of {args.repeat} runs. "
          f"Goal: rules <= {LIMIT}x gmsh. Worst ratio: **{worst}** ({'met' if data['met'] else 'NOT met'}).", "",
          "| part | mesh | nodes | with rules (s) | gmsh alone (s) | ratio |", "|---|---|---:|---:|---:|---:|"]
    md += [f"| {r['part']} | {r['mesh']} | {r['nodes']} | {r['rules_s']} | {r['gmsh_s']} | {r['ratio']} |" for r in rows]
    (args.out / "femesh.md").write_text("\n".join(md) + "\n")


if __name__ == "__main__":
    main()
