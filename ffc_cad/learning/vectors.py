"""The combined feature vector, built in one place for training, classification and evaluation."""

from __future__ import annotations

import numpy as np

from ffc_cad.descriptors.casting import N_CASTING
from ffc_cad.descriptors.proportions import N_PROPORTIONS
from ffc_cad.params import Params

__all__ = ["BLOCKS", "block_layout", "combined_vectors", "vector_width"]

#: the blocks of the combined vector, in order
BLOCKS: tuple[str, ...] = ("BoF", "TH", "shape", "casting")


def combined_vectors(params: Params, bof: np.ndarray, th: np.ndarray, shape: np.ndarray | None = None,
                     casting: np.ndarray | None = None) -> np.ndarray:
    """``[bof_weight * BoF | th_weight * TH | shape_weight * SH | casting_weight * CE]``, the vector classified.

    A block whose weight is 0 is left out (so ``bof_weight`` 0 gives the TH-only vector and
    ``shape_weight`` 0 the paper's ``[BoF | TH]``).

    Args:
        params: the weights ``bof_weight``, ``th_weight``, ``shape_weight``.
        bof: (n, n_words) word histograms.
        th: (n, th_bins) thickness histograms.
        shape: (n, orient_bins + 3) orientation-and-proportion blocks; needed when ``shape_weight`` > 0.
        casting: (n, N_CASTING) casting-engineer blocks; needed when ``casting_weight`` > 0.

    Returns:
        (n, d) float64 combined vectors.

    Raises:
        ValueError: a block of weight > 0 is not given, or the blocks differ in rows.
    """
    parts = [(params.bof_weight, bof), (params.th_weight, th)]
    if params.shape_weight:
        if shape is None:
            raise ValueError("shape_weight is set: the shape block is needed")
        parts.append((params.shape_weight, shape))
    if params.casting_weight:
        if casting is None:
            raise ValueError("casting_weight is set: the casting-engineer block is needed")
        parts.append((params.casting_weight, casting))
    blocks = [w * np.asarray(b, np.float64) for w, b in parts if w]
    if len({len(b) for b in blocks}) != 1:
        raise ValueError("the vector blocks differ in their number of rows")
    return np.hstack(blocks)


def block_layout(params: Params) -> list[tuple[str, float, int]]:
    """(name, weight, columns) of every block of :data:`BLOCKS` under ``params``, weight 0 included."""
    return [("BoF", params.bof_weight, params.n_words), ("TH", params.th_weight, params.th_bins),
            ("shape", params.shape_weight, params.orient_bins + N_PROPORTIONS),
            ("casting", params.casting_weight, N_CASTING)]


def vector_width(params: Params) -> int:
    """Columns of :func:`combined_vectors` under ``params`` (blocks of weight 0 are left out)."""
    return sum(n for _, w, n in block_layout(params) if w)
