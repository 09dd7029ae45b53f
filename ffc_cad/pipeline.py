"""The pipeline: part + feature map -> dense meshes -> descriptors -> labels.

This module glues the stages; each stage lives in its own subpackage. Parts are read and tessellated
by the CAD adapter, descriptors are computed from the resulting NumPy meshes, and the classifier
works on descriptors only.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Sequence

from ffc_cad.errors import InputError
from ffc_cad.featuremap import Feature, FeatureMap, load_feature_map
from ffc_cad.mesh.surface import SurfaceMesh
from ffc_cad.params import Params

__all__ = [
    "MESH_SUFFIXES",
    "DescribedFeature",
    "DatasetDescriptors",
    "describe_mesh",
    "describe_part_features",
    "describe_dataset",
    "find_feature_maps",
]

MESH_SUFFIXES = (".stl", ".obj", ".ply")

Progress = Callable[[int, int, str], None]


@dataclass
class DescribedFeature:
    """One feature after tessellation and description.

    Attributes:
        feature: the feature as given in the map (for mesh input: id ``"mesh"``, no faces).
        mesh: its dense triangle mesh.
        descriptor: key points, PFHs and thickness histogram.
        timings: seconds per stage: ``tessellate``, ``keypoints``, ``pfh``, ``th``.
    """

    feature: Feature
    mesh: SurfaceMesh
    descriptor: object  # ffc_cad.descriptors.FeatureDescriptor
    timings: dict[str, float] = field(default_factory=dict)


def describe_mesh(mesh: SurfaceMesh, params: Params, where: str) -> tuple[object, dict[str, float]]:
    """Descriptors of one mesh; a mesh too small for key points becomes an ``InputError`` at ``where``."""
    from ffc_cad.descriptors import describe

    try:
        desc = describe(mesh, params)
    except ValueError as exc:
        raise InputError(str(exc), where) from None
    return desc, dict(getattr(desc, "timings", {}) or {})


def describe_part_features(
    part_path: Path, features: Sequence[Feature], params: Params, part: object | None = None
) -> list[DescribedFeature]:
    """Tessellate and describe each feature of a STEP/BREP part.

    Args:
        part_path: the part file (used for error messages and to load it when ``part`` is None).
        features: the features to describe; their face numbers must exist in the part.
        params: method parameters.
        part: an already loaded :class:`ffc_cad.cad.reader.CadPart`.

    Returns:
        One :class:`DescribedFeature` per feature, in order.

    Raises:
        InputError: unreadable part, unknown faces, a feature too small for key points.
    """
    from ffc_cad.cad.reader import load_part
    from ffc_cad.cad.tessellate import tessellate_faces

    if part is None:
        part = load_part(part_path)
    n_faces = part.n_faces
    out: list[DescribedFeature] = []
    for feat in features:
        bad = [n for n in feat.faces if n > n_faces]
        if bad:
            raise InputError(
                f"feature {feat.id!r} names Face{bad[0]}, but the part has only {n_faces} faces", part_path
            )
        t0 = time.perf_counter()
        mesh = tessellate_faces(part, list(feat.faces), target_edge_mm=params.target_edge_mm)
        t_tess = time.perf_counter() - t0
        desc, timings = describe_mesh(mesh, params, f"{part_path}: feature {feat.id!r}")
        out.append(DescribedFeature(feat, mesh, desc, {"tessellate": t_tess, **timings}))
    return out


def find_feature_maps(dataset_dir: Path) -> list[Path]:
    """The ``*.features.json`` files of a dataset folder, sorted by name."""
    d = Path(dataset_dir)
    if not d.is_dir():
        raise InputError("dataset folder not found", d)
    maps = sorted(d.glob("*.features.json"))
    if not maps:
        raise InputError("no *.features.json feature maps in the dataset folder", d)
    return maps


@dataclass
class DatasetDescriptors:
    """Descriptors of every labelled feature of a dataset folder.

    Attributes:
        descriptors: one FeatureDescriptor per feature.
        labels: the ground-truth label of each.
        ids: ``"<part file>#<feature id>"`` of each.
        n_vertices: mesh size of each.
        timings: per-feature stage timings (seconds).
        skipped: ``(id, reason)`` of features that could not be tessellated or described (left out).
    """

    descriptors: list[object]
    labels: list[str]
    ids: list[str]
    n_vertices: list[int]
    timings: list[dict[str, float]]
    skipped: list[tuple[str, str]] = field(default_factory=list)


def _describe_map(args: tuple[str, dict]) -> tuple[list[object], list[str], list[str], list[int], list[dict], list]:
    from ffc_cad.cad.reader import load_part

    map_path, params_dict = args
    params = Params.from_dict(params_dict)
    fmap = load_feature_map(map_path)
    unlabelled = [f.id for f in fmap.features if f.label is None]
    if unlabelled:
        raise InputError(f"feature {unlabelled[0]!r} has no label (training data must be labelled)", map_path)
    part = load_part(fmap.part_path())
    fmap.validate_faces(part.n_faces)  # a bad map is an error; only unmeshable features are skipped below
    described, skipped = [], []
    # one feature that cannot be meshed or is too small must not sink a whole training set: it is
    # left out, and reported
    for feat in fmap.features:
        try:
            described += describe_part_features(fmap.part_path(), [feat], params, part=part)
        except InputError as exc:
            skipped.append((f"{Path(fmap.part).name}#{feat.id}", str(exc)))
    return (
        [d.descriptor for d in described],
        [d.feature.label for d in described],  # type: ignore[misc]
        [f"{Path(fmap.part).name}#{d.feature.id}" for d in described],
        [d.mesh.n_vertices for d in described],
        [d.timings for d in described],
        skipped,
    )


def default_workers() -> int:
    """Worker processes for dataset description: ``FFC_WORKERS`` or the CPU count."""
    env = os.environ.get("FFC_WORKERS")
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            pass
    return max(1, os.cpu_count() or 1)


def describe_dataset(
    dataset_dir: str | Path,
    params: Params,
    progress: Progress | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
) -> DatasetDescriptors:
    """Tessellate and describe every labelled feature of a dataset folder.

    The folder holds ``PART.step`` + ``PART.features.json`` pairs. Parts are processed in parallel
    worker processes (each has its own gmsh); the result does not depend on the number of workers.

    Args:
        dataset_dir: the folder.
        params: method parameters.
        progress: called as ``progress(done, total, name)`` after each part.
        workers: worker processes (default :func:`default_workers`).
        scheduler: a Dask scheduler address to describe on a cluster (default ``$FFC_DASK_SCHEDULER``).

    Raises:
        InputError: no feature maps, an unlabelled feature, or any bad part or map.
    """
    from ffc_cad.batch.backends import make_backend

    maps = find_feature_maps(Path(dataset_dir))
    jobs = [(str(m), params.to_dict()) for m in maps]
    # local processes (inline for one worker), or a Dask cluster when scheduler / FFC_DASK_SCHEDULER is set
    backend = make_backend(min(workers or default_workers(), len(jobs)), scheduler, isolate=False)
    parts: list[tuple | None] = [None] * len(jobs)
    runs = backend.run(_describe_map, jobs)
    try:
        for n_done, outcome in enumerate(runs, start=1):
            if outcome.exception is not None:
                raise outcome.exception
            if not outcome.ok:
                raise InputError(outcome.error or "failed", maps[outcome.index])
            parts[outcome.index] = outcome.value
            if progress is not None:
                progress(n_done, len(jobs), maps[outcome.index].name)
    finally:
        runs.close()
        backend.close()
    result = DatasetDescriptors([], [], [], [], [])
    for d, lab, ids, nv, tm, sk in parts:  # type: ignore[misc]  # in map order: independent of the workers
        result.skipped += sk
        result.descriptors += d
        result.labels += lab
        result.ids += ids
        result.n_vertices += nv
        result.timings += tm
    return result


def iter_labelled(maps: Iterable[FeatureMap]) -> Iterable[tuple[FeatureMap, Feature]]:
    for fmap in maps:
        for feat in fmap.features:
            if feat.label is not None:
                yield fmap, feat
