"""PFH: PCL conventions, the plane bin, invariances, connected neighbourhoods and the crack fallback."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ffc_cad.descriptors.analytic import cylinder_shell, plane_grid, sphere
from ffc_cad.descriptors.keypoints import keypoint_options, sample_keypoints
from functools import partial

from ffc_cad.descriptors import fpfh as _fpfh
from ffc_cad.descriptors import pfh as _pfh
from ffc_cad.descriptors.pfh import pair_features
from ffc_cad.params import Params

_P = Params()  # the method's settings come from Params only; tests bind its defaults
pfh_bin_index = partial(_pfh.pfh_bin_index, bins=_P.pfh_bins)
pfh_descriptors = partial(_pfh.pfh_descriptors, radius=_P.pfh_radius_mm, bins=_P.pfh_bins,
                          euclidean_fallback=_P.pfh_euclidean_fallback)
pfh_neighbourhoods = partial(_pfh.pfh_neighbourhoods, radius=_P.pfh_radius_mm,
                             euclidean_fallback=_P.pfh_euclidean_fallback)
fpfh_descriptors = partial(_fpfh.fpfh_descriptors, radius=_P.pfh_radius_mm, bins=_P.pfh_bins,
                           euclidean_fallback=_P.pfh_euclidean_fallback)

PLANE_BIN = (2 * 5 + 2) * 15 + 7


def _rotation(seed: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def test_pcl_frame_signs() -> None:
    a = 1 / np.sqrt(2)
    ps, ns = np.zeros((1, 3)), np.array([[a, 0, a]])
    pt = np.array([[1.0, 0, 0]])
    alpha, phi, theta, valid = pair_features(ps, ns, pt, np.array([[0, 0, 1.0]]))
    assert valid[0]
    # v = normalise(d x u) = (0, -1, 0); w = u x v = (a, 0, -a)
    assert np.allclose([alpha[0], phi[0], theta[0]], [np.pi / 2, np.pi / 4, -np.pi / 4])
    alpha, _, _, _ = pair_features(ps, ns, pt, np.array([[0, a, a]]))
    assert np.isclose(alpha[0], 3 * np.pi / 4)  # v . n_t = -1/sqrt(2)
    _, _, _, valid = pair_features(ps, np.array([[1.0, 0, 0]]), pt, np.array([[1.0, 0, 0]]))
    assert not valid[0]  # d parallel to n_s: skipped like PCL


def test_bin_index_formula() -> None:
    assert pfh_bin_index(np.array([np.pi / 2]), np.array([np.pi / 2]), np.array([0.0]))[0] == PLANE_BIN
    assert pfh_bin_index(np.array([0.0]), np.array([0.0]), np.array([-np.pi]))[0] == 0
    assert pfh_bin_index(np.array([np.pi]), np.array([np.pi]), np.array([np.pi]))[0] == 374


def test_plane_all_mass_in_middle_bin() -> None:
    v, t, n = plane_grid(30, 30, 0.5)
    kp = np.array([0, 29, 435, 450, 899])
    h = pfh_descriptors(v, n, t, kp)
    assert h.shape == (5, 375)
    assert np.allclose(h[:, PLANE_BIN], 1.0) and np.allclose(h.sum(axis=1), 1.0)


def _reference_pfh(v, n, members, bins=(5, 5, 15)) -> np.ndarray:
    """Straight PCL: ordered source choice (strict), angles by pair_features, arccos bins."""
    i, j = np.triu_indices(len(members), 1)
    a, b = members[i], members[j]
    d = v[b] - v[a]
    dist = np.linalg.norm(d, axis=1)
    c1 = np.abs(np.einsum("ij,ij->i", n[a], d)) / dist
    c2 = np.abs(np.einsum("ij,ij->i", n[b], d)) / dist
    swap = np.arccos(c1) > np.arccos(c2)
    s, t = np.where(swap, b, a), np.where(swap, a, b)
    alpha, phi, theta, valid = pair_features(v[s], n[s], v[t], n[t])
    h = np.bincount(pfh_bin_index(alpha, phi, theta, bins=bins)[valid], minlength=int(np.prod(bins))).astype(float)
    return h / h.sum()


def test_matches_reference_on_generic_surface() -> None:
    v, t, n = sphere(6.0, 0.5)
    rng = np.random.default_rng(0)
    n = n + rng.normal(scale=0.05, size=n.shape)  # no exact ties
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    kp = np.array([5, 200, 400])
    off, mem, _ = pfh_neighbourhoods(v, t, kp)
    h = pfh_descriptors(v, n, t, kp)
    for j in range(3):
        assert np.allclose(h[j], _reference_pfh(v, n, mem[off[j]:off[j + 1]]), atol=1e-12)


@pytest.mark.parametrize("shape", ["sphere", "cylinder"])
def test_invariant_to_pose_and_vertex_order(shape: str) -> None:
    v, t, n = sphere(7.0, 0.5) if shape == "sphere" else cylinder_shell(5.0, 12.0, 0.5)
    kp = sample_keypoints(v, 25, **keypoint_options(Params(seed=1)))
    r = 2.4  # not a multiple of the 0.5 mm grid: no vertex sits exactly on the ball's surface
    h = pfh_descriptors(v, n, t, kp, radius=r)
    assert np.allclose(h.sum(axis=1), 1.0)
    rot = _rotation(4)
    h_pose = pfh_descriptors(v @ rot.T + [12.0, -3.0, 40.0], n @ rot.T, t, kp, radius=r)
    perm = np.random.default_rng(5).permutation(len(v))
    inv = np.argsort(perm)  # new index of old vertex i
    h_perm = pfh_descriptors(v[perm], n[perm], inv[t], inv[kp], radius=r)
    assert np.abs(h - h_pose).max() < 1e-12
    assert np.abs(h - h_perm).max() < 1e-12


def _slab(gap: float = 1.5):
    v1, t1, n1 = plane_grid(41, 41, 0.5, z=0.0, up=False)
    v2, t2, n2 = plane_grid(41, 41, 0.5, z=gap, up=True)
    return np.vstack([v1, v2]), np.vstack([t1, t2 + len(v1)]), np.vstack([n1, n2]), len(v1)


def test_thin_slab_neighbourhood_excludes_other_sheet() -> None:
    v, t, n, n_bottom = _slab(1.5)
    centre = n_bottom + 20 * 41 + 20  # middle of the top sheet
    off, mem, fb = pfh_neighbourhoods(v, t, np.array([centre]), radius=2.5)
    assert not fb[0] and centre in mem
    assert np.all(mem >= n_bottom) and len(mem) > 50
    # the plain Euclidean ball would reach the bottom sheet
    assert np.any(np.asarray(cKDTree(v).query_ball_point(v[centre], 2.5)) < n_bottom)
    h = pfh_descriptors(v, n, t, np.array([centre]))
    assert np.isclose(h[0, PLANE_BIN], 1.0)


def _cracked_plane():
    """Two 10 x 20 mm grids side by side sharing the line x = 10 by duplicated, unconnected vertices."""
    v1, t1, n1 = plane_grid(21, 41, 0.5)
    v2, t2, n2 = plane_grid(21, 41, 0.5)
    v2 = v2 + [10.0, 0.0, 0.0]
    return np.vstack([v1, v2]), np.vstack([t1, t2 + len(v1)]), np.vstack([n1, n2]), len(v1)


def test_crack_falls_back_to_euclidean_ball() -> None:
    v, t, n, n_left = _cracked_plane()
    near = 19 * 41 + 20  # x = 9.5 on the left grid, 0.5 mm from the crack
    far = 2 * 41 + 20  # x = 1.0, far from the crack
    kp = np.array([near, far])
    off, mem, fb = pfh_neighbourhoods(v, t, kp, euclidean_fallback=True)
    assert fb.tolist() == [True, False]
    assert np.any(mem[off[0]:off[1]] >= n_left)  # across the crack
    off0, mem0, fb0 = pfh_neighbourhoods(v, t, kp, euclidean_fallback=False)
    assert not fb0.any() and np.all(mem0[off0[0]:off0[1]] < n_left)
    assert len(mem[off[0]:off[1]]) > len(mem0[off0[0]:off0[1]])


def test_slab_edges_are_not_cracks() -> None:
    v, t, n, n_bottom = _slab(1.5)
    corner = n_bottom  # top sheet corner: its boundary is 1.5 mm from the bottom sheet's boundary
    _, _, fb = pfh_neighbourhoods(v, t, np.array([corner, 0]))
    assert not fb.any()


def test_same_sign_tie_votes_half_each_orientation() -> None:
    """|c1| = |c2| with equal signs: both orientations (alpha, phi, theta), (alpha, pi-phi, -theta)."""
    v = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.3, 1.0, 0.2]])
    n = np.array([[0.3, 0.5, 0.8], [0.3, -0.9, 0.2], [0.1, 0.2, 0.9]])
    n[1, 1:] *= np.sqrt((1 - 0.09) / (n[1, 1] ** 2 + n[1, 2] ** 2))
    n[0, 1:] *= np.sqrt((1 - 0.09) / (n[0, 1] ** 2 + n[0, 2] ** 2))
    n[2] /= np.linalg.norm(n[2])
    h = pfh_descriptors(v, n, np.array([[0, 1, 2]]), np.array([0]), radius=3.0)
    ref = np.zeros(375)
    for a, b in [(0, 1), (0, 2), (1, 2)]:
        d = v[b] - v[a]
        c1, c2 = abs(n[a] @ d), abs(n[b] @ d)
        if np.isclose(c1, c2, rtol=0, atol=1e-12):
            orients, w = [(a, b), (b, a)], 0.5
        else:
            orients, w = [(a, b) if c1 >= c2 else (b, a)], 1.0
        for s, t in orients:
            al, ph, th, ok = pair_features(v[[s]], n[[s]], v[[t]], n[[t]])
            ref[pfh_bin_index(al, ph, th)[0]] += w
    assert np.allclose(h[0], ref / ref.sum(), atol=1e-12)
    assert np.count_nonzero(h[0]) == 4  # the tied pair lands in two different bins


def test_fpfh_plane_invariance_and_pcl_weighting() -> None:

    v, t, n = plane_grid(30, 30, 0.5)
    h = fpfh_descriptors(v, n, t, np.array([0, 435]))
    assert np.allclose(h[:, PLANE_BIN], 1.0)

    v, t, n = sphere(6.0, 0.5)
    rng = np.random.default_rng(3)
    n = n + rng.normal(scale=0.05, size=n.shape)  # generic: no ties
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    kp = np.array([7, 300])
    h = fpfh_descriptors(v, n, t, kp, radius=2.4)
    assert h.shape == (2, 375) and np.allclose(h.sum(axis=1), 1.0)
    # reference: SPFH(j) from the pairs (j, m), PCL source choice; weights 1/d^2; own SPFH left out
    off, mem, _ = pfh_neighbourhoods(v, t, kp, radius=2.4)
    for row, p in enumerate(kp):
        ref = np.zeros(375)
        for j in mem[off[row]:off[row + 1]]:
            if j == p:
                continue
            o, m, _ = pfh_neighbourhoods(v, t, np.array([j]), radius=2.4)
            m = m[m != j]
            a, b = np.full(len(m), j), m
            d = v[b] - v[a]
            swap = np.abs(np.einsum("ij,ij->i", n[a], d)) < np.abs(np.einsum("ij,ij->i", n[b], d))
            s_, t_ = np.where(swap, b, a), np.where(swap, a, b)
            al, ph, th, ok = pair_features(v[s_], n[s_], v[t_], n[t_])
            spfh = np.bincount(pfh_bin_index(al, ph, th)[ok], minlength=375).astype(float)
            ref += spfh / spfh.sum() / np.sum((v[j] - v[p]) ** 2)
        assert np.allclose(h[row], ref / ref.sum(), atol=1e-12)
    rot = _rotation(9)
    perm = rng.permutation(len(v))
    inv = np.argsort(perm)
    h2 = fpfh_descriptors((v @ rot.T)[perm], (n @ rot.T)[perm], inv[t], inv[kp], radius=2.4)
    assert np.abs(h - h2).max() < 1e-9


def test_point_cloud_uses_euclidean_balls_and_empty_keypoints() -> None:
    v, t, n = plane_grid(20, 20, 0.5)
    no_tri = np.zeros((0, 3), np.int64)
    off, mem, fb = pfh_neighbourhoods(v, no_tri, np.array([210]))
    assert fb.all() and len(mem) == len(cKDTree(v).query_ball_point(v[210], 2.5))
    assert np.isclose(pfh_descriptors(v, n, no_tri, np.array([210]))[0, PLANE_BIN], 1.0)
    off, mem, fb = pfh_neighbourhoods(v, no_tri, np.array([210]), euclidean_fallback=False)
    assert mem.tolist() == [210] and not pfh_descriptors(v, n, no_tri, np.array([210]), euclidean_fallback=False).any()
    assert pfh_descriptors(v, n, t, np.zeros(0, np.int64)).shape == (0, 375)


@pytest.mark.parametrize("name", ["cylinder", "sphere", "open cylinder"])
def test_analytic_meshes_closed_and_outward(name: str) -> None:
    from ffc_cad.mesh.surface import vertex_normals

    v, t, n = {"cylinder": lambda: cylinder_shell(5.0, 9.0, 0.5), "sphere": lambda: sphere(4.0, 0.5),
               "open cylinder": lambda: cylinder_shell(5.0, 9.0, 0.5, caps=False)}[name]()
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    assert (counts == 2).all() if name != "open cylinder" else set(counts.tolist()) == {1, 2}
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
    assert (np.einsum("ij,ij->i", vertex_normals(v, t), n) > 0.9).all()  # winding matches the normals
