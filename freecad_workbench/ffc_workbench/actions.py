"""What the commands do, without GUI code (the headless tests call these same functions).

Each public function that changes the document runs inside one undo transaction
(:func:`transaction`): committed on success, aborted on any exception.
"""

from __future__ import annotations

import contextlib
import os

import FreeCAD

from ffc_workbench import found as F
from ffc_workbench import labels as L
from ffc_workbench import pipeline, prefs
from ffc_workbench.selection import connected_groups


def log(msg: str) -> None:
    FreeCAD.Console.PrintMessage(msg.rstrip("\n") + "\n")


def warn(msg: str) -> None:
    FreeCAD.Console.PrintWarning(msg.rstrip("\n") + "\n")


@contextlib.contextmanager
def transaction(doc, name: str):
    """One undo step; aborted (changes rolled back) when the body raises."""
    doc.openTransaction(name)
    try:
        yield
    except BaseException:
        doc.abortTransaction()
        raise
    else:
        doc.commitTransaction()


def model_in_use() -> str | None:
    """The ``--model`` to pass: env ``FFC_MODEL``, else the parameter ``ModelPath``, else None (the
    model bundled with ffc)."""
    m = os.environ.get("FFC_MODEL", "").strip() or prefs.model_setting()
    return m or None


def classify_object(obj, face_numbers, run=None, model: str | None = None, timeout: float | None = None):
    """Classify the connected sets of ``face_numbers`` on ``obj``; store labels, colour the faces.

    Returns ``(groups, ClassifyResult, report lines)``.
    """
    if not hasattr(obj, "Shape") or obj.Shape.isNull():
        raise ValueError(f"{obj.Label} has no shape")
    groups = connected_groups(obj.Shape, face_numbers)
    if not groups:
        raise ValueError("no faces selected")
    model = model if model is not None else model_in_use()
    result = pipeline.classify_shape(obj.Shape, groups, model=model, run=run,
                                     timeout=timeout or prefs.timeout_s("classify"))
    return groups, result, _store_result(obj, result)


def _store_result(obj, result) -> list[str]:
    """Store a classification's labels on ``obj``, colour them, log the summary; returns its lines.

    A feature ffc could not classify gets no label and keeps its colour; the report view lists it."""
    L.set_face_labels(obj, {n: f.label for f in result.features if f.label is not None for n in f.faces})
    failed = [n for f in result.features if f.label is None for n in f.faces]
    if failed:
        L.clear_face_labels(obj, failed)  # an earlier label of these faces is no longer the result
    check = L.check_labels(obj)
    L.apply_colours(obj, check.valid)
    lines = pipeline.summary_lines(obj.Label, result)
    for ln in lines:
        log("FFC: " + ln)
    for ln in pipeline.failure_lines(obj.Label, result):
        warn("FFC: " + ln)
    for p in check.problems:
        warn("FFC: " + p)
    return lines


def label_faces(obj, face_numbers, label: str) -> dict[int, str]:
    L.set_face_labels(obj, {int(n): label for n in face_numbers})
    check = L.check_labels(obj)
    L.apply_colours(obj, check.valid)
    for p in check.problems:
        warn("FFC: " + p)
    return check.valid


def clear_labels(obj, face_numbers=None) -> int:
    n = L.clear_face_labels(obj, face_numbers)
    check = L.check_labels(obj)
    if check.valid:
        L.apply_colours(obj, check.valid)
    else:
        L.reset_colours(obj)
    return n


def refresh_object(obj) -> L.LabelCheck:
    """Re-check stored labels against the current faces; colour the valid ones, report the rest."""
    check = L.check_labels(obj)
    if L.has_labels(obj):
        L.apply_colours(obj, check.valid)
    for p in check.problems:
        warn("FFC: " + p)
    moved = L.find_moved_faces(obj, check) if check.stale else {}
    for old, new in moved.items():
        warn(f"FFC: {obj.Label}: the face labelled Face{old} now looks like Face{new} "
             "(not applied; relabel it to confirm)")
    return check


def labelled_objects(doc) -> list:
    return [o for o in doc.Objects if hasattr(o, "Shape") and L.has_labels(o)]


def export_labeled_step(obj, out_path: str, run=None, model: str | None = None):
    """Write ``out_path``: the object's shape as STEP with face names/colours written by
    ``ffc classify --out`` for the features formed by its (valid) stored labels."""
    from ffc_workbench.export import labelled_features

    check = L.check_labels(obj)
    for p in check.problems:
        warn("FFC: " + p)
    if not check.valid:
        raise ValueError(f"{obj.Label} has no valid labels to write (classify or label faces first)")
    feats = labelled_features(obj, check.valid)
    groups = [g for _, g in feats]
    model = model if model is not None else model_in_use()
    out_path = os.path.abspath(out_path)
    result = pipeline.classify_shape(obj.Shape, groups, model=model, out_step=out_path, run=run,
                                     timeout=prefs.timeout_s("classify"))
    disagree = []
    by_id = {f.id: f for f in result.features}
    for i, (lab, g) in enumerate(feats):
        f = by_id[f"feature-{i + 1}"]
        if f.label is None:
            disagree.append(f"{f.id} [{','.join('Face%d' % n for n in g)}]: stored {lab}, not classified: {f.error}")
        elif f.label != lab:
            disagree.append(f"{f.id} [{','.join('Face%d' % n for n in g)}]: stored {lab}, classifier {f.label}")
    return result, disagree


def find_features(obj, run=None, timeout: float | None = None) -> list[list[int]]:
    """Run ``ffc extract`` on ``obj``; store the proposed groups (:mod:`.found`) and colour them for
    review (one neutral colour each, faces outlined). Returns the groups (possibly none)."""
    if not hasattr(obj, "Shape") or obj.Shape.isNull():
        raise ValueError(f"{obj.Label} has no shape")
    groups = pipeline.extract_shape(obj.Shape, run=run, timeout=timeout or prefs.timeout_s("extract"))
    F.store_found(obj, groups)
    F.apply_review_colours(obj, groups)
    if not groups:
        log(f"FFC: {obj.Label}: no protruding features found")
    for k, g in enumerate(groups, start=1):
        log(f"FFC: {obj.Label}: found feature {k}: {', '.join('Face%d' % n for n in g)}")
    return groups


def classify_found(obj, run=None, model: str | None = None, timeout: float | None = None):
    """Classify the stored proposed groups of ``obj`` (each one feature, as reviewed); store labels,
    colour by class. Returns ``(groups, ClassifyResult, report lines)``."""
    groups = F.stored_found(obj)
    if not groups:
        raise ValueError(f"{obj.Label} has no found features (FFC > Find features first)")
    model = model if model is not None else model_in_use()
    result = pipeline.classify_shape(obj.Shape, groups, model=model, run=run,
                                     timeout=timeout or prefs.timeout_s("classify"))
    return groups, result, _store_result(obj, result)
