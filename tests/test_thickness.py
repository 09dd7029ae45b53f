"""Thickness histogram: eq. 3.3 weights, sign rules, the cylinder's 2R peak, invariances."""

from __future__ import annotations

import numpy as np
import pytest

from ffc_cad.descriptors.analytic import cylinder_shell, plane_grid, sphere
from ffc_cad.descriptors.keypoints import keypoint_options, sample_keypoints
from functools import partial

from ffc_cad.descriptors import thickness
from ffc_cad.params import Params, ThicknessSign

_P = Params()  # the method's settings come from Params only; tests bind its defaults
thickness_histogram = partial(thickness.thickness_histogram, bins=_P.th_bins, max_mm=_P.th_max_mm, sign=_P.th_sign)


def _bin(d: float, bins: int = 50, max_mm: float = 60.0) -> int:
    return int(d / max_mm * bins)


@pytest.mark.parametrize("radius", [5.0, 8.0])
def test_closed_cylinder_peaks_at_diameter(radius: float) -> None:
    v, t, n = cylinder_shell(radius, 3 * radius, 0.5)
    kp = sample_keypoints(v, max(50, len(v) // 100), **keypoint_options(Params(seed=0)))
    h = thickness_histogram(v[kp], n[kp], sign=ThicknessSign.MATERIAL)
    assert h.shape == (50,) and np.isclose(h.sum(), 1.0)
    assert abs(int(np.argmax(h)) - _bin(2 * radius)) <= 1


def test_single_pair_weight_and_bin() -> None:
    # two sheets facing away from each other 4 mm apart: a wall of thickness 4
    p = np.array([[0.0, 0, 0], [0, 0, 4.0]])
    nrm = np.array([[0.0, 0, -1], [0, 0, 1]])
    h = thickness_histogram(p, nrm, bins=10, max_mm=10.0)
    assert h.argmax() == 4 and np.isclose(h.sum(), 1.0)
    assert not thickness_histogram(p, nrm, sign="air").any()  # no air pair: all zeros
    assert np.array_equal(thickness_histogram(p, nrm, sign="both", bins=10, max_mm=10.0), h)
    air = thickness_histogram(p, -nrm, sign=ThicknessSign.AIR, bins=10, max_mm=10.0)
    assert air.argmax() == 4  # a 4 mm gap
    assert not thickness_histogram(p, nrm, bins=10, max_mm=3.0).any()  # longer than max_mm: dropped


def test_weights_follow_eq_3_3() -> None:
    # three points: pair weights |(t.n_a)(t.n_b)| / d^2 land in distinct bins
    p = np.array([[0.0, 0, 0], [0, 0, 2.0], [0, 0, 5.0]])
    nrm = np.array([[0.0, 0, -1], [0, 0.6, 0.8], [0, 0, 1]])
    h = thickness_histogram(p, nrm, bins=6, max_mm=6.0)
    raw = np.zeros(6)
    raw[2] += 1 * 0.8 / 4  # (0,1): t = +z
    raw[5] += 1 * 1 / 25  # (0,2)
    raw[3] += 0.8 * 1 / 9 * 0  # (1,2): t.n_1 = +0.8 > 0: not a material pair
    assert np.allclose(h, raw / raw.sum())


def test_plane_has_no_pairs() -> None:
    v, _, n = plane_grid(10, 10)
    assert not thickness_histogram(v, n).any()


def test_sphere_and_invariance() -> None:
    v, _, n = sphere(10.0, 0.5)
    kp = sample_keypoints(v, 120, **keypoint_options(Params(seed=2)))
    h = thickness_histogram(v[kp], n[kp])
    assert abs(int(np.argmax(h)) - _bin(20.0)) <= 1
    q, _ = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))
    h_pose = thickness_histogram(v[kp] @ q.T + 7.0, n[kp] @ q.T)
    perm = np.random.default_rng(1).permutation(len(kp))
    h_perm = thickness_histogram(v[kp][perm], n[kp][perm])
    assert np.allclose(h, h_pose, atol=1e-12) and np.allclose(h, h_perm, atol=1e-12)


def test_bad_shapes() -> None:
    with pytest.raises(ValueError):
        thickness_histogram(np.zeros((3, 3)), np.zeros((2, 3)))
    with pytest.raises(ValueError):
        thickness_histogram(np.zeros((3, 3)), np.zeros((3, 3)), bins=0)
