"""The casting-engineer block: geometric cases with known answers and invariances (NumPy only)."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest

from ffc_cad.descriptors import casting
from ffc_cad.descriptors.analytic import orient_triangles, plane_grid, revolve
from ffc_cad.params import Params

P = Params()
# the method's settings come from Params only; tests bind its defaults
casting_descriptor = partial(casting.casting_descriptor, max_mm=P.th_max_mm, wall_deg=P.casting_wall_deg,
                             up_switch=P.up_switch)
IDX = {name: i for i, name in enumerate(casting.CASTING_NAMES)}


def _inv(x: float) -> float:
    """Inverse of x / (1 + x)."""
    return x / (1.0 - x)


def _rotation(seed: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


def _boss(radius: float, height: float, core: float = 0.0, draft_deg: float = 0.0, spacing: float = 0.5):
    """A boss standing on z = 0 (no base): outer wall (drafted), top ring or disc, optional core hole."""
    top_r = radius - height * np.tan(np.radians(draft_deg))
    n_side = max(2, int(round(height / spacing)) + 1)
    zs = np.linspace(0.0, height, n_side)
    rs = np.linspace(radius, top_r, n_side)
    side_n = np.tile([np.cos(np.radians(draft_deg)), np.sin(np.radians(draft_deg))], (n_side, 1))
    n_top = max(2, int(round((top_r - core) / spacing)) + 1)
    rt = np.linspace(top_r, core, n_top)[1:]
    r = np.concatenate([rs, rt])
    z = np.concatenate([zs, np.full(len(rt), height)])
    nrm = np.concatenate([side_n, np.tile([0.0, 1.0], (len(rt), 1))])
    if core > 0:
        zc = np.linspace(height, 0.0, n_side)[1:]
        r = np.concatenate([r, np.full(len(zc), core)])
        z = np.concatenate([z, zc])
        nrm = np.concatenate([nrm, np.tile([-1.0, 0.0], (len(zc), 1))])
    return revolve(r, z, spacing, nrm)


def _face(origin, du, dv, nu: int, nv: int, normal):
    g, t, _ = plane_grid(nu, nv, spacing=1.0)
    u, w = g[:, 0] / (nu - 1), g[:, 1] / (nv - 1)
    v = np.asarray(origin, float) + np.outer(u, du) + np.outer(w, dv)
    n = np.tile(np.asarray(normal, float), (len(v), 1))
    return v, t, n


def _rib(length: float, thick: float, height: float, spacing: float = 0.5):
    """A straight rib (box without its base) along x, standing on z = 0: two sides, two ends, top."""
    nl, nt, nh = (max(2, int(round(x / spacing)) + 1) for x in (length, thick, height))
    L, T, H = length, thick, height
    faces = [_face([0, 0, 0], [L, 0, 0], [0, 0, H], nl, nh, [0, -1, 0]),
             _face([0, T, 0], [L, 0, 0], [0, 0, H], nl, nh, [0, 1, 0]),
             _face([0, 0, 0], [0, T, 0], [0, 0, H], nt, nh, [-1, 0, 0]),
             _face([L, 0, 0], [0, T, 0], [0, 0, H], nt, nh, [1, 0, 0]),
             _face([0, 0, H], [L, 0, 0], [0, T, 0], nl, nt, [0, 0, 1])]
    vs, ts, ns, start = [], [], [], 0
    for v, t, n in faces:
        vs.append(v)
        ns.append(n)
        ts.append(t + start)
        start += len(v)
    v, n = np.vstack(vs), np.vstack(ns)
    return v, orient_triangles(v, np.vstack(ts), n), n


def _all(mesh):
    v, t, n = mesh
    return casting_descriptor(v, t, n, np.arange(len(v)))


def test_solid_boss_is_round_with_no_core():
    d = _all(_boss(8.0, 12.0))
    assert d[IDX["roundness"]] < 0.02
    assert d[IDX["core_share"]] == pytest.approx(0.0, abs=1e-9)
    assert d[IDX["core_ratio"]] == 0.0
    assert _inv(d[IDX["height_over_diameter"]]) == pytest.approx(12.0 / 16.0, rel=0.05)
    assert d[IDX["draft"]] == pytest.approx(0.5, abs=0.01)  # no draft
    # rays from the wall cross the boss: its thickness is the diameter
    assert _inv(d[IDX["height_over_thickness"]]) == pytest.approx(12.0 / 16.0, rel=0.1)


def test_cored_boss_core_ratio():
    d = _all(_boss(10.0, 8.0, core=4.0))
    assert d[IDX["core_ratio"]] == pytest.approx(0.4, abs=0.03)
    # core wall area / all wall area = r / (R + r) for equal heights
    assert d[IDX["core_share"]] == pytest.approx(4.0 / 14.0, abs=0.03)
    assert d[IDX["roundness"]] < 0.02
    # the wall is 6 mm thick: the median ray crosses it
    assert _inv(d[IDX["height_over_thickness"]]) == pytest.approx(8.0 / 6.0, rel=0.1)


def test_rib_is_not_round_and_has_its_thickness():
    d = _all(_rib(40.0, 3.0, 12.0))
    assert d[IDX["roundness"]] > 0.3
    assert _inv(d[IDX["height_over_thickness"]]) == pytest.approx(12.0 / 3.0, rel=0.1)
    assert _inv(d[IDX["thickness_over_length"]]) == pytest.approx(3.0 / 40.0, rel=0.15)
    assert d[IDX["thickness_spread"]] < 0.1
    assert d[IDX["wall_fraction"]] == pytest.approx((2 * 40 * 12 + 2 * 3 * 12) / (2 * 40 * 12 + 2 * 3 * 12 + 40 * 3),
                                                    abs=0.03)


@pytest.mark.parametrize("deg", [3.0, 8.0])
def test_draft_angle(deg):
    d = _all(_boss(10.0, 10.0, draft_deg=deg))
    draft = (2 * d[IDX["draft"]] - 1) * 15.0
    assert draft == pytest.approx(deg, abs=0.5)


def test_flat_pad_top_has_no_walls_and_no_hits():
    v, t, n = plane_grid(30, 20)
    d = casting_descriptor(v, t, n, np.arange(len(v)))
    assert d[IDX["wall_fraction"]] == 0.0
    assert d[IDX["ray_hit_share"]] == 0.0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_invariant_to_rotation_translation_and_order(seed):
    for mesh in (_boss(7.0, 9.0, core=3.0, draft_deg=2.0), _rib(30.0, 4.0, 10.0)):
        v, t, n = mesh
        src = np.arange(0, len(v), 7)
        ref = casting_descriptor(v, t, n, src)
        rot = _rotation(seed)
        shift = np.random.default_rng(seed).normal(size=3) * 100
        perm = np.random.default_rng(seed + 10).permutation(len(v))
        inv = np.argsort(perm)  # new index of each old vertex
        v2, n2 = (v @ rot.T + shift)[perm], (n @ rot.T)[perm]
        t2 = inv[t][np.random.default_rng(seed).permutation(len(t))]
        got = casting_descriptor(v2, t2, n2, inv[src][::-1])
        np.testing.assert_allclose(got, ref, atol=1e-6)


def test_values_in_unit_range_and_shape():
    d = _all(_boss(5.0, 20.0, core=2.0, draft_deg=5.0))
    assert d.shape == (casting.N_CASTING,)
    assert np.all((d >= 0) & (d <= 1))


def test_bad_input():
    v, t, n = plane_grid(5, 5)
    with pytest.raises(ValueError):
        casting_descriptor(v[:, :2], t, n, np.arange(3))
    with pytest.raises(ValueError):
        casting_descriptor(v, t, n, np.array([], dtype=np.int64))
    with pytest.raises(ValueError):
        casting_descriptor(v, t, n, np.array([len(v)]))


def test_describe_carries_the_block_of_its_mesh_and_key_points():
    from ffc_cad.descriptors import describe
    from ffc_cad.mesh.surface import SurfaceMesh

    v, t, n = _boss(6.0, 8.0, core=2.0)
    d = describe(SurfaceMesh(v, t, n, np.zeros(len(v), np.int64)), P)
    assert d.casting.shape == (casting.N_CASTING,) and "casting" in d.timings
    np.testing.assert_array_equal(d.casting, casting_descriptor(v, t, n, d.keypoints))
    assert d.casting[IDX["core_ratio"]] == pytest.approx(2.0 / 6.0, abs=0.05)


def _cut_sector(mesh, keep_deg: float):
    """The part of a mesh of revolution about z within +-keep_deg / 2 of the +x direction."""
    v, t, n = mesh
    ang = np.degrees(np.abs(np.arctan2(v[:, 1], v[:, 0])))
    keep = (ang <= keep_deg / 2) | (np.hypot(v[:, 0], v[:, 1]) < 1e-9)
    tri = t[keep[t].all(axis=1)]
    used = np.unique(tri)
    new = np.full(len(v), -1)
    new[used] = np.arange(len(used))
    return v[used], new[tri], n[used]


@pytest.mark.parametrize("keep_deg", [240.0, 180.0])
def test_boss_merged_into_a_wall_keeps_its_axis_with_up_switch(keep_deg):
    """A cored boss of which the wall it stands against holds a third or half: only part of its outer
    and core cylinders is left, whose normals do not cancel; with ``up_switch`` 0.05 the block still
    sees a round, undrafted boss with its core ratio."""
    full = _all(_boss(10.0, 14.0, core=4.0))
    v, t, n = _cut_sector(_boss(10.0, 14.0, core=4.0), keep_deg)
    d = casting.casting_descriptor(v, t, n, np.arange(len(v)), max_mm=P.th_max_mm, wall_deg=P.casting_wall_deg,
                                   up_switch=0.05)
    # the shipped default keeps the plain normal sum, which leans towards the open side
    assert _all((v, t, n))[IDX["roundness"]] > 0.1
    assert d[IDX["roundness"]] < 0.05
    assert d[IDX["draft"]] == pytest.approx(0.5, abs=0.02)
    assert d[IDX["core_ratio"]] == pytest.approx(0.4, abs=0.03)
    assert _inv(d[IDX["height_over_diameter"]]) == pytest.approx(_inv(full[IDX["height_over_diameter"]]), rel=0.05)


@pytest.mark.parametrize("factor", [2.0, 5.0])
def test_casting_reach_makes_the_ray_values_scale_free(factor):
    """A solid boss 16 mm across and the same boss scaled up: at the default reach (``th_max_mm`` =
    60 mm) the big one's rays find no exit and it reads like a pad's top; with ``casting_reach`` 1 its
    ray values are the small one's (every value of the block is a ratio)."""
    small = _boss(8.0, 12.0, spacing=0.5)
    v, t, n = small[0] * factor, small[1], small[2]  # the same mesh, scaled: only the size differs
    d_small = _all(small)
    near = partial(casting.casting_descriptor, wall_deg=P.casting_wall_deg, up_switch=P.up_switch)
    plain = near(v, t, n, np.arange(len(v)), max_mm=casting.ray_reach_mm(v, P.th_max_mm, 0.0))
    reach = near(v, t, n, np.arange(len(v)), max_mm=casting.ray_reach_mm(v, P.th_max_mm, 1.0))
    ray = [IDX[k] for k in ("ray_hit_share", "height_over_thickness", "thickness_over_length")]
    if 16.0 * factor > P.th_max_mm:
        assert plain[IDX["ray_hit_share"]] < 0.5 * d_small[IDX["ray_hit_share"]]
    np.testing.assert_allclose(reach[ray], d_small[ray], atol=0.02)
    np.testing.assert_allclose(reach[:6], d_small[:6], atol=1e-9)  # the wall values never depended on it


def test_ray_reach_is_the_diameter_and_invariant():
    v, _, _ = _rib(40.0, 3.0, 12.0)
    assert casting.ray_reach_mm(v, 60.0, 0.0) == 60.0
    assert casting.ray_reach_mm(v, 10.0, 0.0) == 10.0
    d = casting.ray_reach_mm(v, 1.0, 1.0)
    far = np.linalg.norm(v[:, None, :] - v[None, ::7, :], axis=2).max()
    assert far <= d <= 2 * far
    rot = v[::-1] @ _rotation(3).T + np.array([5.0, -40.0, 7.0])
    assert casting.ray_reach_mm(rot, 1.0, 1.0) == pytest.approx(d, rel=1e-12)
    assert casting.ray_reach_mm(v, 100.0, 1.0) == 100.0  # never shorter than the histogram's range


def test_long_rays_sampled_sparser_find_the_same_exits(monkeypatch):
    """Beyond ``_MAX_STEPS`` samples a ray is sampled sparser with a grown query ball: the thickness
    of a boss's wall comes out as with a sample every ``tol``."""
    v, t, n = _boss(10.0, 8.0, core=4.0)
    full = _all((v, t, n))
    monkeypatch.setattr(casting, "_MAX_STEPS", 20)
    sparse = _all((v, t, n))
    np.testing.assert_allclose(sparse[6:], full[6:], atol=0.02)
