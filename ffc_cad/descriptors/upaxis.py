"""The "up" of a feature from its surface normals (shared by the shape and casting blocks).

The plain sum of a protrusion's normals points up when its walls cancel out, which they do only when
the walls go all the way round. A boss merged into a wall or standing in a corner keeps part of its
outer cylinder (or two flat sides), a cored boss cut by a rib part of its bore: the walls that are
left pull the sum sideways, as much as the top does. On the real development set the sum leaned
38 degrees off the axis of a gearbox cover's boss and 77 degrees off a moulded box's corner screw
boss, which made walls count as tops, gave them a false draft and broke the roundness fit.

A cast or machined feature is made of faces that are parallel or at right angles to its axis (top,
walls, bore, the floor of a hole), so its up is a direction ``m`` at which ``E(m)``, the area mean of
``(n . m)^2 (1 - (n . m)^2)``, is about 0; such a direction is an eigenvector of the normals' second
moment ``sum w n n^T``. The plain sum is kept unless one of the three eigenvectors has an ``E`` lower
by ``switch`` (``Params.up_switch``, of at most 0.25; then that one, on the sum's side). A full
boss, a rib and a dome keep their sum: a rib's length axis has ``E`` = 0 too, but the sum's ``E`` is
higher only by what the rib's fillets add (a few hundredths); a dome's ``E`` is the same in every
direction, so the sum stays, not whichever basis ``eigh`` returns.

The shipped default is ``switch`` = 0.25, the plain sum: 0.05 mends the up of the bosses above, but a
model trained with it did no better in nested cross-validation on its training data grouped by part
and worse grouped by feature kind (``docs/evaluation/trial-up-switch``), so it is an option, not the
default.
"""

from __future__ import annotations

import numpy as np

__all__ = ["up_axis", "axis_misfit"]


def axis_misfit(normals: np.ndarray, weights: np.ndarray, m: np.ndarray) -> float:
    """``E(m)``: weighted mean of ``(n . m)^2 (1 - (n . m)^2)``, 0 when every normal is parallel or normal to m.

    Args:
        normals: (n, 3) float unit normals.
        weights: (n,) float non-negative weights, not all 0.
        m: (3,) float unit direction.

    Returns:
        a float in [0, 0.25].
    """
    c2 = np.square(np.asarray(normals, dtype=np.float64) @ np.asarray(m, dtype=np.float64))
    w = np.asarray(weights, dtype=np.float64)
    return float((w * c2 * (1.0 - c2)).sum() / w.sum())


def up_axis(normals: np.ndarray, weights: np.ndarray, *, switch: float, tiny: float) -> np.ndarray | None:
    """The feature's up from its normals, or None when the plain sum vanishes (a closed surface).

    Args:
        normals: (n, 3) float outward unit normals.
        weights: (n,) float non-negative weights (triangle areas, or ones for key points).
        switch: how much lower an eigenvector's ``E`` must be to replace the plain sum (0.25 or more:
            never).
        tiny: a plain sum shorter than this means there is no up (the caller's fallback applies).

    Returns:
        (3,) float unit vector, or None.
    """
    n = np.asarray(normals, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    nw = n * w[:, None]
    s = nw.sum(axis=0)
    norm = float(np.linalg.norm(s))
    if norm < tiny:
        return None
    best = s / norm
    if switch >= 0.25:  # E is at most 0.25: no direction can beat the sum by that much
        return best
    best_e = axis_misfit(n, w, best)
    _, vecs = np.linalg.eigh(nw.T @ n)
    for e in vecs.T:
        err = axis_misfit(n, w, e)
        if err < best_e - switch:
            best, best_e = (e if float(e @ s) >= 0 else -e), err
    return best
