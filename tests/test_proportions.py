"""The orientation-and-proportion block: known cases and invariances (NumPy only)."""

from __future__ import annotations

import numpy as np
import pytest

from ffc_cad.descriptors.analytic import cylinder_shell, plane_grid
from functools import partial

from ffc_cad.descriptors import proportions
from ffc_cad.params import Params

# the method's settings come from Params only; tests bind its defaults
proportion_descriptor = partial(proportions.proportion_descriptor, n_orient=Params().orient_bins,
                                up_switch=Params().up_switch)


def _rotation(seed: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def _boss(radius: float = 8.0, height: float = 12.0):
    """A cylinder wall with a flat disc on top: its key-point-like samples."""
    v, _, n = cylinder_shell(radius, height, 0.5)
    v = v - [0, 0, v[:, 2].min()]
    keep = n[:, 2] > -0.5  # no bottom cap: a boss stands on its base
    g, _, gn = plane_grid(40, 40, spacing=0.5)
    g = g - g.mean(axis=0)
    disc = np.linalg.norm(g[:, :2], axis=1) < radius
    top = g[disc] + [0, 0, height]
    return np.vstack([v[keep], top]), np.vstack([n[keep], gn[disc]])


def test_flat_patch_faces_all_up():
    v, _, n = plane_grid(30, 10)
    d = proportion_descriptor(v, n)
    hist, ratios = d[:9], d[9:]
    assert hist[-1] == pytest.approx(1.0)  # n . m = 1 for every point
    assert ratios[0] == pytest.approx((1 / 3) / (1 + 1 / 3), abs=0.02)  # b / a of a 3:1 patch
    assert ratios[1] == pytest.approx(0.0, abs=1e-9)  # no height


def test_boss_has_top_and_wall_peaks():
    p, n = _boss()
    d = proportion_descriptor(p, n)
    hist = d[:9]
    assert hist[-1] > 0.15  # the top, n . m = 1
    assert hist[4] > 0.5  # the wall, n . m = 0, in the middle bin
    assert hist[0] == 0  # nothing faces down
    assert d[9] == pytest.approx(0.5, abs=0.02)  # round: b / a = 1 -> 0.5


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_invariant_to_rotation_translation_and_order(seed):
    p, n = _boss()
    ref = proportion_descriptor(p, n)
    r = _rotation(seed)
    perm = np.random.default_rng(seed).permutation(len(p))
    moved = proportion_descriptor((p @ r.T + [5.0, -20.0, 7.0])[perm], (n @ r.T)[perm])
    assert np.array_equal(moved[:9], ref[:9])  # the histogram exactly
    assert np.allclose(moved[9:], ref[9:], atol=1e-4)  # percentile spans to rounding


def test_bad_input():
    with pytest.raises(ValueError):
        proportion_descriptor(np.zeros((2, 3)), np.zeros((2, 3)))


@pytest.mark.parametrize("keep_deg", [240.0, 180.0])
def test_boss_merged_into_a_wall_keeps_top_and_wall_peaks_with_up_switch(keep_deg):
    """Only part of the wall is left where the boss merges into a wall: its normals no longer cancel;
    with ``up_switch`` 0.05 the top still faces up (n . m = 1) and the wall stands at n . m = 0."""
    p, n = _boss()
    ang = np.degrees(np.abs(np.arctan2(p[:, 1], p[:, 0])))
    keep = ang <= keep_deg / 2
    d = proportion_descriptor(p[keep], n[keep], up_switch=0.05)
    full = proportion_descriptor(p, n)
    if keep_deg <= 180.0:  # the default, the plain sum, leans to the open side
        assert abs(proportion_descriptor(p[keep], n[keep])[8] - full[8]) > 0.03
    assert d[8] == pytest.approx(full[8], abs=0.03)
    assert d[4] == pytest.approx(full[4], abs=0.03)
