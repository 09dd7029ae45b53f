"""Key point sampling: count, uniqueness, determinism, uniformity; describe() guards."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ffc_cad.descriptors import describe
from ffc_cad.descriptors.analytic import cylinder_shell, plane_grid, sphere
from ffc_cad.descriptors.keypoints import keypoint_options, n_keypoints_for, sample_keypoints
from ffc_cad.mesh.surface import SurfaceMesh
from ffc_cad.params import Params

OPTS = keypoint_options(Params())


def _mesh(v, t, n) -> SurfaceMesh:
    return SurfaceMesh(v, t, n, np.zeros(len(v), np.int64))


def test_n_keypoints_rounds() -> None:
    p = Params()
    assert n_keypoints_for(0, p) == 0
    assert n_keypoints_for(149, p) == 1
    assert n_keypoints_for(150, p) == 2
    assert n_keypoints_for(20_049, p) == 200
    assert n_keypoints_for(1000, Params(vertices_per_keypoint=50)) == 20


@pytest.mark.parametrize("k", [1, 37, 100])
def test_unique_sorted_count(k: int) -> None:
    v, _, _ = sphere(8.0, 0.5)
    idx = sample_keypoints(v, k, **keypoint_options(Params(seed=3)))
    assert idx.dtype == np.int64 and idx.shape == (k,)
    assert len(np.unique(idx)) == k and np.all(np.diff(idx) > 0)
    assert idx.min() >= 0 and idx.max() < len(v)


def test_all_vertices_when_k_equals_n() -> None:
    v, _, _ = plane_grid(6, 5)
    assert np.array_equal(sample_keypoints(v, len(v), **OPTS), np.arange(len(v)))


def test_deterministic_by_seed() -> None:
    v, _, _ = cylinder_shell(8.0, 20.0, 0.5)
    k = 60
    a, b = sample_keypoints(v, k, **keypoint_options(Params(seed=7))), sample_keypoints(v, k, **keypoint_options(Params(seed=7)))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, sample_keypoints(v, k, **keypoint_options(Params(seed=8))))


def test_roughly_uniform() -> None:
    v, _, _ = plane_grid(81, 81, 0.5)  # 40 x 40 mm
    k = 64
    idx = sample_keypoints(v, k, **keypoint_options(Params(seed=0)))
    d, _ = cKDTree(v[idx]).query(v[idx], k=2)
    spacing = d[:, 1]
    assert spacing.std() / spacing.mean() < 0.3
    # a square grid of 64 points in 40 x 40 mm is 5 mm apart; k-means' hexagonal-ish layout is close
    assert 3.5 < spacing.mean() < 6.5
    cover, _ = cKDTree(v[idx]).query(v)
    assert cover.max() < 6.0


def test_bad_arguments() -> None:
    v, _, _ = plane_grid(4, 4)
    with pytest.raises(ValueError):
        sample_keypoints(v, 0, **OPTS)
    with pytest.raises(ValueError):
        sample_keypoints(v, len(v) + 1, **OPTS)
    with pytest.raises(ValueError):
        sample_keypoints(v[:, :2], 2, **OPTS)


def test_describe_too_small_raises() -> None:
    v, t, n = plane_grid(9, 9)  # 81 vertices < min_vertices
    with pytest.raises(ValueError, match="too small"):
        describe(_mesh(v, t, n), Params())


def test_small_feature_keeps_min_keypoints() -> None:
    v, t, n = plane_grid(20, 20)  # 400 vertices: N_v / 100 = 4, floored up to min_keypoints
    p = Params()
    d = describe(_mesh(v, t, n), p)
    assert len(d.keypoints) == p.min_keypoints == len(np.unique(d.keypoints))


def test_describe_shapes_and_timings() -> None:
    v, t, n = cylinder_shell(6.0, 12.0, 0.5)
    p = Params()
    d = describe(_mesh(v, t, n), p)
    k = n_keypoints_for(len(v), p)
    assert d.keypoints.shape == (k,) and d.keypoint_xyz.shape == (k, 3)
    assert np.allclose(d.keypoint_xyz, v[d.keypoints])
    assert d.pfh.shape == (k, 375) and np.allclose(d.pfh.sum(axis=1), 1.0)
    assert d.th.shape == (50,) and np.isclose(d.th.sum(), 1.0)
    assert set(d.timings) == {"keypoints", "pfh", "th", "shape", "casting"}
    d2 = describe(_mesh(v, t, n), p)
    assert np.array_equal(d.keypoints, d2.keypoints) and np.array_equal(d.pfh, d2.pfh)
    assert np.array_equal(d.th, d2.th)


def test_describe_fpfh_variant() -> None:
    v, t, n = cylinder_shell(6.0, 12.0, 0.5)
    d = describe(_mesh(v, t, n), Params(local_descriptor="fpfh"))
    assert d.pfh.shape[1] == 375 and np.allclose(d.pfh.sum(axis=1), 1.0)
    with pytest.raises(ValueError, match="local_descriptor"):
        describe(_mesh(v, t, n), Params(local_descriptor="shot"))
