"""Features of a part meshed and described in parallel worker processes, with fallbacks.

The parent process validates the features, writes each feature's faces as a small BREP compound and
sizes its mesh (:func:`ffc_cad.mesh.sizing.edge_length_for`: the target edge, longer for large
features). Each worker reads a compound, meshes it along :data:`ffc_cad.cad.tessellate.MESH_CHAIN`
(gmsh Frontal-Delaunay, gmsh Delaunay, gmsh per face, OCCT BRepMesh) within a CPU-time budget per
feature (:func:`ffc_cad.workers.job_budget_s`), and computes the descriptors. A feature that no
strategy meshes, or whose mesh is too small for key points, comes back with an ``error`` and no
descriptor; the other features are unaffected.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ffc_cad.featuremap import Feature
from ffc_cad.params import Params
from ffc_cad.workers import FinalError, JobOutcome, run_with_fallbacks

__all__ = ["FeatureJob", "FeatureResultData", "feature_jobs", "run_feature_job", "run_feature_jobs",
           "import_worker_modules"]


@dataclass(frozen=True)
class FeatureJob:
    """One feature for a worker (picklable).

    Attributes:
        brep: the file of the feature's faces (:func:`ffc_cad.cad.tessellate.write_faces_brep`).
        numbers: their ``FaceN``, sorted, in the file's order.
        area_mm2: the faces' total area.
        edge_mm: the mesh edge length for it.
        params: ``Params.to_dict()``.
        where: ``"<part>: feature '<id>'"``, for messages.
        keep_mesh: return the mesh (False: only its size, for training sets).
    """

    brep: str
    numbers: tuple[int, ...]
    area_mm2: float
    edge_mm: float
    params: dict
    where: str
    keep_mesh: bool = True


@dataclass
class FeatureResultData:
    """What a worker returns for a feature.

    Attributes:
        mesh: the :class:`ffc_cad.mesh.surface.SurfaceMesh` (None unless ``keep_mesh``).
        n_vertices: its vertex count.
        edge_stats: its edge statistics (mm).
        descriptor: the :class:`ffc_cad.descriptors.FeatureDescriptor`.
        timings: seconds per stage (``tessellate``, ``keypoints``, ``pfh``, ``th``, ``shape``).
    """

    mesh: Any
    n_vertices: int
    edge_stats: dict[str, float]
    descriptor: Any
    timings: dict[str, float]


def import_worker_modules() -> None:
    """Worker initializer: the heavy imports, done while the parent reads the part."""
    import ffc_cad.cad.tessellate  # noqa: F401
    import ffc_cad.descriptors  # noqa: F401


def run_feature_job(job: FeatureJob, strategy: Any) -> FeatureResultData:
    """Mesh (one :class:`ffc_cad.cad.tessellate.MeshStrategy`) and describe one feature, in a worker.

    Raises:
        InputError: the strategy could not mesh it (the chain falls back).
        FinalError: the mesh is too small for key points (no strategy changes that).
    """
    from ffc_cad.cad.tessellate import mesh_brep
    from ffc_cad.descriptors import describe

    params = Params.from_dict(job.params)
    t0 = time.perf_counter()
    mesh = mesh_brep(Path(job.brep), list(job.numbers), job.edge_mm, strategy, job.where)
    t_tess = time.perf_counter() - t0
    try:
        desc = describe(mesh, params)
    except ValueError as exc:
        raise FinalError(f"{job.where}: {exc}") from None
    timings = {"tessellate": t_tess, **dict(desc.timings)}
    return FeatureResultData(mesh if job.keep_mesh else None, mesh.n_vertices, mesh.edge_stats(), desc, timings)


def feature_jobs(part: Any, features: Sequence[Feature], params: Params, folder: Path, where: str,
                 keep_mesh: bool = True, prefix: str = "") -> list[FeatureJob]:
    """Write each feature's faces into ``folder`` and size its mesh.

    Args:
        part: the :class:`ffc_cad.cad.reader.CadPart` (its face numbers already validated).
        features: its features.
        params: uses ``target_edge_mm`` and ``max_vertices``.
        folder: where the BREP files go (the caller removes it).
        where: the part's name for messages.
        keep_mesh: see :class:`FeatureJob`.
        prefix: of the BREP file names (several parts in one folder).
    """
    from ffc_cad.cad.tessellate import check_target, face_area, write_faces_brep
    from ffc_cad.mesh.sizing import edge_length_for

    check_target(params.target_edge_mm, where)
    jobs = []
    for i, feat in enumerate(features):
        numbers = tuple(sorted({int(n) for n in feat.faces}))
        faces = [part.face(n) for n in numbers]
        area = float(sum(face_area(f) for f in faces))
        brep = write_faces_brep(faces, Path(folder) / f"{prefix}feature{i}.brep")
        jobs.append(FeatureJob(str(brep), numbers, area, edge_length_for(area, params), params.to_dict(),
                               f"{where}: feature {feat.id!r}", keep_mesh))
    return jobs


def run_feature_jobs(pool: Any, jobs: Sequence[FeatureJob],
                     on_done: Callable[[int, JobOutcome], None] | None = None) -> list[JobOutcome]:
    """Run :func:`run_feature_job` for every job along the meshing chain (see the module docstring)."""
    from ffc_cad.cad.tessellate import MESH_CHAIN

    return run_with_fallbacks(pool, run_feature_job, jobs, [s.value for s in MESH_CHAIN], on_done=on_done)


def temporary_folder() -> tempfile.TemporaryDirectory:
    """A folder for the BREP files of a run."""
    return tempfile.TemporaryDirectory(prefix="ffc-features-")
