"""Per-fold feature vectors, built by the shipped code: the codebook is learned from the fold's training PFHs only.

Vector kinds (paper section 3.3-3.4) are weightings of the shipped combined vector
(:func:`ffc_cad.learning.vectors.combined_vectors`): ``bof`` (word histogram only), ``th`` (thickness
histogram only), ``combined`` = ``[BoF | w_th·TH]`` (the paper's), ``combined+shape`` =
``[BoF | w_th·TH | w_sh·shape]`` (the shape block is :mod:`ffc_cad.descriptors.proportions`),
``combined+shape+casting`` = ``[BoF | w_th·TH | w_sh·shape | w_c·casting]`` (the casting-engineer block
is :mod:`ffc_cad.descriptors.casting`), ``shape`` alone; and a transform beyond the paper,
``combined-sqrt`` = ``[sqrt BoF | sqrt(w_th)·sqrt TH]`` (Euclidean distance of square-rooted histograms =
Hellinger distance).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Protocol, Sequence

import numpy as np

from ffc_cad.learning.bof import BagOfFeatures
from ffc_cad.learning.vectors import combined_vectors
from ffc_cad.params import Params

__all__ = [
    "VECTOR_KINDS",
    "BoFLike",
    "BoFFactory",
    "default_bof_factory",
    "single_init_bof_factory",
    "FoldVectors",
    "fold_bof_vectors",
    "kind_params",
    "shipped_kind",
    "vector_label",
    "vectors_of_kind",
]

VECTOR_KINDS: tuple[str, ...] = ("bof", "th", "combined", "combined-sqrt", "shape", "combined+shape",
                                 "combined+shape+casting")


class BoFLike(Protocol):
    """What the evaluation needs of :class:`ffc_cad.learning.bof.BagOfFeatures`."""

    def fit(self, descriptors: list[np.ndarray]) -> Any: ...

    def transform(self, descriptors: list[np.ndarray]) -> np.ndarray: ...

    def assign(self, q: np.ndarray) -> np.ndarray: ...


#: ``(n_words, params) -> unfitted codebook``
BoFFactory = Callable[[int, Params], BoFLike]


def default_bof_factory(n_words: int, params: Params) -> BoFLike:
    """The shipped classifier's codebook: ``BagOfFeatures(n_words, params.seed, params.codebook_n_init)``."""
    return BagOfFeatures(n_words=n_words, random_state=params.seed, n_init=params.codebook_n_init)


def single_init_bof_factory(n_words: int, params: Params) -> BoFLike:
    """Like :func:`default_bof_factory` with one k-means initialisation.

    The Figure-10 sweep fits 14 x 10 x 10 codebooks; a single k-means++ run each keeps it affordable.
    """
    return BagOfFeatures(n_words=n_words, random_state=params.seed, n_init=1)


@dataclass
class FoldVectors:
    """BoF vectors of one fold for one N_w.

    Attributes:
        n_words: N_w.
        train: (n_train, N_w) BoF vectors of the training features.
        test: (n_test, N_w) BoF vectors of the held-out features.
        codebook_ids: ids of the features whose PFHs the codebook was fitted on (the leakage proof).
        bof: the fitted codebook.
        seconds: ``codebook`` (fit), ``bof_train`` and ``bof_test`` (transform) wall times.
    """

    n_words: int
    train: np.ndarray
    test: np.ndarray
    codebook_ids: list[str]
    bof: BoFLike
    seconds: dict[str, float] = field(default_factory=dict)


def fold_bof_vectors(pfhs: Sequence[np.ndarray], ids: Sequence[str], train: np.ndarray, test: np.ndarray,
                     n_words: int, params: Params, bof_factory: BoFFactory | None = None) -> FoldVectors:
    """Fit a codebook on the training features' PFHs and encode both sides.

    Args:
        pfhs: one (k_i, N_pfh) PFH array per feature.
        ids: feature ids, parallel to ``pfhs``.
        train: training indices (the only PFHs the codebook sees).
        test: held-out indices.
        n_words: N_w.
        params: codebook seed and restarts.
        bof_factory: ``(n_words, params) -> codebook``; default :func:`default_bof_factory`.

    Returns:
        The fold's :class:`FoldVectors`.
    """
    factory = bof_factory or default_bof_factory
    bof = factory(int(n_words), params)
    train_pfh = [pfhs[i] for i in train]
    t0 = time.perf_counter()
    bof.fit(train_pfh)
    t1 = time.perf_counter()
    v_train = np.asarray(bof.transform(train_pfh), dtype=np.float64)
    t2 = time.perf_counter()
    v_test = np.asarray(bof.transform([pfhs[i] for i in test]), dtype=np.float64)
    t3 = time.perf_counter()
    return FoldVectors(int(n_words), v_train, v_test, [ids[i] for i in train], bof,
                       {"codebook": t1 - t0, "bof_train": t2 - t1, "bof_test": t3 - t2})


#: kind -> which blocks it keeps (BoF, TH, shape)
_BLOCKS = {"bof": (True, False, False), "th": (False, True, False), "combined": (True, True, False),
           "combined-sqrt": (True, True, False), "shape": (False, False, True), "combined+shape": (True, True, True),
           "combined+shape+casting": (True, True, True)}


def kind_params(kind: str, params: Params, n_words: int, th_weight: float, shape_weight: float) -> Params:
    """The parameters whose combined vector is the vector ``kind``.

    Args:
        kind: one of :data:`VECTOR_KINDS`.
        params: the base parameters (K_N, seeds, TH and shape settings).
        n_words: N_w.
        th_weight: weight of the TH block (in the kinds that have one).
        shape_weight: weight of the shape block (in the kinds that have one).

    Returns:
        ``params`` with N_w and the block weights of ``kind`` (weight 0: the block is left out); the
        casting block keeps ``params.casting_weight`` in ``combined+shape+casting`` only.

    Raises:
        ValueError: unknown kind.
    """
    if kind not in _BLOCKS:
        raise ValueError(f"unknown vector kind {kind!r} (expected one of {', '.join(VECTOR_KINDS)})")
    b, t, s = _BLOCKS[kind]
    if kind == "combined-sqrt":
        th_weight = math.sqrt(th_weight)
    return replace(params, n_words=int(n_words), bof_weight=1.0 if b else 0.0, th_weight=th_weight if t else 0.0,
                   shape_weight=shape_weight if s else 0.0,
                   casting_weight=params.casting_weight if kind == "combined+shape+casting" else 0.0)


def shipped_kind(params: Params) -> str:
    """The vector kind whose blocks ``params`` (a model's recipe) uses."""
    if params.casting_weight:
        return "combined+shape+casting"
    return "combined+shape" if params.shape_weight else "combined"


def vector_label(kind: str, vparams: Params) -> str:
    """``"[BoF | 1·TH | 2·shape]"`` style name of the vector that :func:`vectors_of_kind` builds."""
    sqrt = kind == "combined-sqrt"
    parts = [(vparams.bof_weight, "√BoF" if sqrt else "BoF"), (vparams.th_weight, "√TH" if sqrt else "TH"),
             (vparams.shape_weight, "shape"), (vparams.casting_weight, "casting")]
    return "[" + " | ".join(name if w == 1 else f"{w:g}·{name}" for w, name in parts if w) + "]"


def vectors_of_kind(kind: str, vparams: Params, bof: np.ndarray, th: np.ndarray,
                    shape: np.ndarray | None, casting: np.ndarray | None = None) -> np.ndarray:
    """The vectors of ``kind``: the shipped combined vector under ``vparams`` (see :func:`kind_params`).

    Args:
        kind: one of :data:`VECTOR_KINDS`.
        vparams: :func:`kind_params` of the kind.
        bof: (n, N_w) BoF vectors.
        th: (n, N_th) TH vectors, same rows.
        shape: (n, n_shape) orientation-and-proportion blocks (needed when ``vparams.shape_weight`` > 0).
        casting: (n, N_CASTING) casting-engineer blocks (needed when ``vparams.casting_weight`` > 0).

    Returns:
        (n, d) vectors.
    """
    if kind == "combined-sqrt":  # Hellinger embedding: Euclidean distance of sqrt-histograms
        bof, th = np.sqrt(np.clip(bof, 0.0, None)), np.sqrt(np.clip(th, 0.0, None))
    return combined_vectors(vparams, bof, th, shape, casting)
