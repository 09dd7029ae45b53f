"""The Figure-10 grid: accuracy over visual-word count N_w x key point sampling density."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from ffc_cad.errors import InputError
from ffc_cad.evaluation.crossval import Config, cross_validate
from ffc_cad.evaluation.data import EvalData
from ffc_cad.evaluation.folds import Fold
from ffc_cad.evaluation.vectors import BoFFactory
from ffc_cad.params import Params

__all__ = ["SWEEP_N_WORDS", "paper_densities", "SweepResult", "run_sweep"]

#: Figure 10's rows.
SWEEP_N_WORDS: tuple[int, ...] = tuple(range(2, 16))


def paper_densities(base_vertices_per_keypoint: int, steps: int = 10) -> list[int]:
    """Figure 10's columns: key point density ``i/steps`` of the densest, i = 1..steps.

    The density falls tenfold linearly, as in the paper's axis (1..10 x 0.0173 key points/mm^2),
    i.e. vertices per key point ``base * steps / i``: 1000, 500, 333, ..., 111, 100.

    Args:
        base_vertices_per_keypoint: N_v/N_f at the densest column.
        steps: number of columns.

    Returns:
        ``vertices_per_keypoint`` per column, sparsest first.
    """
    return [int(round(base_vertices_per_keypoint * steps / i)) for i in range(1, steps + 1)]


@dataclass
class SweepResult:
    """Accuracy grids (rows N_w, columns densities).

    Attributes:
        n_words: row values.
        vertices_per_keypoint: column values.
        relative_density: column density relative to the densest column.
        keypoints_per_mm2: measured mean key point density per column (None when areas are unknown).
        mean_keypoints: mean key points per feature per column.
        accuracy: kind (``bof``, ``combined``) -> (rows, cols) mean fold accuracy.
        accuracy_std: same layout, std over folds.
        errors: column (vertices per key point) -> why it could not be described (its cells are NaN).
    """

    n_words: list[int]
    vertices_per_keypoint: list[int]
    relative_density: list[float]
    keypoints_per_mm2: list[float | None]
    mean_keypoints: list[float]
    accuracy: dict[str, np.ndarray]
    accuracy_std: dict[str, np.ndarray]
    errors: dict[int, str] = field(default_factory=dict)

    def row_stats(self, kind: str) -> tuple[np.ndarray, np.ndarray]:
        """Per-row mean and std over the densities (Figure 10's last two columns)."""
        a = self.accuracy[kind]
        if np.isnan(a).all():
            return np.full(len(a), np.nan), np.full(len(a), np.nan)
        return np.nanmean(a, axis=1), np.nanstd(a, axis=1)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "n_words": self.n_words, "vertices_per_keypoint": self.vertices_per_keypoint,
            "relative_density": self.relative_density, "keypoints_per_mm2": self.keypoints_per_mm2,
            "mean_keypoints": self.mean_keypoints, "errors": {str(k): v for k, v in self.errors.items()}, "accuracy": {}, "fold_std": {}, "row_mean": {}, "row_std": {},
        }
        for kind, a in self.accuracy.items():
            m, s = self.row_stats(kind)
            out["accuracy"][kind] = a.tolist()
            out["fold_std"][kind] = self.accuracy_std[kind].tolist()
            out["row_mean"][kind] = m.tolist()
            out["row_std"][kind] = s.tolist()
        return out


def run_sweep(
    describe_at: Callable[[int], EvalData],
    folds: Sequence[Fold],
    *,
    densities: Sequence[int] | None = None,
    n_words: Sequence[int] = SWEEP_N_WORDS,
    kinds: Sequence[str] = ("bof", "combined"),
    classifier: str = "knn",
    params: Params,
    area_mm2: np.ndarray | None = None,
    bof_factory: BoFFactory | None = None,
    tick: Callable[[], None] | None = None,
) -> SweepResult:
    """Cross-validate every (N_w, density) cell on the same folds.

    Each density has its own key points and PFHs (``describe_at`` recomputes them); each fold of
    each cell learns its own codebook from its training features.

    Args:
        describe_at: ``vertices_per_keypoint -> EvalData`` (same features, same order).
        folds: the splits, shared by every cell.
        densities: ``vertices_per_keypoint`` per column; default :func:`paper_densities`.
        n_words: rows.
        kinds: vector kinds to grid (the paper grids ``bof`` only).
        classifier: classifier name (the paper's k-NN by default).
        params: K_N, seeds and the TH weight of the combined vector.
        area_mm2: (n,) feature areas, to report key points per mm^2.
        bof_factory: codebook factory.
        tick: called once per fold of each density.

    Returns:
        The :class:`SweepResult`.

    Raises:
        ValueError: a density's data does not list the same features.

    A column whose description raises :class:`InputError` is left NaN and its message recorded.
    """
    cols = list(densities) if densities is not None else paper_densities(params.vertices_per_keypoint)
    rows = [int(w) for w in n_words]
    acc = {k: np.zeros((len(rows), len(cols))) for k in kinds}
    std = {k: np.zeros((len(rows), len(cols))) for k in kinds}
    kp_mm2: list[float | None] = []
    mean_kp: list[float] = []
    ref_ids: list[str] | None = None
    errors: dict[int, str] = {}
    for j, vpk in enumerate(cols):
        try:
            data = describe_at(int(vpk))
        except InputError as exc:  # e.g. a feature too small for this density: an empty column
            errors[int(vpk)] = str(exc)
            for kind in kinds:
                acc[kind][:, j] = std[kind][:, j] = np.nan
            kp_mm2.append(None)
            mean_kp.append(float("nan"))
            continue
        if ref_ids is None:
            ref_ids = data.ids
        elif data.ids != ref_ids:
            raise ValueError(f"the features described at {vpk} vertices per key point differ from the first column's")
        nk = data.n_keypoints.astype(np.float64)
        mean_kp.append(float(nk.mean()))
        kp_mm2.append(float(np.mean(nk / area_mm2)) if area_mm2 is not None else None)
        configs = [Config(f"{kind}/Nw{w}", kind, classifier, w, params.th_weight, params.shape_weight, group="sweep")
                   for kind in kinds for w in rows]
        cv = cross_validate(data, folds, configs, params=params, bof_factory=bof_factory, tick=tick)
        for kind in kinds:
            for i, w in enumerate(rows):
                fa = cv.results[f"{kind}/Nw{w}"].fold_accuracies
                acc[kind][i, j], std[kind][i, j] = float(fa.mean()), float(fa.std())
    densest = min(cols)
    return SweepResult(rows, [int(c) for c in cols], [densest / c for c in cols], kp_mm2, mean_kp, acc, std, errors)
