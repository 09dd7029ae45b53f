"""The workbench side of ``ffc classify`` / ``ffc extract`` / ``ffc faces`` / ``ffc train`` (no GUI code here).

``classify_object`` exports the object's shape with ``Shape.exportBrep`` (so FreeCAD and the CLI
number the same faces), writes an ``ffc-features/1`` map, runs the CLI and validates the
``ffc-report/1`` it writes.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from ffc_workbench import runner

FEATURES_FORMAT = "ffc-features/1"
REPORT_FORMAT = "ffc-report/1"


@dataclass
class FeatureResult:
    """One feature of the report; ``label`` is None and ``error`` says why when ffc could not classify it."""

    id: str
    faces: list[int]
    label: str | None
    confidence: float | None
    votes: dict = field(default_factory=dict)
    raw: dict = field(default_factory=dict)
    error: str | None = None


@dataclass
class ClassifyResult:
    features: list[FeatureResult]
    report: dict
    report_path: str
    elapsed_s: float
    labeled_step: str | None = None


def feature_map(part_name: str, groups: list[list[int]], labels: list[str | None] | None = None,
                ids: list[str] | None = None) -> dict:
    feats = []
    for i, g in enumerate(groups):
        f = {"id": ids[i] if ids else f"feature-{i + 1}", "faces": [f"Face{n}" for n in g]}
        if labels and labels[i]:
            f["label"] = labels[i]
        feats.append(f)
    return {"format": FEATURES_FORMAT, "part": part_name, "units": "mm", "features": feats}


def write_json(path: str | Path, data) -> None:
    import json

    tmp = str(path) + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(data, fh, indent=2)
        fh.write("\n")
    os.replace(tmp, path)


def export_brep(shape, path: str | Path) -> str:
    shape.exportBrep(str(path))
    if not os.path.isfile(path) or os.path.getsize(path) == 0:
        raise runner.FFCRunError(f"FreeCAD could not write the BREP file {path}.")
    return str(path)


def _face_no(name) -> int:
    s = str(name)
    if not s.startswith("Face") or not s[4:].isdigit() or int(s[4:]) < 1:
        raise runner.FFCRunError(f"the report names an unknown face {name!r}.")
    return int(s[4:])


def parse_report(report, sent: dict) -> list[FeatureResult]:
    """Validate an ``ffc-report/1`` against the feature map that was sent."""
    if not isinstance(report, dict) or report.get("format") != REPORT_FORMAT:
        got = report.get("format") if isinstance(report, dict) else type(report).__name__
        raise runner.FFCRunError(f"ffc wrote a report of format {got!r}, expected {REPORT_FORMAT!r}.")
    feats = report.get("features")
    if not isinstance(feats, list):
        raise runner.FFCRunError("the ffc report has no 'features' list.")
    want = {f["id"]: [_face_no(n) for n in f["faces"]] for f in sent["features"]}
    out = []
    for f in feats:
        failed = isinstance(f, dict) and f.get("label") is None and isinstance(f.get("error"), str)
        if not isinstance(f, dict) or not isinstance(f.get("id"), str) or not (
                isinstance(f.get("label"), str) or failed):
            raise runner.FFCRunError(f"the ffc report has a malformed feature entry: {f!r:.200}")
        if f["id"] not in want:
            raise runner.FFCRunError(f"the ffc report names a feature that was not sent: {f['id']!r}.")
        faces = [_face_no(n) for n in f.get("faces", [f"Face{n}" for n in want[f["id"]]])]
        if sorted(faces) != sorted(want[f["id"]]):
            raise runner.FFCRunError(f"the ffc report gives feature {f['id']!r} other faces than were sent.")
        conf = f.get("confidence")
        conf = float(conf) if isinstance(conf, (int, float)) else None
        votes = f.get("votes") if isinstance(f.get("votes"), dict) else {}
        if failed:
            out.append(FeatureResult(f["id"], faces, None, None, {}, f, f["error"]))
            continue
        # the report flags votes below the model's abstain threshold: the workbench shows those grey
        label = "uncertain" if f.get("uncertain") is True else f["label"].strip().lower()
        out.append(FeatureResult(f["id"], faces, label, conf, votes, f))
    missing = set(want) - {r.id for r in out}
    if missing:
        raise runner.FFCRunError(f"the ffc report has no result for {', '.join(sorted(missing))}.")
    return out


def _workdir(prefix: str) -> str:
    return tempfile.mkdtemp(prefix=prefix)


def classify_shape(shape, groups: list[list[int]], model: str | None = None, out_step: str | None = None,
                   run=None, timeout: float = 900, keep_dir: str | None = None) -> ClassifyResult:
    """Classify ``groups`` (lists of 1-based face numbers of ``shape``) with ``ffc classify``.

    ``run(args, timeout)`` defaults to :func:`runner.run`. The temporary folder is removed afterwards
    unless ``keep_dir`` names a folder to work in.
    """
    run = run or runner.run
    work = keep_dir or _workdir("ffc-classify-")
    try:
        os.makedirs(work, exist_ok=True)
        if out_step:
            # Workaround: ffc 0.1.0 fails to write the labelled STEP ("FaceN is not a sub-shape of the
            # part") when the root shape has a location, which every Part::Feature shape has. A
            # compound holding the shape has no location and the same faces in the same order.
            import Part

            wrapped = Part.makeCompound([shape])
            if len(wrapped.Faces) != len(shape.Faces):
                raise runner.FFCRunError("internal error: wrapping the shape changed its faces")
            shape = wrapped
        part = export_brep(shape, os.path.join(work, "part.brep"))
        fmap = feature_map("part.brep", groups)
        map_path = os.path.join(work, "part.features.json")
        write_json(map_path, fmap)
        report_path = os.path.join(work, "report.json")
        args = ["classify", part, "--features", map_path, "--report", report_path]
        if out_step:
            args += ["--out", out_step]
        if model:
            args += ["--model", model]
        res = run(args, timeout)
        report = runner.load_json(report_path, "report")
        feats = parse_report(report, fmap)
        if out_step and not os.path.isfile(out_step):
            raise runner.FFCRunError(f"ffc reported success but wrote no labelled STEP ({out_step}).")
        return ClassifyResult(feats, report, report_path, res.elapsed_s, out_step)
    finally:
        if keep_dir is None:
            shutil.rmtree(work, ignore_errors=True)


def extract_shape(shape, run=None, timeout: float = 900, keep_dir: str | None = None) -> list[list[int]]:
    """The feature groups ``ffc extract`` proposes for ``shape``: lists of 1-based face numbers.

    The map is checked: ``ffc-features/1``, every face a ``FaceN`` of the shape, no face twice. An empty
    list is a valid answer (a part without protrusions).
    """
    run = run or runner.run
    work = keep_dir or _workdir("ffc-extract-")
    try:
        os.makedirs(work, exist_ok=True)
        part = export_brep(shape, os.path.join(work, "part.brep"))
        out = os.path.join(work, "part.features.json")
        run(["extract", part, "--out", out], timeout)
        data = runner.load_json(out, "feature map")
        if not isinstance(data, dict) or data.get("format") != FEATURES_FORMAT or not isinstance(
                data.get("features"), list):
            raise runner.FFCRunError(f"ffc extract wrote no {FEATURES_FORMAT} feature map.")
        n_faces = len(shape.Faces)
        groups, seen = [], set()
        for f in data["features"]:
            faces = [_face_no(n) for n in (f.get("faces") or [])] if isinstance(f, dict) else []
            if not faces or any(n > n_faces or n in seen for n in faces):
                raise runner.FFCRunError(f"ffc extract proposed a bad face group: {f!r:.200}")
            seen.update(faces)
            groups.append(sorted(faces))
        return groups
    finally:
        if keep_dir is None:
            shutil.rmtree(work, ignore_errors=True)


def face_table(path: str, run=None, timeout: float = 120) -> list[dict]:
    """``ffc faces PATH --json`` parsed and checked."""
    run = run or runner.run
    res = run(["faces", str(path), "--json"], timeout)
    data = runner.parse_json_text(res.stdout, "face table")
    if not isinstance(data, list) or not all(isinstance(r, dict) and "name" in r for r in data):
        raise runner.FFCRunError("ffc faces --json did not print a list of faces.")
    return data


def train(dataset_dir: str, out_model: str, run=None, timeout: float = 3600) -> runner.RunResult:
    run = run or runner.run
    res = run(["train", str(dataset_dir), "--out", str(out_model)], timeout)
    if not os.path.isfile(out_model):
        raise runner.FFCRunError(f"ffc train reported success but wrote no model ({out_model}).")
    return res


def failure_lines(obj_label: str, result: ClassifyResult) -> list[str]:
    """One line per feature that ffc could not classify (its faces stay unlabelled and uncoloured)."""
    return [f"{obj_label}: {f.id} [{','.join(f'Face{n}' for n in f.faces)}] not classified: {f.error}"
            for f in result.features if f.label is None]


def summary_lines(obj_label: str, result: ClassifyResult) -> list[str]:
    lines = []
    for f in result.features:
        if f.label is None:
            continue
        conf = "n/a" if f.confidence is None else f"{f.confidence:.2f}"
        votes = ", ".join(f"{k} {float(v):.2f}" for k, v in sorted(f.votes.items()) if isinstance(v, (int, float)))
        faces = ",".join(f"Face{n}" for n in f.faces)
        lines.append(f"{obj_label}: {f.id} [{faces}] -> {f.label} (confidence {conf}"
                     + (f"; votes {votes}" if votes else "") + ")")
    return lines
