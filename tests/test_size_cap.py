"""Large features: the mesh edge grows so that the vertex count stays at Params.max_vertices, and the
coarser mesh gives statistically the same descriptors (normalised histograms of the same surface)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ffc_cad.mesh.sizing import edge_length_for, expected_vertices
from ffc_cad.params import Params


def test_edge_length_is_the_target_below_the_cap_and_grows_as_sqrt_area_above() -> None:
    p = Params()
    small = p.max_vertices * p.target_edge_mm ** 2 / 1.16 * 0.9
    assert edge_length_for(small, p) == p.target_edge_mm
    big = [edge_length_for(a, p) for a in (1e5, 4e5)]
    assert big[0] > p.target_edge_mm and big[1] == pytest.approx(2 * big[0])
    for a in (1e4, 1e5, 1.2e5):
        assert expected_vertices(a, edge_length_for(a, p)) == pytest.approx(p.max_vertices)


@pytest.fixture(scope="module")
def hollow_boss():
    """A hollow boss 60 mm across on a plate: about 6,000 mm2, 28k vertices at 0.5 mm."""
    from build123d import Align, Box, Cylinder, Pos

    from ffc_cad.cad.reader import part_from_object
    from ffc_cad.cad.tessellate import _face_props
    from ffc_cad.featuremap import Feature

    body = (Box(180, 180, 8, align=(Align.CENTER, Align.CENTER, Align.MAX))
            + Cylinder(30, 20, align=(Align.CENTER, Align.CENTER, Align.MIN)))
    body = body - Pos(0, 0, -8) * Cylinder(15, 28, align=(Align.CENTER, Align.CENTER, Align.MIN))
    part = part_from_object(body)
    faces = tuple(i for i, f in enumerate(part.faces, start=1) if _face_props(f)[1][2] > 1e-6)
    return part, Feature("boss", faces)


def test_capped_mesh_is_statistically_the_same_feature(hollow_boss) -> None:
    from ffc_cad.pipeline import describe_features

    part, feat = hollow_boss
    full, capped = (describe_features(None, [feat], replace(Params(), max_vertices=mv), part=part, workers=1)[0]
                    for mv in (10**6, 8000))
    assert full.mesh_info["edge_mm"] == 0.5 and full.n_vertices > 20000
    assert capped.mesh_info["edge_mm"] > 0.9
    assert 0.85 * 8000 < capped.n_vertices < 1.15 * 8000
    assert len(capped.descriptor.keypoints) == round(capped.n_vertices / 100)
    a, b = full.descriptor, capped.descriptor
    # the same surface sampled 3.5x more coarsely: the normalised histograms agree
    assert np.abs(a.th - b.th).sum() < 0.35
    assert np.abs(a.shape - b.shape).sum() < 0.3
    assert np.abs(a.pfh.mean(axis=0) - b.pfh.mean(axis=0)).sum() < 0.15
    # and a plane (a cap face) has no other PFH than the plane's bin, however coarse
    plane_bin = (2 * 5 + 2) * 15 + 7
    for d in (a, b):
        assert d.pfh.mean(axis=0).argmax() == plane_bin


def test_key_points_are_capped() -> None:
    from ffc_cad.descriptors import describe
    from ffc_cad.mesh.surface import SurfaceMesh

    n = 120
    u, v = np.meshgrid(np.linspace(0, 60, n), np.linspace(0, 60, n))
    pts = np.column_stack([u.ravel(), v.ravel(), np.zeros(n * n)])
    idx = np.arange(n * n).reshape(n, n)
    tri = np.concatenate([np.column_stack([idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel()]),
                          np.column_stack([idx[1:, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel()])])
    mesh = SurfaceMesh(pts, tri, np.tile([0.0, 0.0, 1.0], (n * n, 1)), np.zeros(n * n, np.int64))
    d = describe(mesh, replace(Params(), max_keypoints=50))
    assert len(d.keypoints) == 50  # 14,400 vertices / 100 = 144 without the cap
