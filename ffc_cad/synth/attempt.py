"""One attempt at one generated part: draw, build, write the STEP and its feature map.

Used in-process by :func:`ffc_cad.synth.generate_dataset` and in the helper process
(:mod:`ffc_cad.synth.worker`), so that neither imports the other.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from ffc_cad.errors import OutputError
from ffc_cad.featuremap import make_feature_map, save_feature_map
from ffc_cad.fileio import atomic_output
from ffc_cad.synth.assemble import BuiltPart, build_part
from ffc_cad.synth.history import HistoryError
from ffc_cad.synth.labels import Envelope, check_labels
from ffc_cad.synth.stepio import match_faces, write_step
from ffc_cad.synth.types import Family, Label

__all__ = ["part_rng", "attempt_part", "write_part", "feature_envelopes", "label_problems", "feature_kinds", "feature_params"]


def part_rng(seed: int, index: int, attempt: int) -> np.random.Generator:
    """The generator of part ``index`` (0-based), rebuild ``attempt``: independent of every other part."""
    return np.random.default_rng(np.random.SeedSequence([int(seed) & 0xFFFFFFFF, int(seed) >> 32, index, attempt]))


def attempt_part(family: Family, seed: int, index: int, attempt: int, want: list[Label] | None, must_fit: bool,
             out: Path, stem: str) -> tuple[str, dict[str, object]]:
    """One build-and-write attempt.

    Returns:
        ("ok", info), ("missing", {}) when ``must_fit`` and a request did not fit, ("failed", {"error"})
        after a kernel failure (retry), or ("output-error", {"error"}) when the file cannot be written.
    """
    try:
        built = build_part(family, part_rng(seed, index, attempt), want)
    except HistoryError as exc:
        return "failed", {"error": str(exc)}
    if must_fit and built.params["missing"]:
        return "missing", {}
    try:
        got = write_part(built, out, stem)
    except ValueError as exc:
        return "failed", {"error": str(exc)}
    except OutputError as exc:
        return "output-error", {"error": str(exc)}
    problems = label_problems(built, out, stem)
    if problems:
        # a part whose written labels fail the independent check is never training data: redraw it
        for suffix in (".step", ".features.json"):
            (out / f"{stem}{suffix}").unlink(missing_ok=True)
        return "failed", {"error": f"label check: {problems[0]}"}
    return "ok", {"labels": got, "missing": list(built.params["missing"]), "kinds": feature_kinds(built),
                  "params": feature_params(built)}


def feature_envelopes(built: BuiltPart) -> dict[str, Envelope]:
    """Feature id (as in the map) -> its solid and base-fillet allowance, for :func:`check_labels`."""
    return {fid: Envelope(built.envelope(k),
                          built.scale * float(built.features[k - 1].spec.params.get("base_fillet", 0.0)))
            for fid, k in zip(feature_kinds(built), sorted(built.feature_faces()))}


def label_problems(built: BuiltPart, out: Path, stem: str) -> list[str]:
    """The written part and map checked against the features' solids (:func:`ffc_cad.synth.labels.check_labels`):
    every labelled face lies on its feature, no unlabelled face lies on one."""
    return check_labels(out / f"{stem}.step", out / f"{stem}.features.json", feature_envelopes(built))


def feature_kinds(built: BuiltPart) -> dict[str, str]:
    """Feature id (as in the map) -> kind, numbering features of each label in construction order."""
    seen: Counter[str] = Counter()
    out: dict[str, str] = {}
    for k in sorted(built.feature_faces()):
        spec = built.features[k - 1].spec
        seen[spec.label.value] += 1
        out[f"{spec.label.value}-{seen[spec.label.value]}"] = spec.kind.value
    return out


def feature_params(built: BuiltPart) -> dict[str, dict[str, object]]:
    """Feature id -> its sampled parameters (surface, sizes, draft, hole, fillets actually applied)."""
    seen: Counter[str] = Counter()
    out: dict[str, dict[str, object]] = {}
    for k in sorted(built.feature_faces()):
        pf = built.features[k - 1]
        seen[pf.spec.label.value] += 1
        # sizes are those drawn, before the part's scale factor
        clean: dict[str, object] = {"surface": pf.surface, "part_scale": round(float(built.scale), 4)}
        for key, v in pf.spec.params.items():
            if isinstance(v, (bool, np.bool_)):
                clean[key] = bool(v)
            elif isinstance(v, (int, np.integer)):
                clean[key] = int(v)
            elif isinstance(v, (float, np.floating)):
                clean[key] = round(float(v), 4)
            else:
                clean[key] = str(v)
        out[f"{pf.spec.label.value}-{seen[pf.spec.label.value]}"] = clean
    return out


def write_part(built: BuiltPart, out: Path, stem: str) -> dict[str, int]:
    step_path = out / f"{stem}.step"
    with atomic_output(step_path) as tmp:
        write_step(built.labelled.shape, tmp, stem)
        index, _ = match_faces(built.labelled.shape, tmp)
    owner = built.labelled.owner
    faces: dict[int, list[int]] = {}
    for face_no, mem_i in enumerate(index, start=1):
        k = owner[mem_i]
        if k:
            faces.setdefault(k, []).append(face_no)
    per_label: Counter[str] = Counter()
    triples = []
    for k in sorted(faces):
        label = built.features[k - 1].spec.label.value
        per_label[label] += 1
        triples.append((f"{label}-{per_label[label]}", sorted(faces[k]), label))
    save_feature_map(make_feature_map(step_path.name, triples), out / f"{stem}.features.json")
    return dict(per_label)
