"""Export labelled objects as a training set for ``ffc train``.

For every object with labels, the folder gets ``<name>.step`` and ``<name>.features.json``
(``ffc-features/1``, ``part`` relative to the JSON). A feature is a set of edge-connected faces with
the same label. Only labels that pass the renumbering guard are exported.

The STEP file is read back with FreeCAD after writing: when its faces come back in another order
(possible for compounds), the face numbers in the map are remapped by face signature, and a face that
cannot be matched unambiguously is reported and left out.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

from ffc_workbench import labels as L
from ffc_workbench.pipeline import feature_map, write_json
from ffc_workbench.selection import connected_groups


@dataclass
class ExportSummary:
    folder: str
    parts: list[str] = field(default_factory=list)
    n_features: int = 0
    counts: dict = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)


def safe_name(text: str) -> str:
    s = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(text)).strip("._")
    return s or "part"


def labelled_features(obj, valid: dict[int, str]) -> list[tuple[str, list[int]]]:
    """``[(label, faces)]``: connected groups of same-label faces, ordered by smallest face."""
    by_label: dict[str, list[int]] = {}
    for n, lab in valid.items():
        by_label.setdefault(lab, []).append(n)
    feats = []
    for lab, faces in by_label.items():
        for g in connected_groups(obj.Shape, faces):
            feats.append((lab, g))
    feats.sort(key=lambda t: t[1][0])
    return feats


def step_face_map(shape, step_path: str) -> tuple[dict[int, int], list[str]]:
    """``{face number in shape: face number in the STEP file as read back}``, and problems."""
    import Part

    back = Part.read(step_path)
    diag = L.shape_diagonal(shape)
    orig = [L.face_signature(f) for f in shape.Faces]
    new = [L.face_signature(f) for f in back.Faces]
    if len(orig) == len(new) and all(a.matches(b, diag) for a, b in zip(orig, new)):
        return {i + 1: i + 1 for i in range(len(orig))}, []
    mapping, problems = {}, []
    for i, sig in enumerate(orig):
        hits = [j + 1 for j, s in enumerate(new) if sig.matches(s, diag)]
        if len(hits) == 1:
            mapping[i + 1] = hits[0]
        else:
            problems.append(f"Face{i + 1}: {len(hits)} matching faces in {os.path.basename(step_path)}")
    return mapping, problems


def export_training_set(objects, folder: str) -> ExportSummary:
    os.makedirs(folder, exist_ok=True)
    summary = ExportSummary(folder=folder)
    used: set[str] = set()
    for obj in objects:
        if not hasattr(obj, "Shape") or not L.has_labels(obj):
            continue
        check = L.check_labels(obj)
        summary.problems.extend(check.problems)
        if not check.valid:
            continue
        name = safe_name(obj.Label)
        base, k = name, 2
        while name in used:
            name, k = f"{base}_{k}", k + 1
        used.add(name)
        step = os.path.join(folder, name + ".step")
        obj.Shape.exportStep(step)
        mapping, problems = step_face_map(obj.Shape, step)
        feats = []
        for lab, faces in labelled_features(obj, check.valid):
            mapped = [mapping[n] for n in faces if n in mapping]
            if len(mapped) != len(faces):
                summary.problems.append(f"{obj.Label}: a {lab} feature with {faces} lost faces on STEP "
                                        f"export and was left out ({'; '.join(problems[:3])})")
                continue
            feats.append((lab, sorted(mapped)))
        if not feats:
            os.remove(step)
            continue
        count: dict[str, int] = {}
        ids, labs, groups = [], [], []
        for lab, faces in feats:
            count[lab] = count.get(lab, 0) + 1
            ids.append(f"{lab}-{count[lab]}")
            labs.append(lab)
            groups.append(faces)
        write_json(os.path.join(folder, name + ".features.json"),
                   feature_map(name + ".step", groups, labs, ids))
        summary.parts.append(name)
        summary.n_features += len(feats)
        for lab, c in count.items():
            summary.counts[lab] = summary.counts.get(lab, 0) + c
    return summary
