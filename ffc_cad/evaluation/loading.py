"""Describe a dataset folder once per parameter set, keeping the meshes for re-description.

Meshes are kept so that the Figure-10 densities and the TH variants are recomputed from the same
tessellation (tessellation is done once per feature). Results are memoised in memory, keyed by the
folder and the parameters.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ffc_cad.errors import InputError
from ffc_cad.evaluation.data import EvalData
from ffc_cad.params import Params

__all__ = ["load_eval_data", "redescribe", "recompute_th", "mesh_areas", "clear_memo"]

_MEMO: dict[tuple[str, str], EvalData] = {}

Tick = Callable[[], None]


def _key(dataset_dir: Path, params: Params) -> tuple[str, str]:
    return str(Path(dataset_dir).resolve()), json.dumps(params.descriptor_dict(), sort_keys=True)


def clear_memo() -> None:
    """Forget every memoised description."""
    _MEMO.clear()


def load_eval_data(dataset_dir: str | Path, params: Params, tick: Tick | None = None,
                   cache_dir: str | Path | None = None, workers: int | None = None) -> EvalData:
    """Tessellate and describe every labelled feature of ``dataset_dir`` (memoised).

    Args:
        dataset_dir: folder of ``PART.step`` + ``PART.features.json`` pairs.
        params: method parameters.
        tick: called once per part.
        cache_dir: optional on-disk cache (see :mod:`ffc_cad.evaluation.cache`).
        workers: processes describing the parts not in the cache (default
            ffc_cad.workers.default_workers); the result does not depend on it.

    Returns:
        The :class:`EvalData`, with meshes; ``extra["sources"]`` holds each feature's file hash,
        ``extra["skipped"]`` the features that could not be described (e.g. too small for
        ``min_keypoints``): they are left out of the evaluation and listed in the report.

    Raises:
        InputError: missing or empty folder, unlabelled features, unreadable parts, face references
            the part does not have: the checks of ``ffc train``, whose loader
            (:func:`ffc_cad.pipeline.describe_labelled_maps`) this is.
    """
    from ffc_cad.evaluation.cache import cache_key, load_part_entry, save_part, source_hash
    from ffc_cad.featuremap import load_feature_map
    from ffc_cad.pipeline import find_feature_maps

    key = _key(Path(dataset_dir), params)
    if key in _MEMO:
        return _MEMO[key]
    maps = find_feature_maps(Path(dataset_dir))
    entries: list[dict[str, Any]] = []
    sources: list[str] = []
    skipped: list[dict[str, str]] = []
    fmaps = [load_feature_map(m) for m in maps]
    for m, fmap in zip(maps, fmaps):
        unlabelled = [f.id for f in fmap.features if f.label is None]
        if unlabelled:
            raise InputError(f"feature {unlabelled[0]!r} has no label (evaluation needs labelled data)", m)
    srcs = [source_hash(m, f.part_path()) if cache_dir is not None and f.part_path().is_file() else ""
            for m, f in zip(maps, fmaps)]
    cached_skipped: list[list[dict[str, str]]] = [[] for _ in maps]
    cached = [None if not src else load_part_entry(Path(cache_dir), cache_key(params, src), sk)  # type: ignore[arg-type]
              for src, sk in zip(srcs, cached_skipped)]
    fresh = _describe_maps([m for m, c in zip(maps, cached) if c is None], params, workers)
    for m, fmap, src, part_entries, sk in zip(maps, fmaps, srcs, cached, cached_skipped):
        if part_entries is not None:
            skipped += sk
        else:
            lp = fresh[m]
            labels = {f"{lp.part}#{f.id}": str(f.label) for f in fmap.features}
            part_skipped = [{"id": fid, "label": labels.get(fid, ""), "reason": why} for fid, why in lp.skipped]
            skipped += part_skipped
            part_entries = [{"id": fid, "label": str(d.feature.label), "descriptor": d.descriptor, "mesh": d.mesh,
                             "timings": {**dict(getattr(d.descriptor, "timings", {}) or {}), **d.timings}}
                            for fid, d in zip(lp.ids, lp.described)]
            if cache_dir is not None and src:
                save_part(Path(cache_dir), cache_key(params, src), part_entries, part_skipped)
        entries += part_entries
        sources += [src] * len(part_entries)
        if tick:
            tick()
    if not entries:
        raise InputError("dataset holds no labelled features", dataset_dir)
    data = _from_entries(entries)
    data.extra["sources"] = sources
    data.extra["skipped"] = skipped
    _MEMO[key] = data
    return data


def _describe_maps(maps: list[Path], params: Params, workers: int | None) -> dict[Path, Any]:
    """The training loader (:func:`ffc_cad.pipeline.describe_labelled_maps`) over ``maps``, meshes kept."""
    from ffc_cad.pipeline import describe_labelled_maps

    return dict(zip(maps, describe_labelled_maps(maps, params, workers=workers, keep_mesh=True)))


def _from_entries(entries: list[dict[str, Any]], meshes: list[Any] | None = None) -> EvalData:
    from ffc_cad.evaluation.data import from_descriptors

    data = from_descriptors([e["descriptor"] for e in entries], [e["label"] for e in entries],
                            [e["id"] for e in entries], meshes if meshes is not None else [e["mesh"] for e in entries])
    for i, e in enumerate(entries):
        data.timings[i] = {**data.timings[i], **{k: float(v) for k, v in e.get("timings", {}).items()}}
    return data


def redescribe(base: EvalData, params: Params, memo_key: tuple[str, str] | None = None,
               tick: Callable[[], None] | None = None, cache_dir: str | Path | None = None) -> EvalData:
    """Describe the meshes of ``base`` again with other parameters (e.g. another key point density).

    Args:
        base: data with meshes.
        params: the new parameters.
        memo_key: ``(folder, ...)`` to memoise under (optional).
        tick: called once per feature.
        cache_dir: optional on-disk cache (used when ``base.extra["sources"]`` is known).

    Returns:
        New :class:`EvalData` for the same features, in the same order.

    Raises:
        ValueError: ``base`` has no meshes.
        InputError: a feature is too small for the new key point density.
    """
    from ffc_cad.evaluation.cache import cache_key, load_part_entry, save_part
    from ffc_cad.pipeline import describe_mesh

    if base.meshes is None:
        raise ValueError("re-description needs the feature meshes")
    key = None if memo_key is None else (memo_key[0], json.dumps(params.descriptor_dict(), sort_keys=True))
    if key is not None and key in _MEMO:
        return _MEMO[key]
    sources = base.extra.get("sources") or [""] * len(base)
    entries: list[dict[str, Any]] = []
    i = 0
    while i < len(base):  # consecutive features of one part share a source hash
        j = i
        while j < len(base) and sources[j] == sources[i]:
            j += 1
        group = None
        if cache_dir is not None and sources[i]:
            group = load_part_entry(Path(cache_dir), cache_key(params, sources[i]))
            if group is not None and [g["id"] for g in group] != base.ids[i:j]:
                group = None
        if group is None:
            group = []
            for n in range(i, j):
                d, t = describe_mesh(base.meshes[n], params, f"feature {base.ids[n]!r}")
                group.append({"id": base.ids[n], "label": base.labels[n], "descriptor": d, "mesh": None, "timings": t})
                if tick:
                    tick()
            if cache_dir is not None and sources[i]:
                save_part(Path(cache_dir), cache_key(params, sources[i]), group)
        elif tick:
            for _ in group:
                tick()
        entries += group
        i = j
    out = _from_entries(entries, base.meshes)
    out.extra["sources"] = list(sources)
    if key is not None:
        _MEMO[key] = out
    return out


def recompute_th(base: EvalData, params: Params) -> np.ndarray:
    """Thickness histograms of the same key points under other TH parameters (sign rule, range).

    Uses ``ffc_cad.descriptors.thickness_histogram`` on each feature's mesh and key points, so the
    key points and PFHs are not recomputed.

    Args:
        base: data with meshes and descriptors (key point indices).
        params: parameters carrying ``th_sign``, ``th_max_mm``, ``th_bins``.

    Returns:
        (n, N_th) matrix.

    Raises:
        ValueError: no meshes or descriptors.
    """
    from ffc_cad.descriptors import thickness_histogram

    if base.meshes is None or base.descriptors is None:
        raise ValueError("TH variants need the feature meshes and key points")
    rows = []
    for mesh, d in zip(base.meshes, base.descriptors):
        kp = np.asarray(d.keypoints, dtype=np.int64)
        rows.append(np.asarray(thickness_histogram(mesh.vertices[kp], mesh.normals[kp], bins=params.th_bins,
                                                  max_mm=params.th_max_mm, sign=params.th_sign), dtype=np.float64).ravel())
    return np.vstack(rows)


def mesh_areas(data: EvalData) -> np.ndarray | None:
    """(n,) surface area of each feature mesh in mm^2, or None without meshes."""
    if data.meshes is None:
        return None
    out = []
    for m in data.meshes:
        v, t = np.asarray(m.vertices, float), np.asarray(m.triangles, np.int64)
        out.append(0.5 * np.linalg.norm(np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]), axis=1).sum())
    return np.asarray(out)
