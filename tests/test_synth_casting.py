"""Tests of the casting-practice features and bases of the synthetic generator (ffc_cad.synth.casting,
wallboss, the housing family and the concave side of shells): each kind builds a valid solid whose
geometry is what its name says, measured on the built solid, not read back from its parameters."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import build123d as bd
import pytest
from OCP.BRepCheck import BRepCheck_Analyzer

from ffc_cad.synth import Family, FeatureKind, generate_dataset
from ffc_cad.synth import dataset as ds
from ffc_cad.synth.attempt import feature_envelopes, write_part
from ffc_cad.synth.casting import (
    CASTING_BOSS_KINDS,
    CASTING_OTHER_KINDS,
    CASTING_RIB_KINDS,
    build_casting,
    build_wall_boss,
)
from ffc_cad.synth.history import HistoryError
from ffc_cad.synth.labels import check_labels
from ffc_cad.synth.shapes import SiteInfo

ALL = CASTING_BOSS_KINDS + CASTING_RIB_KINDS + CASTING_OTHER_KINDS


def _site(kind: FeatureKind) -> SiteInfo:
    return SiteInfo(space=100.0 if kind is FeatureKind.BOSS_BORE else 45.0, embed=4.0, thickness=10.0)


def _specs(kind: FeatureKind, n: int = 6) -> list:
    out = []
    for seed in range(n):
        spec = build_casting(kind, np.random.default_rng(seed), _site(kind))
        if spec is not None:
            out.append(spec)
    return out


def _above(solid, z: float = 0.0):  # noqa: ANN001, ANN202 - build123d shapes
    import build123d as bd

    return solid & (bd.Pos(0, 0, z) * bd.Box(1000, 1000, 1000, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN)))


@pytest.mark.parametrize("kind", ALL)
def test_every_casting_kind_builds_and_fits(kind: FeatureKind) -> None:
    specs = _specs(kind)
    assert len(specs) >= 3, kind
    for spec in specs:
        assert spec.kind is kind and spec.solid.is_valid and len(spec.solid.solids()) == 1
        assert spec.half_length + spec.radius <= _site(kind).space + 1e-6, spec.params
        bb = spec.solid.bounding_box()
        # the footprint capsule (half_length along x, radius) holds the whole solid in plan view
        assert max(abs(bb.min.X), abs(bb.max.X)) <= spec.half_length + spec.radius + 1e-3
        assert bb.min.Z == pytest.approx(-4.0, abs=1e-3)  # buried to -embed


def test_cored_boss_is_hollow_by_its_ratio() -> None:
    for spec in _specs(FeatureKind.BOSS_CORED):
        bb = _above(spec.solid, 0.5).bounding_box()
        outer = (bb.max.X - bb.min.X) / 2
        full = math.pi * outer ** 2 * (bb.max.Z - bb.min.Z)  # the undrafted, uncored envelope
        got = _above(spec.solid, 0.5).volume
        if spec.through_hole is not None:  # the core is cut after fusing: take it out here
            got = (_above(spec.solid, 0.5) - spec.through_hole).volume
        assert got < 0.75 * full, spec.params  # a core of >= 0.55 of the diameter removes >= 30 %


def test_gusseted_boss_reaches_beyond_its_barrel() -> None:
    for spec in _specs(FeatureKind.BOSS_GUSSETED):
        top = spec.solid.bounding_box().max.Z
        near_top = _above(spec.solid, top - 0.5).bounding_box()
        foot = _above(spec.solid, 0.0).bounding_box()
        # the webs spread the foot well beyond the barrel seen near the top
        assert (foot.max.X - foot.min.X) + (foot.max.Y - foot.min.Y) > 1.3 * (
            (near_top.max.X - near_top.min.X) + (near_top.max.Y - near_top.min.Y)), spec.params


def test_slot_boss_is_elongated() -> None:
    for spec in _specs(FeatureKind.BOSS_SLOT):
        bb = _above(spec.solid, 0.0).bounding_box()
        assert (bb.max.X - bb.min.X) >= 1.45 * (bb.max.Y - bb.min.Y), spec.params


def test_bore_is_large() -> None:
    for spec in _specs(FeatureKind.BOSS_BORE):
        tool = spec.through_hole if spec.through_hole is not None else None
        body = _above(spec.solid, 0.5)
        if tool is not None:
            body = body - tool
        # a horizontal section through the middle: the bore (inner loop) is 50-150 mm across
        h = spec.solid.bounding_box().max.Z
        import build123d as bd

        sec = body & (bd.Pos(0, 0, 0.5 * h) * bd.Box(1000, 1000, 0.2))
        inner = min((w for f in sec.faces() for w in f.inner_wires()), key=lambda w: w.length, default=None)
        assert inner is not None, spec.params
        diameter = inner.length / math.pi
        assert 49.0 <= diameter <= 151.0, (diameter, spec.params)


def test_pattern_boss_has_several_holes() -> None:
    for spec in _specs(FeatureKind.BOSS_PATTERN):
        import build123d as bd

        h = spec.solid.bounding_box().max.Z
        sec = spec.solid & (bd.Pos(0, 0, h - 0.3) * bd.Box(1000, 1000, 0.1))
        holes = sum(len(f.inner_wires()) for f in sec.faces())
        assert holes >= 2, spec.params


def _side_draft_deg(solid) -> float:  # noqa: ANN001
    """Largest draft (deg from vertical) of the planar side faces above the foot."""
    worst = 0.0
    for f in _above(solid, 0.0).faces():
        try:
            n = f.normal_at()
        except Exception:  # noqa: BLE001
            continue
        if abs(n.Z) < 0.5:  # a side wall
            worst = max(worst, math.degrees(math.asin(min(1.0, abs(n.Z)))))
    return worst


def test_drafted_ribs_reach_large_drafts_and_stay_thin_on_top() -> None:
    drafts = []
    for seed in range(24):
        spec = build_casting(FeatureKind.RIB_DRAFTED, np.random.default_rng(seed), _site(FeatureKind.RIB_DRAFTED))
        if spec is None:
            continue
        d = _side_draft_deg(spec.solid)
        assert d <= 8.0 + 1e-6
        assert d == pytest.approx(spec.params["draft_deg"], abs=0.05)
        bb = _above(spec.solid, 0.0).bounding_box()
        assert bb.max.X - bb.min.X > 2.5 * (bb.max.Y - bb.min.Y)  # long, not a pad
        drafts.append(d)
    assert max(drafts) > 5.0 and len(drafts) >= 12


@pytest.mark.parametrize("kind,bars", [(FeatureKind.RIB_CROSS, 2), (FeatureKind.RIB_TEE, 2), (FeatureKind.RIB_NETWORK, 3)])
def test_joined_ribs_are_one_solid_of_several_bars(kind: FeatureKind, bars: int) -> None:
    import build123d as bd

    for spec in _specs(kind):
        # a thin section just above the foot: one connected region (the ribs meet), with several arms
        sec = spec.solid & (bd.Pos(0, 0, 0.5) * bd.Box(1000, 1000, 0.2))
        assert len(sec.solids()) == 1
        assert len(sec.faces()[0].outer_wire().edges()) >= 4 * bars - 2 or spec.params["bars"] >= bars


def test_stepped_pad_has_stacked_levels_and_glyph_is_low() -> None:
    for spec in _specs(FeatureKind.OTHER_STEPPED):
        ups = {round(f.center().Z, 3) for f in _above(spec.solid, 0.0).faces()
               if abs(f.normal_at().Z - 1.0) < 1e-6 if f.geom_type.name == "PLANE"}
        assert len(ups) >= 2, spec.params  # one flat top per step
        bb = _above(spec.solid, 0.0).bounding_box()
        assert bb.max.Z < 0.6 * max(bb.max.X - bb.min.X, bb.max.Y - bb.min.Y)
    for spec in _specs(FeatureKind.OTHER_GLYPH):
        bb = _above(spec.solid, 0.0).bounding_box()
        assert bb.max.Z <= 3.0 + 1e-6 and max(bb.max.X - bb.min.X, bb.max.Y - bb.min.Y) >= 3 * bb.max.Z


def _cylinders(shape) -> list[tuple[float, np.ndarray]]:  # noqa: ANN001 - build123d shape
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_Cylinder

    out = []
    for f in shape.faces():
        ad = BRepAdaptor_Surface(f.wrapped)
        if ad.GetType() == GeomAbs_Cylinder:
            c = ad.Cylinder()
            d = c.Axis().Direction()
            out.append((c.Radius(), np.array([d.X(), d.Y(), d.Z()])))
    return out


def test_block_is_a_long_pad_with_drilled_holes_and_no_round_wall() -> None:
    specs = _specs(FeatureKind.OTHER_BLOCK, n=24)
    assert sum(s.params["clevis"] for s in specs) >= 1 and sum(not s.params["clevis"] for s in specs) >= 3
    assert sum(s.params["slope_deg"] > 3 for s in specs) >= 2 and sum(s.params["side_holes"] > 0 for s in specs) >= 2
    assert sum(s.params["tongue"] != 0 for s in specs) >= 2
    for spec in specs:
        above = _above(spec.solid, 0.0)
        bb = above.bounding_box()
        lx, ly = bb.max.X - bb.min.X, bb.max.Y - bb.min.Y
        assert lx >= 1.15 * ly, spec.params  # long along its x axis
        cyl = _cylinders(above)
        # drilled holes: narrow cylinders, square to the (sloped) top, into a long side along y, or the
        # clevis's cross bore along x
        a = math.radians(spec.params["slope_deg"])
        axes = [np.array([math.sin(a), 0.0, math.cos(a)]), np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])]
        holes = [r for r, d in cyl if r < 0.3 * ly and any(abs(d @ ax) > 0.999 for ax in axes)]
        n_side = spec.params["side_holes"]
        assert len(holes) >= 2 or (spec.params["clevis"] and len(holes) >= 1) or (n_side and len(holes) >= n_side), \
            spec.params
        # a pad, not a boss: no wall is a cylinder as wide as the block, but a tongue block's round end
        tongue = spec.params["tongue"]
        assert all(r < 0.4 * ly for r, _ in cyl) or tongue, spec.params
        # plan widths just inside each end, just above the foot: a half disc is narrow there, a square
        # end (corners rounded by at most a quarter of the width) nearly full width
        widths = []
        for x_end, inward in ((bb.min.X, 1.0), (bb.max.X, -1.0)):
            x = x_end + inward * 0.05 * ly
            cut = spec.solid & (bd.Pos(x, 0, 0.3) * bd.Box(0.02, 1000, 0.2))
            cb = cut.bounding_box()
            widths.append(cb.max.Y - cb.min.Y)
        round_end = [wd < 0.6 * ly for wd in widths]
        assert round_end == [tongue == -1, tongue == 1], (widths, ly, spec.params)
        if spec.params["clevis"]:  # the U-slot: the top is two cheeks, so a section below the top is two pieces
            cut = spec.solid & (bd.Pos(0, 0, bb.max.Z - 0.3) * bd.Box(1000, 1000, 0.2))
            assert len(cut.solids()) == 2, spec.params
        if spec.params["slope_deg"] > 0:  # the wedge: full height at -x, the low height at +x
            h, low = spec.params["height"], spec.params["low_height"]
            assert bb.max.Z == pytest.approx(h, abs=0.05), spec.params
            end = above & (bd.Pos(bb.max.X - 0.2, 0, 0) * bd.Box(0.4, 1000, 1000))
            assert end.bounding_box().max.Z < low + 0.5 * (h - low), spec.params


def _part(family: Family, seed: int):  # noqa: ANN202
    for attempt in range(ds.MAX_ATTEMPTS):
        try:
            return ds.make_part(family, seed, 0, None, attempt)
        except HistoryError:
            continue
    pytest.fail(f"{family.value} seed {seed}: every attempt failed")


def test_wall_boss_merges_into_the_wall_without_breaking_through() -> None:
    """Bosses against a housing's inner walls touch the wall (their solid overlaps it) and never reach
    the outside faces of the wall."""
    seen = 0
    for seed in range(40):
        part = _part(Family.HOUSING, seed)
        p = part.base.params
        for f in part.features:
            if f.spec.kind is not FeatureKind.BOSS_WALL:
                continue
            seen += 1
            bb = f.solid.bounding_box()
            ix, iy = p["length"] / 2 - p["wall"], p["width"] / 2 - p["wall"]
            assert max(bb.max.X - ix, -ix - bb.min.X, bb.max.Y - iy, -iy - bb.min.Y) > 0.1  # into a wall
            assert max(bb.max.X, -bb.min.X) < p["length"] / 2 and max(bb.max.Y, -bb.min.Y) < p["width"] / 2
            assert bb.max.Z < p["height"]
        assert BRepCheck_Analyzer(part.labelled.shape).IsValid()
        if seen >= 2:
            break
    assert seen >= 2


def test_wall_boss_builder_respects_the_wall_height() -> None:
    for seed in range(6):
        spec = build_wall_boss(np.random.default_rng(seed), SiteInfo(18.0, 3.0, 8.0, False), 30.0)
        assert spec is not None and spec.solid.bounding_box().max.Z <= 29.0 + 1e-6


def test_shell_inner_side_features_stand_inside() -> None:
    """Features on the concave side of a shell stand towards the axis (inside radius - thickness)."""
    found = 0
    for seed in range(10):
        part = _part(Family.SHELL, seed)
        rad, t = part.base.params["radius"], part.base.params["thickness"]
        for f in part.features:
            if f.surface != "inner":
                continue
            found += 1
            r = [math.hypot(v.X, v.Z) for v in f.solid.vertices()]
            assert min(r) < rad - t - 0.5, f.spec.kind  # stands out towards the axis
            assert max(r) < rad, f.spec.kind  # its buried part never breaks through the outside
        if found >= 2:
            break
    assert found >= 2


def test_housing_parts_pass_the_label_check_and_repeat(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    generate_dataset(a, 2, 11, families=["housing"], isolate=False)
    generate_dataset(b, 2, 11, families=["housing"])
    for name in ("part_0001.step", "part_0002.step", "part_0001.features.json", "manifest.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    import json

    man = json.loads((a / "manifest.json").read_text())
    for i, rec in enumerate(man["records"]):
        built = ds.make_part(rec["family"], 11, i, rec["requested"], rec["attempt"])
        assert check_labels(a / rec["step"], a / rec["features"], feature_envelopes(built)) == [], rec["kinds"]


def test_rib_ending_in_a_boss_touches_it_and_labels_pass(tmp_path: Path) -> None:
    """A rib running out of a boss: the two solids touch (the rib's end is buried in the boss wall), the
    rib stays lower than the boss, and the written labels pass the geometric check."""
    for seed in range(30):
        try:
            built = ds.make_part(Family.PLATE, seed, 0, ["rib", "boss"], 0)
        except HistoryError:
            continue
        specs = [f.spec for f in built.features]
        if not any(s.params.get("ends_in_boss") for s in specs):
            continue
        boss = next(f for f in built.features if f.spec.params.get("rib_joined"))
        rib = next(f for f in built.features if f.spec.params.get("ends_in_boss"))
        assert (boss.solid & rib.solid).volume > 0  # buried in the boss
        assert rib.spec.params["height"] < boss.spec.params["height"]
        write_part(built, tmp_path, "pair")
        assert check_labels(tmp_path / "pair.step", tmp_path / "pair.features.json", feature_envelopes(built)) == []
        return
    pytest.fail("no rib-to-boss pair in 30 seeds")


def test_rib_tying_two_bosses_is_buried_in_both_and_labels_pass(tmp_path: Path) -> None:
    """Two bosses tied by a rib (a hub's web to a corner boss): the rib is buried in both boss walls,
    the bosses stand apart, the rib's top stays below the taller boss's top, and the labels pass."""
    for seed in range(30):
        try:
            built = ds.make_part(Family.PLATE, seed, 0, ["rib", "boss", "boss"], 0)
        except HistoryError:
            continue
        rib = next((f for f in built.features if f.spec.params.get("links_bosses")), None)
        if rib is None:
            continue
        b0, b1 = (f for f in built.features if f.spec.params.get("rib_joined"))
        assert (b0.solid & rib.solid).volume > 0 and (b1.solid & rib.solid).volume > 0
        assert b0.solid.distance(b1.solid) > 2.0  # apart: the rib spans a gap between them
        top = max(b0.solid.bounding_box().max.Z, b1.solid.bounding_box().max.Z)
        assert rib.solid.bounding_box().max.Z < top
        write_part(built, tmp_path, "link")
        assert check_labels(tmp_path / "link.step", tmp_path / "link.features.json", feature_envelopes(built)) == []
        return
    pytest.fail("no rib tying two bosses in 30 seeds")


def test_boss_against_a_rib_merges_into_its_side_and_labels_pass(tmp_path: Path) -> None:
    """A boss standing against a longer rib: the solids overlap, the rib stays one wall running past the
    boss on both sides (the boss does not cut through it), and the written labels pass the check."""
    for seed in range(40):
        try:
            built = ds.make_part(Family.PLATE, seed, 0, ["rib", "boss"], 0)
        except HistoryError:
            continue
        if not any(f.spec.params.get("against_rib") for f in built.features):
            continue
        boss = next(f for f in built.features if f.spec.params.get("against_rib"))
        rib = next(f for f in built.features if f.spec.params.get("carries_boss"))
        assert (boss.solid & rib.solid).volume > 0
        rest = rib.solid - boss.solid
        assert len(rest.solids()) == 1  # not cut in two: the boss sinks into one side only
        assert rest.volume > 0.6 * rib.solid.volume
        # on the surface: the footprints overlap, the boss's hole stays clear of the rib, and the rib runs
        # past the boss by more than the boss radius at both ends
        (bc,), (rc,) = boss.capsules.values(), rib.capsules.values()
        c, p, q = (np.array(v, float) for v in (bc.p, rc.p, rc.q))
        u = (q - p) / np.linalg.norm(q - p)
        d = c - p
        along, across = float(d @ u), abs(float(u[0] * d[1] - u[1] * d[0]))  # 2-D cross product
        t_half = float(rib.spec.params["thickness"]) / 2
        assert t_half + float(boss.spec.params["hole_r"]) < across < bc.radius + t_half
        assert min(along, float(np.linalg.norm(q - p)) - along) > 2 * float(boss.spec.params["b"])
        write_part(built, tmp_path, "pair")
        assert check_labels(tmp_path / "pair.step", tmp_path / "pair.features.json", feature_envelopes(built)) == []
        return
    pytest.fail("no boss-against-rib pair in 40 seeds")


def test_ring_rib_is_an_open_thin_ring() -> None:
    import build123d as bd

    specs = _specs(FeatureKind.RIB_RING)
    assert len(specs) >= 3
    for spec in specs:
        sec = spec.solid & (bd.Pos(0, 0, 0.5) * bd.Box(1000, 1000, 0.2))
        assert len(sec.solids()) == 1  # one connected wall
        pts = np.array([[v.X, v.Y] for v in sec.vertices()] +
                       [[p.X, p.Y] for e in sec.edges() for p in (e.position_at(t) for t in np.linspace(0, 1, 25))])
        rad = np.hypot(pts[:, 0], pts[:, 1])
        # a ring: every point of the section between the inner and outer radius, thin against the radius
        assert rad.max() - rad.min() < 0.5 * rad.mean(), spec.params
        ang = np.sort(np.degrees(np.arctan2(pts[:, 1], pts[:, 0])))
        gap = max(np.diff(ang).max(), 360.0 - (ang[-1] - ang[0]))
        assert 30.0 <= gap <= 170.0, (gap, spec.params)  # open: a C, not a closed ring


def _cylinder_axes(shape) -> list[tuple[float, np.ndarray, np.ndarray]]:  # noqa: ANN001 - build123d shape
    """(radius, unit axis, a point on the axis) of every cylindrical face."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_Cylinder

    out = []
    for f in shape.faces():
        ad = BRepAdaptor_Surface(f.wrapped)
        if ad.GetType() == GeomAbs_Cylinder:
            ax = ad.Cylinder().Axis()
            d, p = ax.Direction(), ax.Location()
            out.append((ad.Cylinder().Radius(), np.array([d.X(), d.Y(), d.Z()]), np.array([p.X(), p.Y(), p.Z()])))
    return out


def _off_axis(p: np.ndarray, q: np.ndarray, d: np.ndarray) -> float:
    """Distance of point ``q`` from the line through ``p`` along unit ``d``."""
    v = q - p
    return float(np.linalg.norm(v - (v @ d) * d))


def test_eye_wall_goes_round_a_pin_bore_that_runs_across_it() -> None:
    specs = _specs(FeatureKind.BOSS_EYE, n=8)
    assert len(specs) >= 6
    assert min(s.params["thickness"] / s.params["eye_r"] for s in specs) < 1.2  # thin lugs ...
    assert max(s.params["thickness"] / s.params["eye_r"] for s in specs) > 1.5  # ... and knuckles
    for spec in specs:
        cyl = [c for c in _cylinder_axes(_above(spec.solid, 0.0)) if abs(c[1][2]) < 1e-6]  # axes along the surface
        bore = min(cyl, key=lambda c: c[0])
        outer = max(cyl, key=lambda c: c[0])
        assert outer[0] > 1.4 * bore[0], spec.params
        # the eye's outer wall is about the bore's own axis
        assert abs(abs(outer[1] @ bore[1]) - 1) < 1e-6 and _off_axis(bore[2], outer[2], bore[1]) < 1e-6, spec.params
        # ... and it is the top of the lug: the lug rises to the axis height plus the eye's radius
        top = spec.solid.bounding_box().max.Z
        assert top == pytest.approx(bore[2][2] + outer[0], abs=1e-3), spec.params
        assert bore[2][2] - bore[0] > 1.0, spec.params  # the bore stays clear of the surface it stands on


def test_lug_is_flat_topped_and_any_bore_runs_across_it() -> None:
    specs = _specs(FeatureKind.OTHER_LUG, n=16)
    bored = [s for s in specs if s.params["bore_r"] > 0]
    assert len(bored) >= 3 and len(specs) - len(bored) >= 2
    ramped = [s for s in specs if s.params["low_height"] < s.params["height"]]
    assert 2 <= len(ramped) < len(specs) - 2
    for spec in specs:
        solid = _above(spec.solid, 0.0)
        bb = solid.bounding_box()
        h, low = spec.params["height"], spec.params["low_height"]
        assert bb.max.Z == pytest.approx(h, abs=1e-3)
        top = max(solid.faces(), key=lambda f: f.normal_at().Z if f.geom_type == bd.GeomType.PLANE else -1)
        # level, or ramped across the width (x) and level along the thickness (y)
        n = top.normal_at()
        assert top.geom_type == bd.GeomType.PLANE and abs(n.Y) < 1e-6, spec.params
        assert (n.Z > 0.999) if low == h else (0.5 < n.Z < 0.9999 and n.X > 0), spec.params
        # no wall goes round anything: the only cylinders are the cross bore, along the surface, below the top
        cyl = _cylinder_axes(solid)
        assert len(cyl) == (1 if spec.params["bore_r"] > 0 else 0), spec.params
        for r, d, p in cyl:
            assert abs(d[2]) < 1e-6 and p[2] + r < low - 1.0, spec.params
        # 1-3 x as long as it is thick: a lug, not a short rib
        lx, ly = bb.max.X - bb.min.X, bb.max.Y - bb.min.Y
        assert 0.9 < lx / ly < 3.0, spec.params


def _walls(solid) -> list:  # noqa: ANN001
    """Planar side faces (normal within 60 deg of horizontal) above the foot."""
    return [f for f in _above(solid, 0.0).faces() if f.geom_type == bd.GeomType.PLANE and abs(f.normal_at().Z) < 0.5]


def test_hexagonal_and_octagonal_prisms_are_bosses_and_fewer_sides_are_pads() -> None:
    from ffc_cad.synth.others import build_other
    from ffc_cad.synth.types import KIND_LABEL, Label

    bosses = _specs(FeatureKind.BOSS_POLYGON, n=8)
    pads = [s for s in (build_other(FeatureKind.OTHER_PRISM, np.random.default_rng(i), _site(FeatureKind.OTHER_PRISM))
                        for i in range(8)) if s is not None]
    assert len(bosses) >= 6 and len(pads) >= 6
    assert KIND_LABEL[FeatureKind.BOSS_POLYGON] is Label.BOSS and KIND_LABEL[FeatureKind.OTHER_PRISM] is Label.OTHER
    # counted on the solid: outer walls above the chamfer (a chamfer ring adds as many faces again)
    for spec in bosses:
        h = spec.solid.bounding_box().max.Z
        section = spec.solid & (bd.Pos(0, 0, 0.5 * h) * bd.Box(1000, 1000, 0.05))
        outer = max(section.faces(), key=lambda f: f.area).outer_wire()
        assert len(outer.edges()) in (6, 8) and all(e.geom_type == bd.GeomType.LINE for e in outer.edges())
    for spec in pads:
        h = spec.solid.bounding_box().max.Z
        section = spec.solid & (bd.Pos(0, 0, 0.5 * h) * bd.Box(1000, 1000, 0.05))
        outer = max(section.faces(), key=lambda f: f.area).outer_wire()
        assert len(outer.edges()) in (3, 4, 5)


def test_some_cored_bosses_have_polygonal_sockets() -> None:
    socketed = [s for s in _specs(FeatureKind.BOSS_CORED, n=16) if s.params["core_sides"]]
    assert len(socketed) >= 2
    for spec in socketed:
        h = spec.params["height"]
        # the core reaches down to at least 0.4 h: a section at 0.55 h cuts the socket below any top round
        section = _above(spec.solid, 0.0) & (bd.Pos(0, 0, 0.55 * h) * bd.Box(1000, 1000, 0.05))
        face = max(section.faces(), key=lambda f: f.area)
        assert len(face.inner_wires()) == 1, spec.params
        inner = face.inner_wires()[0]
        assert len(inner.edges()) == spec.params["core_sides"], spec.params
        assert all(e.geom_type == bd.GeomType.LINE for e in inner.edges())
        # the socket's flats are core_r from the axis
        flats = [abs(bd.Vector(e.center().X, e.center().Y, 0).length) for e in inner.edges()]
        assert max(flats) == pytest.approx(spec.params["core_r"], rel=1e-3)
        assert min(flats) == pytest.approx(spec.params["core_r"], rel=1e-3)


def _vertical_cylinders(solid) -> list[tuple[float, np.ndarray]]:  # noqa: ANN001 - build123d shape
    """(radius, axis point (x, y)) of every cylindrical face whose axis is vertical."""
    return [(r, p[:2]) for r, d, p in _cylinder_axes(solid) if abs(abs(d[2]) - 1) < 1e-9]


@pytest.mark.parametrize("mirror", [False, True])
def test_corner_post_is_a_square_post_with_one_rounded_edge_and_a_pilot_hole(mirror: bool) -> None:
    from ffc_cad.synth.casting import build_corner_post

    seen = 0
    for seed in range(8):
        spec = build_corner_post(np.random.default_rng(seed), SiteInfo(12.0, 2.0, 3.0, False), 40.0, 3.0, mirror)
        if spec is None:
            continue
        seen += 1
        p = spec.params
        sy = -1.0 if mirror else 1.0
        bb = spec.solid.bounding_box()
        # it fills the corner: from inside both walls (sunk by less than their thickness) to its side
        assert bb.min.X == pytest.approx(-p["sunk"]) and 0 < p["sunk"] < 3.0
        assert (bb.max.Y if mirror else -bb.min.Y) == pytest.approx(p["sunk"])
        assert bb.max.X == pytest.approx(p["side"]) and (-bb.min.Y if mirror else bb.max.Y) == pytest.approx(p["side"])
        assert bb.max.Z == pytest.approx(p["height"]) and p["height"] <= 39.0
        cyl = _vertical_cylinders(spec.solid)
        hole = [c for c in cyl if c[0] == pytest.approx(p["hole_r"])]
        edge = [c for c in cyl if c[0] == pytest.approx(p["edge_r"])]
        assert len(hole) == 1 and len(edge) == 1 and len(cyl) == 2, (cyl, p)
        # the rounded edge is the free one, the far corner from the walls
        c = p["side"] - p["edge_r"]
        assert np.allclose(edge[0][1], [c, sy * c], atol=1e-6), (edge, p)
        # the pilot hole is blind, inside the post, down the round's axis when the round is large
        assert np.allclose(hole[0][1], [p["hole_at"], sy * p["hole_at"]], atol=1e-6)
        if p["edge_r"] >= p["side"] / 2:
            assert np.allclose(hole[0][1], edge[0][1], atol=1e-6)
        assert p["hole_depth"] < p["height"] and spec.solid.is_valid
        top = [f for f in spec.solid.faces() if abs(f.center().Z - p["height"]) < 1e-6 and f.geom_type == bd.GeomType.PLANE]
        assert len(top) == 1 and top[0].area < p["side"] ** 2 + 4 * p["side"] * p["sunk"]
    assert seen >= 5


def test_corner_posts_stand_in_housing_corners_and_labels_pass(tmp_path: Path) -> None:
    """In a generated housing the post's solid reaches into both walls of its corner, stays inside the
    box and lower than its walls, and the written part passes the label check."""
    from ffc_cad.synth.assemble import _Layout
    from ffc_cad.synth.bases import make_base
    from ffc_cad.synth.wallboss import place_corner_post

    placed = 0
    for seed in range(6):
        rng = np.random.default_rng(seed)
        base = make_base(Family.HOUSING, rng)
        layout = _Layout(base, rng)
        floor = next(s for s in base.surfaces if s.name == "floor")
        for foot in (w for w in base.walls if len(w.normals) == 2):
            if not place_corner_post(layout, floor, foot, 0.55 * floor.thickness):
                continue
            placed += 1
            f = layout.placed[-1]
            p = base.params
            ix, iy = p["length"] / 2 - p["wall"], p["width"] / 2 - p["wall"]
            bb = f.solid.bounding_box()
            sx, sy = np.sign(foot.p[0]), np.sign(foot.p[1])
            # into both walls, never through them
            reach_x = bb.max.X - ix if sx > 0 else -ix - bb.min.X
            reach_y = bb.max.Y - iy if sy > 0 else -iy - bb.min.Y
            assert 0 < reach_x < p["wall"] and 0 < reach_y < p["wall"], (reach_x, reach_y, p)
            assert bb.max.Z < p["height"]
            assert (base.solid & f.solid).volume > 0
    assert placed >= 4
    import json

    # the first housing among a few seeds that draws a corner post (not every housing does)
    for seed in range(16, 40):
        out = tmp_path / f"set{seed}"
        summary = generate_dataset(out, 1, seed, families=["housing"], isolate=False)
        rec = json.loads((out / "manifest.json").read_text())["records"][0]
        if "boss-post" in rec["kinds"].values():
            break
    else:
        pytest.fail("no housing of seeds 16-39 has a corner post")
    built = ds.make_part(rec["family"], seed, 0, rec["requested"], rec["attempt"])
    assert check_labels(out / rec["step"], out / rec["features"], feature_envelopes(built)) == []
    assert summary is not None


def test_hub_eye_is_a_ring_about_the_hub_bore_proud_of_the_arm(tmp_path: Path) -> None:
    """The eye ring is coaxial with its hub and with the bore through it; a ring wider than the hub stands
    proud of both faces of the arm and swallows the hub's own wall, a narrower one sits on the top face."""
    from ffc_cad.synth.assemble import _Layout
    from ffc_cad.synth.bases import make_base
    from ffc_cad.synth.wallboss import place_hub_eye

    kinds = set()
    for seed in range(10):
        rng = np.random.default_rng(seed)
        base = make_base(Family.LEVER, rng)
        layout = _Layout(base, rng)
        top = base.surfaces[0]
        if not place_hub_eye(layout, top, 0.55 * top.thickness):
            continue
        f = layout.placed[-1]
        p = f.spec.params
        hub = min(base.hubs, key=lambda h: math.dist(h.centre, f.capsules["top"].p))
        assert hub.radius == p["hub_r"] and hub.centre == f.capsules["top"].p
        axis = np.array(hub.centre)
        cyl = _vertical_cylinders(f.solid)
        assert any(r == pytest.approx(p["eye_r"]) and np.allclose(c, axis, atol=1e-6) for r, c in cyl), (cyl, p)
        bore = _vertical_cylinders(f.hole)
        assert any(r == pytest.approx(p["bore_r"]) and np.allclose(c, axis, atol=1e-6) for r, c in bore)
        bb = f.solid.bounding_box()
        assert bb.max.Z == pytest.approx(p["proud_top"]) and p["proud_top"] >= 1.0
        fused = base.solid + f.solid
        hub_wall = [c for c in _vertical_cylinders(fused) if c[0] == pytest.approx(hub.radius)
                    and np.allclose(c[1], axis, atol=1e-6)]
        if p["wide"]:
            assert p["eye_r"] > 1.05 * hub.radius
            assert bb.min.Z == pytest.approx(-hub.thickness - p["proud_bottom"]) and p["proud_bottom"] >= 1.0
            assert not hub_wall  # the arm runs into the ring's wall
        else:
            assert p["eye_r"] < 0.95 * hub.radius and bb.min.Z > -hub.thickness
            assert hub_wall
        hb = f.hole.bounding_box()
        assert hb.min.Z < -hub.thickness and hb.max.Z > p["proud_top"]  # the bore runs through
        kinds.add(p["wide"])
    assert kinds == {True, False}
    import json

    # a written lever with a wide eye ring (the first seed from 2 whose lever draws one) passes the
    # independent label check
    for seed in range(2, 22):
        out = tmp_path / f"set-{seed}"
        generate_dataset(out, 1, seed, families=["lever"], isolate=False)
        rec = json.loads((out / "manifest.json").read_text())["records"][0]
        if "boss-hub" not in rec["kinds"].values():
            continue
        built = ds.make_part(rec["family"], seed, 0, rec["requested"], rec["attempt"])
        if not any(f.spec.kind is FeatureKind.BOSS_HUB and f.spec.params["wide"] for f in built.features):
            continue
        assert check_labels(out / rec["step"], out / rec["features"], feature_envelopes(built)) == []
        break
    else:
        pytest.fail("no lever of seeds 2-21 drew a wide eye ring")


@pytest.mark.parametrize("family,kinds", [(Family.HOUSING, {FeatureKind.BOSS_WALL, FeatureKind.BOSS_POST}),
                                          (Family.LEVER, {FeatureKind.BOSS_HUB})])
def test_bosses_go_to_the_walls_and_hubs_of_a_base_that_has_them(family: Family, kinds: set,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """With ``P_SITE`` at 1 every boss of a housing goes against its walls (or is a corner post) and
    every boss of a lever is an eye on a hub, placed where the base's sites are; at 0 none goes there
    first, so only the ordinary draw (which rarely lands on them) places bosses."""
    from ffc_cad.synth import assemble
    from ffc_cad.synth.bases import make_base
    from ffc_cad.synth.types import Label

    monkeypatch.setattr(assemble, "P_SITE", 1.0)
    placed = 0
    for seed in range(6):
        rng = np.random.default_rng(seed)
        layout = assemble._Layout(make_base(family, rng), rng)
        for _ in range(2):
            if layout.place(Label.BOSS):
                placed += 1
                f = layout.placed[-1]
                assert f.spec.kind in kinds, (seed, f.spec.kind)
                if family is Family.LEVER:  # on a hub: the ring's axis is the hub's
                    hub_uv = {h.centre for h in layout.base.hubs}
                    cap = f.capsules[f.surface]
                    assert tuple(cap.p) in hub_uv
    assert placed >= 6
    monkeypatch.setattr(assemble, "P_SITE", 0.0)
    rng = np.random.default_rng(0)
    layout = assemble._Layout(make_base(family, rng), rng)
    monkeypatch.setattr(assemble._Layout, "_site_boss", lambda self: pytest.fail("site draw at P_SITE 0"))
    layout.place(Label.BOSS)
