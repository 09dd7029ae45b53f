"""Python API: classify features of a STEP/BREP file, a mesh file, or a build123d / cadquery shape.

Example::

    from build123d import Box, Cylinder, Pos
    import ffc_cad

    part = Box(80, 60, 10) + Pos(0, 0, 15) * Cylinder(8, 20)
    boss = [f for f in part.faces() if f.center().Z > 5.01]
    report = ffc_cad.classify(part, {"boss-1": boss})
    print(report.labels())          # {'boss-1': 'boss'}
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any, Callable

from ffc_cad.classes import colour_for, face_name_for
from ffc_cad.errors import InputError, ModelError
from ffc_cad.featuremap import Feature, FeatureMap, load_feature_map, parse_face_name
from ffc_cad.params import Params
from ffc_cad.report import ClassificationReport, FeatureResult

__all__ = ["classify", "train", "load_model", "default_model_path", "model_params", "model_summary", "mesh_part"]

PartLike = Any  # str | Path | CadPart | TopoDS_Shape | build123d Shape | cadquery Shape/Workplane
FeaturesLike = Any  # FeatureMap | str | Path | Mapping[str, faces] | Sequence[faces] | None


def default_model_path() -> Path:
    """The model trained on generated parts that ships inside the package."""
    return Path(str(resources.files("ffc_cad") / "data" / "default_model.npz"))


def load_model(path: str | Path | None = None):
    """Load a model file (default: the bundled one).

    Raises:
        ModelError: missing, damaged, foreign or other-version file.
    """
    from ffc_cad.learning.modelio import load_model as read_model_file

    p = Path(path) if path is not None else default_model_path()
    if path is None and not p.is_file():
        raise ModelError("the bundled model is missing; rebuild it with `make model`", p)
    return read_model_file(p)


def model_params(clf) -> Params:
    """The parameters a model was trained with (and is applied with)."""
    return clf.params_


def model_summary(clf, source: str | Path | None) -> dict[str, Any]:
    """What the report says about the model."""
    vecs = getattr(clf, "vectors_", None)
    return {
        "source": "bundled" if source is None else str(source),
        "classes": [str(c) for c in clf.classes_],
        "n_training_features": int(len(vecs)) if vecs is not None else None,
        "n_words": model_params(clf).n_words,
        "k_neighbors": model_params(clf).k_neighbors,
        "params": model_params(clf).to_dict(),
    }


def _as_part(part: PartLike):
    from ffc_cad.cad.reader import CadPart, load_part, part_from_object

    if isinstance(part, CadPart):
        return part
    if isinstance(part, (str, Path)):
        return load_part(part)
    return part_from_object(part)


def _face_numbers(part, faces: Any, fid: str) -> tuple[int, ...]:
    """Face references -> FaceN numbers: ints, ``"FaceN"`` strings or shape objects of the part."""
    if isinstance(faces, (str, int)) or hasattr(faces, "wrapped") or hasattr(faces, "IsSame"):
        faces = [faces]
    nums: list[int] = []
    for ref in faces:
        if isinstance(ref, bool):
            raise InputError(f"feature {fid!r}: bad face reference {ref!r}")
        if isinstance(ref, int):
            n = ref
        elif isinstance(ref, str):
            try:
                n = parse_face_name(ref)
            except ValueError as exc:
                raise InputError(f"feature {fid!r}: {exc}") from None
        else:
            shape = getattr(ref, "wrapped", ref)
            match = [i for i, f in enumerate(part.source_faces, start=1) if f.IsSame(shape)]
            if not match:
                raise InputError(f"feature {fid!r}: a face object is not a face of the part")
            n = match[0]
        if not 1 <= n <= part.n_faces:
            raise InputError(f"feature {fid!r} names Face{n}, but the part has only {part.n_faces} faces")
        nums.append(n)
    if not nums:
        raise InputError(f"feature {fid!r} is empty")
    return tuple(nums)


def _as_features(part, features: FeaturesLike) -> list[Feature]:
    if isinstance(features, str) and features == "auto":
        from ffc_cad.cad.extract import extract_features

        return extract_features(part)  # may be empty: a part without protrusions has nothing to classify
    if isinstance(features, FeatureMap):
        feats = list(features.features)
        features.validate_faces(part.n_faces)
        return feats
    if isinstance(features, (str, Path)):
        fmap = load_feature_map(features)
        fmap.validate_faces(part.n_faces)
        return list(fmap.features)
    if isinstance(features, Mapping):
        items = list(features.items())
    elif isinstance(features, Sequence):
        items = [(f"feature-{i}", fs) for i, fs in enumerate(features, start=1)]
    else:
        raise InputError("features must be a feature map, a {id: faces} mapping or a list of face lists")
    out: list[Feature] = []
    owner: dict[int, str] = {}
    for fid, faces in items:
        nums = _face_numbers(part, faces, str(fid))
        for n in nums:
            if n in owner:
                raise InputError(f"Face{n} is in two features: {owner[n]!r} and {fid!r}")
            owner[n] = str(fid)
        out.append(Feature(str(fid), nums))
    return out


def _results(described: list, clf) -> list[FeatureResult]:
    results = []
    below = model_params(clf).abstain_below
    for d in described:
        if d.error is not None:  # reported, not classified: label None
            results.append(FeatureResult(id=d.feature.id, faces=d.feature.face_names, label=None, confidence=0.0,
                                         votes={}, n_vertices=0, n_keypoints=0, edge_stats_mm={},
                                         timings_s=dict(d.timings), true_label=d.feature.label, error=d.error,
                                         mesh=dict(d.mesh_info)))
            continue
        t0 = time.perf_counter()
        vec = clf.transform([d.descriptor])
        t_bof = time.perf_counter() - t0
        t0 = time.perf_counter()
        votes = clf.votes_vectors(vec)[0]
        t_classify = time.perf_counter() - t0
        classes = [str(c) for c in clf.classes_]
        best = str(clf.decide(votes[None, :], vec)[0])
        timings = dict(d.timings, bof=t_bof, classify=t_classify)
        near = [{"id": str(clf.feature_ids_[i]), "label": str(clf.classes_[clf.labels_[i]])}
                for i in clf.neighbours(vec)[0]]
        results.append(
            FeatureResult(
                id=d.feature.id,
                faces=d.feature.face_names,
                label=best,
                confidence=float(votes[classes.index(best)]),
                votes={c: float(v) for c, v in zip(classes, votes)},
                n_vertices=d.n_vertices,
                n_keypoints=int(len(d.descriptor.keypoints)),
                edge_stats_mm=d.edge_stats,
                timings_s=timings,
                true_label=d.feature.label,
                mesh=dict(d.mesh_info),
                uncertain=float(votes[classes.index(best)]) < below,
                neighbours=near,
            )
        )
    return results


def classify(
    part: PartLike,
    features: FeaturesLike = None,
    *,
    model: str | Path | Any | None = None,
    out_step: str | Path | None = None,
) -> ClassificationReport:
    """Classify features of a part.

    Args:
        part: a STEP/BREP path, an STL/OBJ/PLY path (the whole mesh is one feature), a loaded ``CadPart``,
            or a build123d / cadquery / OCP shape.
        features: for B-rep parts: a feature map (object or JSON path), a ``{id: faces}`` mapping, a list
            of face lists, or ``"auto"`` (automatic extraction); faces as ``FaceN`` numbers, ``"FaceN"``
            names or face objects of ``part``.
            Ignored for mesh files.
        model: a model file path, a loaded ``FeatureClassifier``, or None for the bundled model.
        out_step: when given, also write a STEP whose classified faces carry names and colours.

    Returns:
        The report; ``report.labels()`` maps feature ids to classes. A feature that could not be meshed
        or described has label None and an ``error`` (``report.failed()`` lists them); the others are
        classified and, with ``out_step``, written as usual.

    Raises:
        InputError, ModelError, OutputError: bad part, features, model or output path.
    """
    from ffc_cad.pipeline import MESH_SUFFIXES, DescribedFeature, describe_features, describe_mesh

    if model is None or isinstance(model, (str, Path)):
        clf = load_model(model)
        source = None if model is None else model
    else:
        clf, source = model, "in-memory"
    params = model_params(clf)

    if isinstance(part, (str, Path)) and Path(part).suffix.lower() in MESH_SUFFIXES:
        if out_step is not None:
            raise InputError("a labeled STEP can only be written for STEP/BREP input", part)
        from ffc_cad.mesh.meshfile import load_mesh_file

        t0 = time.perf_counter()
        mesh = load_mesh_file(part, target_edge_mm=params.target_edge_mm)
        t_mesh = time.perf_counter() - t0
        desc, timings = describe_mesh(mesh, params, str(part))
        described = [DescribedFeature(Feature("mesh", ()), mesh, desc, {"tessellate": t_mesh, **timings})]
        return ClassificationReport(str(part), model_summary(clf, source), _results(described, clf))

    cad = _as_part(part)
    if features is None:
        raise InputError("no features given: name the faces of each feature (a feature map)", cad.path)
    feats = _as_features(cad, features)
    described = describe_features(cad.path or Path("<shape>"), feats, params, part=cad)
    report = ClassificationReport(
        str(cad.path) if cad.path else "<shape>", model_summary(clf, source), _results(described, clf),
        surface_model=cad.surface_model,
    )
    if out_step is not None:
        write_labels(cad, report, out_step)
        report.labeled_step = str(out_step)
    return report


def write_labels(cad, report: ClassificationReport, out_step: str | Path) -> None:
    """Write ``cad`` as STEP with each classified face named ``ffc:<label>:<id>`` and coloured by class."""
    from ffc_cad.cad.labels import write_labeled_step
    from ffc_cad.native import face_labels

    write_labeled_step(cad, face_labels(report), Path(out_step))


def train(
    dataset_dir: str | Path | Sequence[str | Path],
    *,
    params: Params | None = None,
    out: str | Path | None = None,
    progress: Callable[[int, int, str], None] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
):
    """Train a classifier on folders of ``PART.step`` + ``PART.features.json`` pairs.

    Several folders are pooled into one training set (e.g. generated parts and labelled real parts);
    the model's metadata lists each folder with its feature counts. With several folders, training
    feature ids are ``"<folder>/<part>#<feature>"`` so that the report's nearest training features
    say where they came from.

    Args:
        dataset_dir: the folder, or a sequence of folders.
        params: method parameters (default: the documented defaults).
        out: when given, save the model there (atomically).
        progress: called as ``progress(done, total, part)`` (per folder).
        workers: worker processes for description.
        scheduler: describe on this Dask cluster (default ``$FFC_DASK_SCHEDULER``; none = local).

    Returns:
        The fitted ``FeatureClassifier``.

    Raises:
        InputError: no folder, a folder given twice, a bad folder, map or part (every folder is
            described before anything is fitted or written), fewer than two classes.
    """
    from ffc_cad.learning.classifier import FeatureClassifier
    from ffc_cad.pipeline import describe_dataset

    params = params or Params()
    folders = [Path(dataset_dir)] if isinstance(dataset_dir, (str, Path)) else [Path(d) for d in dataset_dir]
    if not folders:
        raise InputError("training needs at least one dataset folder")
    seen: set[Path] = set()
    for d in folders:
        if d.resolve() in seen:
            raise InputError("dataset folder given twice", d)
        seen.add(d.resolve())
    descriptors: list[Any] = []
    labels: list[str] = []
    ids: list[str] = []
    skipped: list[list[str]] = []
    sources = []
    for d in folders:
        data = describe_dataset(d, params, progress=progress, workers=workers, scheduler=scheduler)
        prefix = f"{d.name}/" if len(folders) > 1 else ""
        descriptors += data.descriptors
        labels += data.labels
        ids += [prefix + i for i in data.ids]
        skipped += [[prefix + fid, why] for fid, why in data.skipped]
        sources.append({"folder": d.name, "n_features": len(data.labels),
                        "class_counts": {c: data.labels.count(c) for c in sorted(set(data.labels))}})
    if len(set(labels)) < 2:
        raise InputError("training needs at least two classes", folders[0] if len(folders) == 1 else None)
    clf = FeatureClassifier(params)
    counts = {c: labels.count(c) for c in sorted(set(labels))}
    clf.fit(
        descriptors,
        labels,
        feature_ids=ids,
        metadata={"dataset": " + ".join(s["folder"] for s in sources), "datasets": sources,
                  "class_counts": counts, "skipped": skipped},
    )
    if out is not None:
        from ffc_cad.learning.modelio import save_model

        save_model(clf, out)
    return clf


def mesh_part(
    part: PartLike,
    labels: Any,
    *,
    rules: str | Path | Any | None = None,
    out: str | Path,
    size_mm: float | None = None,
    volume: bool = False,
    check: bool = False,
):
    """The FE mesh of ``part`` that follows the meshing rules of its labelled features.

    Args:
        part: a STEP/BREP path, a ``CadPart`` or a build123d / cadquery / OCP shape.
        labels: a classification report (object or ``ffc-report/1`` path) or a labelled feature map.
        rules: a rules TOML path, a ``MeshRules``, or None for the bundled paper rules.
        out: the mesh file: ``.inp``, ``.msh`` or ``.vtu``.
        size_mm: global element size (None: the rules' ``[default] size_mm``).
        volume: tetrahedra instead of a surface mesh.
        check: measure every rule on the written file (``result.check``).

    Returns:
        a :class:`ffc_cad.cad.femesh.MeshResult`.

    Raises:
        InputError, OutputError: bad part, labels, rules or output path; a part gmsh cannot mesh.
    """
    from ffc_cad.cad.femesh import mesh_features
    from ffc_cad.cad.femesh.features import labels_from_object
    from ffc_cad.cad.femesh.rules import MeshRules, load_rules

    mesh_rules = rules if isinstance(rules, MeshRules) else load_rules(rules)
    cad = _as_part(part)
    feats = labels_from_object(labels, cad.n_faces)
    return mesh_features(cad, feats, mesh_rules.with_size(size_mm), Path(out), volume=volume, check=check)
