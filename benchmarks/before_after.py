"""Accuracy of the bundled model on every labelled set, for two commits of ffc_cad (not a test).

    .venv/bin/python benchmarks/before_after.py BEFORE_REV AFTER_REV [--out docs/benchmarks/accuracy_before_after.json]
        [--rows docs/benchmarks/accuracy] [--no-run]

For each revision, ``git archive REV ffc_cad`` is unpacked into a temporary folder and
``benchmarks/holdout/score.py`` runs the real ``ffc classify`` of that snapshot on samples/,
benchmarks/holdout/parts and benchmarks/holdout/realparts (the last needs ../shared/realparts). The CLI
runs with the snapshot as its working directory: ``python -m`` puts the working directory first on
``sys.path``, so run from the repository it would import the live tree instead of the snapshot.
A part that fails to classify counts its features as wrong (``accuracy_failed_as_wrong``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SETS = ("samples", "benchmarks/holdout/parts", "benchmarks/holdout/realparts")


def score(rev: str, sets: list[str], work: Path, rows_dir: Path) -> dict:
    snap = work / rev
    snap.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(REPO), "archive", rev, "ffc_cad"], check=True, capture_output=True)
    subprocess.run(["tar", "-x", "-C", str(snap)], input=archive.stdout, check=True)
    commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", rev], check=True, capture_output=True,
                            text=True).stdout.strip()
    ffc = f"env PYTHONPATH={snap} {sys.executable} -m ffc_cad"
    out: dict = {"rev": rev, "commit": commit, "sets": {}}
    for s in sets:
        rows_path = rows_dir / f"{rev}-{s.replace('/', '_')}.json"
        subprocess.run([sys.executable, str(REPO / "benchmarks/holdout/score.py"), str(REPO / s),
                        "--ffc", ffc, "--json", str(rows_path)], cwd=snap, capture_output=True, check=True)
        out["sets"][s] = summarise(rows_path)
        print(f"{rev} {s}: {out['sets'][s]}", flush=True)
    return out


def summarise(rows_path: Path) -> dict:
    """Accuracy from score.py's ``--json`` rows; features of failed parts counted separately."""
    data = json.loads(rows_path.read_text())
    rows, failed = data["rows"], data["failures"]
    n_failed_features = sum(len(json.loads(Path(m).read_text())["features"]) for m, _ in failed)
    ok = sum(r["truth"] == r["pred"] for r in rows)
    n = len(rows)
    return {"features_classified": n, "correct": ok, "accuracy": round(ok / n, 4) if n else None,
            "parts_failed": len(failed), "features_in_failed_parts": n_failed_features,
            "accuracy_failed_as_wrong": round(ok / (n + n_failed_features), 4) if n + n_failed_features else None,
            "failures": [f"{Path(m).name}: {e}" for m, e in failed]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "benchmarks" / "accuracy_before_after.json")
    ap.add_argument("--rows", type=Path, default=REPO / "docs" / "benchmarks" / "accuracy",
                    help="folder of the per-feature results, REV-SET.json (score.py --json)")
    ap.add_argument("--no-run", action="store_true", help="only summarise the files already in --rows")
    a = ap.parse_args()
    sets = [s for s in SETS if any((REPO / s).rglob("*.features.json"))]
    res: dict = {"command": f"benchmarks/before_after.py {a.before} {a.after}", "cores": os.cpu_count()}
    a.rows.mkdir(parents=True, exist_ok=True)
    if a.no_run:
        for key, rev in (("before", a.before), ("after", a.after)):
            res[key] = {"rev": rev, "sets": {s: summarise(a.rows / f"{rev}-{s.replace('/', '_')}.json") for s in sets}}
    else:
        with tempfile.TemporaryDirectory(prefix="ffc-before-after-") as tmp:
            res["before"] = score(a.before, sets, Path(tmp), a.rows)
            res["after"] = score(a.after, sets, Path(tmp), a.rows)
    res["change"] = {}
    for s in sets:
        rows = [{(Path(r["map"]).name, r["id"]): r for r in json.loads(
            (a.rows / f"{rev}-{s.replace('/', '_')}.json").read_text())["rows"]} for rev in (a.before, a.after)]
        both = set(rows[0]) & set(rows[1])
        acc = [res[k]["sets"][s]["accuracy"] for k in ("before", "after")]
        res["change"][s] = {
            "accuracy": None if None in acc else round(acc[1] - acc[0], 4),
            "features_in_both": len(both),
            "predictions_changed": sorted(f"{m}#{i}" for m, i in both if rows[0][m, i]["pred"] != rows[1][m, i]["pred"]),
            "votes_changed": sorted(f"{m}#{i}" for m, i in both if rows[0][m, i]["votes"] != rows[1][m, i]["votes"]),
        }
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(res, indent=1) + "\n")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
