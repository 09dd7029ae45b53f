"""The feature's up (:mod:`ffc_cad.descriptors.upaxis`): the plain normal sum, or a principal direction."""

from __future__ import annotations

import numpy as np
import pytest

from ffc_cad.descriptors.analytic import revolve, sphere
from ffc_cad.descriptors.upaxis import axis_misfit, up_axis
from ffc_cad.params import Params


def _triangle_normals(v: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    fn = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    area = 0.5 * np.linalg.norm(fn, axis=1)
    return fn / (2.0 * area[:, None]), area


def _half_boss(keep_deg: float):
    """Outer wall r = 10 and top disc of a boss 14 high, only the part within keep_deg / 2 of +x."""
    r = np.concatenate([np.full(29, 10.0), np.linspace(10.0, 0.0, 21)[1:]])
    z = np.concatenate([np.linspace(0.0, 14.0, 29), np.full(20, 14.0)])
    nrm = np.concatenate([np.tile([1.0, 0.0], (29, 1)), np.tile([0.0, 1.0], (20, 1))])
    v, t, _ = revolve(r, z, 0.5, nrm)
    ang = np.degrees(np.abs(np.arctan2(v[:, 1], v[:, 0])))
    keep = (ang <= keep_deg / 2) | (np.hypot(v[:, 0], v[:, 1]) < 1e-9)
    return _triangle_normals(v, t[keep[t].all(axis=1)])


def _plain(n, w):
    s = (n * w[:, None]).sum(axis=0)
    return s / np.linalg.norm(s)


@pytest.mark.parametrize("keep_deg", [240.0, 180.0, 120.0])
def test_a_boss_cut_by_a_wall_gets_its_axis_back(keep_deg):
    n, w = _half_boss(keep_deg)
    assert abs(_plain(n, w)[2]) < 0.8  # the sum leans towards the open side
    m = up_axis(n, w, switch=0.05, tiny=1e-9)
    np.testing.assert_allclose(m, [0.0, 0.0, 1.0], atol=1e-6)
    assert axis_misfit(n, w, m) < 1e-9


def test_the_default_is_the_plain_sum():
    assert Params().up_switch >= 0.25
    n, w = _half_boss(180.0)
    np.testing.assert_array_equal(up_axis(n, w, switch=Params().up_switch, tiny=1e-9), _plain(n, w))


def test_a_dome_keeps_its_sum_in_any_pose():
    v, t, _ = sphere(10.0)
    keep = v[:, 2] >= 0.0
    n, w = _triangle_normals(v, t[keep[t].all(axis=1)])
    q, _ = np.linalg.qr(np.random.default_rng(3).normal(size=(3, 3)))
    for rot in (np.eye(3), q * np.sign(np.linalg.det(q))):
        m = up_axis(n @ rot.T, w, switch=0.05, tiny=1e-9)
        np.testing.assert_allclose(m, _plain(n @ rot.T, w), atol=1e-12)


def test_a_closed_surface_has_no_up():
    v, t, _ = sphere(5.0)
    n, w = _triangle_normals(v, t)
    assert up_axis(n, w, switch=0.05, tiny=1e-6 * w.sum()) is None
