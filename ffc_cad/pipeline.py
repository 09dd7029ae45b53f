"""The pipeline: part + feature map -> dense meshes -> descriptors -> labels.

This module glues the stages; each stage lives in its own subpackage. Parts are read and tessellated
by the CAD adapter, descriptors are computed from the resulting NumPy meshes, and the classifier
works on descriptors only.
"""

from __future__ import annotations

import time
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

from ffc_cad.errors import InputError
from ffc_cad.featuremap import Feature, load_feature_map
from ffc_cad.mesh.surface import SurfaceMesh
from ffc_cad.params import Params
from ffc_cad.workers import default_workers, shared_pool, worker_pool

__all__ = [
    "MESH_SUFFIXES",
    "DescribedFeature",
    "DatasetDescriptors",
    "describe_mesh",
    "describe_part_features",
    "describe_features",
    "describe_dataset",
    "LabelledPart",
    "describe_labelled_maps",
    "find_feature_maps",
]

MESH_SUFFIXES = (".stl", ".obj", ".ply")

Progress = Callable[[int, int, str], None]


@dataclass
class DescribedFeature:
    """One feature after tessellation and description (or the reason it could not be described).

    Attributes:
        feature: the feature as given in the map (for mesh input: id ``"mesh"``, no faces).
        mesh: its dense triangle mesh (None when failed, or when not kept for a training set).
        descriptor: key points, PFHs and thickness histogram (None when failed).
        timings: seconds per stage: ``tessellate``, ``keypoints``, ``pfh``, ``th``.
        error: why the feature could not be meshed or described (None: it was).
        n_vertices: the mesh's vertex count.
        edge_stats: the mesh's edge statistics (mm).
        mesh_info: ``strategy`` (the meshing that worked), ``edge_mm`` (the size asked for),
            ``area_mm2`` and ``failed`` (``[strategy, reason]`` of strategies that did not work).
    """

    feature: Feature
    mesh: SurfaceMesh | None
    descriptor: object | None  # ffc_cad.descriptors.FeatureDescriptor
    timings: dict[str, float] = field(default_factory=dict)
    error: str | None = None
    n_vertices: int = 0
    edge_stats: dict[str, float] = field(default_factory=dict)
    mesh_info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.mesh is not None and not self.n_vertices:
            self.n_vertices = self.mesh.n_vertices
            self.edge_stats = self.mesh.edge_stats()


def describe_mesh(mesh: SurfaceMesh, params: Params, where: str) -> tuple[object, dict[str, float]]:
    """Descriptors of one mesh; a mesh too small for key points becomes an ``InputError`` at ``where``."""
    from ffc_cad.descriptors import describe

    try:
        desc = describe(mesh, params)
    except ValueError as exc:
        raise InputError(str(exc), where) from None
    return desc, dict(getattr(desc, "timings", {}) or {})


def describe_part_features(
    part_path: Path, features: Sequence[Feature], params: Params, part: object | None = None,
    workers: int | None = None,
) -> list[DescribedFeature]:
    """Tessellate and describe each feature of a STEP/BREP part; any failed feature is an error.

    Like :func:`describe_features`, but the first feature that could not be described raises.

    Raises:
        InputError: unreadable part, unknown faces, a feature that cannot be meshed or is too small
            for key points.
    """
    out = describe_features(part_path, features, params, part=part, workers=workers)
    for d in out:
        if d.error is not None:
            raise InputError(d.error)
    return out


def describe_features(
    part_path: Path,
    features: Sequence[Feature],
    params: Params,
    part: object | None = None,
    workers: int | None = None,
    pool: object | None = None,
    keep_mesh: bool = True,
) -> list[DescribedFeature]:
    """Tessellate and describe the features of a STEP/BREP part, in parallel worker processes.

    Each feature is meshed along the fallback chain within its CPU-time budget
    (:mod:`ffc_cad.featurejobs`); one that still fails comes back with ``error`` set, and the others
    are described as usual.

    Args:
        part_path: the part file (used for error messages and to load it when ``part`` is None).
        features: the features to describe; their face numbers must exist in the part.
        params: method parameters.
        part: an already loaded :class:`ffc_cad.cad.reader.CadPart`.
        workers: worker processes (default: ``FFC_WORKERS`` or the CPU count), kept for the next call
            (:func:`ffc_cad.workers.shared_pool`).
        pool: a running :func:`ffc_cad.workers.worker_pool` to use instead.
        keep_mesh: keep each feature's mesh in the result.

    Returns:
        One :class:`DescribedFeature` per feature, in order.

    Raises:
        InputError: unreadable part or unknown faces (nothing is meshed then).
    """
    from ffc_cad.cad.reader import load_part
    from ffc_cad.featurejobs import import_worker_modules, run_feature_jobs, temporary_folder

    if not features:
        return []
    with ExitStack() as stack:
        if pool is None:  # start (or reuse) the workers first: they import while the part is read
            pool = stack.enter_context(shared_pool(workers or default_workers(), initializer=import_worker_modules))
        if part is None:
            part = load_part(part_path)
        folder = Path(stack.enter_context(temporary_folder()))
        jobs = _prepare(part_path, part, features, params, folder, "", keep_mesh)
        outcomes = run_feature_jobs(pool, jobs)
    return _described(features, jobs, outcomes)


def _prepare(part_path: Path, part: object, features: Sequence[Feature], params: Params, folder: Path,
             prefix: str, keep_mesh: bool) -> list:
    """Check the features' faces against the part and write their jobs (see :mod:`ffc_cad.featurejobs`)."""
    from ffc_cad.featurejobs import feature_jobs

    n_faces = part.n_faces  # type: ignore[attr-defined]
    for feat in features:
        bad = [n for n in feat.faces if n > n_faces]
        if bad:
            raise InputError(
                f"feature {feat.id!r} names Face{bad[0]}, but the part has only {n_faces} faces", part_path
            )
    return feature_jobs(part, features, params, folder, str(part_path), keep_mesh=keep_mesh, prefix=prefix)


def _described(features: Sequence[Feature], jobs: Sequence, outcomes: Sequence) -> list[DescribedFeature]:
    out = []
    for feat, job, res in zip(features, jobs, outcomes):
        info = {"strategy": res.attempt, "edge_mm": job.edge_mm, "area_mm2": job.area_mm2,
                "failed": [list(f) for f in res.failures]}
        if res.ok:
            v = res.value
            out.append(DescribedFeature(feat, v.mesh, v.descriptor, v.timings, None, v.n_vertices,
                                        v.edge_stats, info))
        else:
            out.append(DescribedFeature(feat, None, None, {"tessellate": res.seconds}, res.error, mesh_info=info))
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


@dataclass
class LabelledPart:
    """The described features of one labelled feature map.

    Attributes:
        part: the part's file name (ids are ``"<part>#<feature id>"``).
        described: the features that could be described, in map order.
        skipped: ``(id, reason)`` of the features left out (cannot be meshed, too small).
    """

    part: str
    described: list[DescribedFeature]
    skipped: list[tuple[str, str]]

    @property
    def ids(self) -> list[str]:
        return [f"{self.part}#{d.feature.id}" for d in self.described]


def _load_training_map(map_path: Path) -> tuple[object, object]:
    from ffc_cad.cad.reader import load_part

    fmap = load_feature_map(map_path)
    unlabelled = [f.id for f in fmap.features if f.label is None]
    if unlabelled:
        raise InputError(f"feature {unlabelled[0]!r} has no label (training data must be labelled)", map_path)
    part = load_part(fmap.part_path())
    fmap.validate_faces(part.n_faces)  # a bad map is an error; only unmeshable features are skipped below
    return fmap, part


def describe_labelled_maps(
    map_paths: Sequence[str | Path],
    params: Params,
    progress: Progress | None = None,
    workers: int | None = None,
    keep_mesh: bool = False,
) -> list[LabelledPart]:
    """Tessellate and describe every feature of labelled feature maps: the one training-data loader.

    Used by ``ffc train`` (:func:`describe_dataset`) and ``ffc evaluate``. Every map and part is read
    and checked first (a bad map, an unlabelled feature, an unknown or duplicate face is an error);
    then all features go through one pool of worker processes (each has its own gmsh), so no worker
    waits for the last feature of a part; the result does not depend on the number of workers. A
    feature that cannot be meshed or is too small is left out and reported, so that one such feature
    does not sink a set.

    Args:
        map_paths: the ``PART.features.json`` files.
        params: method parameters.
        progress: called as ``progress(done, total, name)`` after each part.
        workers: worker processes (default :func:`ffc_cad.workers.default_workers`).
        keep_mesh: keep each feature's mesh (evaluation plots need them; training does not).

    Returns:
        One :class:`LabelledPart` per map, in order.

    Raises:
        InputError: unreadable map or part, an unlabelled feature, a face reference the part does not have.
    """
    from ffc_cad.featurejobs import import_worker_modules, run_feature_jobs, temporary_folder

    maps = [Path(m) for m in map_paths]
    if not maps:
        return []
    with worker_pool(workers or default_workers(), initializer=import_worker_modules) as pool, \
            temporary_folder() as tmp:
        fmaps, jobs, owner = [], [], []
        for i, m in enumerate(maps):
            fmap, part = _load_training_map(m)
            fmaps.append(fmap)
            jobs += _prepare(fmap.part_path(), part, fmap.features, params, Path(tmp), f"p{i}-", keep_mesh)
            owner += [i] * len(fmap.features)
        left = [len(f.features) for f in fmaps]
        done = [0]

        def tick(j: int, _outcome: object) -> None:
            left[owner[j]] -= 1
            if left[owner[j]] == 0 and progress is not None:
                done[0] += 1
                progress(done[0], len(maps), maps[owner[j]].name)

        outcomes = run_feature_jobs(pool, jobs, on_done=tick)
    out, start = [], 0
    for fmap in fmaps:
        n = len(fmap.features)
        name = Path(fmap.part).name
        described, skipped = [], []
        for d in _described(fmap.features, jobs[start:start + n], outcomes[start:start + n]):
            if d.error is not None:
                skipped.append((f"{name}#{d.feature.id}", d.error))
            else:
                described.append(d)
        out.append(LabelledPart(name, described, skipped))
        start += n
    return out


def describe_dataset(
    dataset_dir: str | Path,
    params: Params,
    progress: Progress | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
) -> DatasetDescriptors:
    """Tessellate and describe every labelled feature of a dataset folder (:func:`describe_labelled_maps`).

    The folder holds ``PART.step`` + ``PART.features.json`` pairs.

    Args:
        dataset_dir: the folder.
        params: method parameters.
        progress: called as ``progress(done, total, name)`` after each part.
        workers: worker processes (default :func:`ffc_cad.workers.default_workers`).
        scheduler: a Dask scheduler address to describe on a cluster (default ``$FFC_DASK_SCHEDULER``);
            each cluster worker describes whole parts.

    Raises:
        InputError: no feature maps, an unlabelled feature, or any bad part or map.
    """
    from ffc_cad.batch.backends import scheduler_address

    maps = find_feature_maps(Path(dataset_dir))
    if scheduler_address(scheduler) is None:
        parts = describe_labelled_maps(maps, params, progress, workers)
    else:
        parts = _describe_on_cluster(maps, params, progress, scheduler)
    result = DatasetDescriptors([], [], [], [], [])
    for lp in parts:  # in map order: independent of the workers
        result.skipped += lp.skipped
        result.descriptors += [d.descriptor for d in lp.described]
        result.labels += [d.feature.label for d in lp.described]  # type: ignore[misc]
        result.ids += lp.ids
        result.n_vertices += [d.n_vertices for d in lp.described]
        result.timings += [d.timings for d in lp.described]
    return result


def _describe_one_map(job: tuple[str, dict]) -> LabelledPart:
    """A cluster task: one labelled map described by the worker (one feature process, no meshes kept)."""
    map_path, params_dict = job
    return describe_labelled_maps([map_path], Params.from_dict(params_dict), workers=1)[0]


def _describe_on_cluster(maps: Sequence[Path], params: Params, progress: Progress | None,
                         scheduler: str | None) -> list[LabelledPart]:
    """:func:`describe_labelled_maps` part by part on a Dask cluster (workers read the maps by path)."""
    from ffc_cad.batch.backends import make_backend

    jobs = [(str(m), params.to_dict()) for m in maps]
    backend = make_backend(len(jobs), scheduler, isolate=False)
    parts: list[LabelledPart | None] = [None] * len(jobs)
    runs = backend.run(_describe_one_map, jobs)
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
    return parts  # type: ignore[return-value]
