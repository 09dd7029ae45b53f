"""The evaluation's view of a described dataset: arrays per feature, independent of the pipeline types."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

__all__ = ["EvalData", "from_descriptors"]


@dataclass
class EvalData:
    """Descriptors of every labelled feature, computed once per parameter set and reused by all folds.

    Attributes:
        ids: feature ids (``"part_0001.step#boss-1"``).
        labels: true class per feature.
        pfh: (k_i, N_pfh) PFH descriptors per feature.
        th: (n, N_th) thickness histograms.
        keypoint_xyz: (k_i, 3) key point positions per feature.
        timings: per-feature descriptor timings (``keypoints``, ``pfh``, ``th`` seconds ...).
        shape: (n, n_shape) orientation-and-proportion blocks (:mod:`ffc_cad.descriptors.proportions`),
            or None when a descriptor has none.
        casting: (n, N_CASTING) casting-engineer blocks (:mod:`ffc_cad.descriptors.casting`), or None when
            a descriptor has none.
        descriptors: the original ``FeatureDescriptor`` objects (None when rebuilt from a cache).
        meshes: the feature meshes, when the pipeline kept them.
        extra: anything else worth reporting (dataset-level timings ...).
    """

    ids: list[str]
    labels: list[str]
    pfh: list[np.ndarray]
    th: np.ndarray
    keypoint_xyz: list[np.ndarray]
    timings: list[dict[str, float]]
    shape: np.ndarray | None = None
    casting: np.ndarray | None = None
    descriptors: list[Any] | None = None
    meshes: list[Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.ids)

    def with_th(self, th: np.ndarray) -> "EvalData":
        """A copy with other thickness histograms (a TH variant)."""
        return replace(self, th=np.asarray(th, dtype=np.float64))

    @property
    def n_keypoints(self) -> np.ndarray:
        return np.array([len(p) for p in self.pfh], dtype=np.int64)


def from_descriptors(descriptors: Sequence[Any], labels: Sequence[str], ids: Sequence[str],
                     meshes: Sequence[Any] | None = None, extra: dict[str, Any] | None = None) -> EvalData:
    """Build :class:`EvalData` from ``FeatureDescriptor``-like objects.

    Args:
        descriptors: objects with ``pfh``, ``th``, ``keypoint_xyz``, ``timings`` and (optionally) ``shape``.
        labels: one label per descriptor.
        ids: one id per descriptor.
        meshes: optional feature meshes.
        extra: optional dataset-level information.

    Returns:
        The evaluation data.

    Raises:
        ValueError: lengths differ.
    """
    if not (len(descriptors) == len(labels) == len(ids)):
        raise ValueError(f"descriptors ({len(descriptors)}), labels ({len(labels)}) and ids ({len(ids)}) differ in length")
    return EvalData(
        ids=[str(i) for i in ids],
        labels=[str(lab) for lab in labels],
        pfh=[np.asarray(d.pfh, dtype=np.float64) for d in descriptors],
        th=np.vstack([np.asarray(d.th, dtype=np.float64).ravel() for d in descriptors]) if len(descriptors) else np.zeros((0, 0)),
        keypoint_xyz=[np.asarray(getattr(d, "keypoint_xyz", np.zeros((0, 3))), dtype=np.float64) for d in descriptors],
        timings=[{k: float(v) for k, v in dict(getattr(d, "timings", {}) or {}).items()} for d in descriptors],
        shape=_stack_block(descriptors, "shape"),
        casting=_stack_block(descriptors, "casting"),
        descriptors=list(descriptors),
        meshes=None if meshes is None else list(meshes),
        extra=dict(extra or {}),
    )


def _stack_block(descriptors: Sequence[Any], name: str) -> np.ndarray | None:
    blocks = [getattr(d, name, None) for d in descriptors]
    if not blocks or any(b is None for b in blocks):
        return None
    return np.vstack([np.asarray(b, dtype=np.float64).ravel() for b in blocks])
