"""Extraction rules for real castings (issue 10): surface models, thin-wall ribs welded in by rounds,
parts far below the CAD scale."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import build123d as bd
import numpy as np
import pytest

from ffc_cad.cad.adjacency import build_face_graph
from ffc_cad.cad.extract import (ExtractParams, _blend_faces, _thin_walls, extract_features, extract_with_detail,
                                  face_extents)
from ffc_cad.cad.reader import CadPart, face_table, load_part
from ffc_cad.featuremap import load_feature_map

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from extraction import match_features, score_dev_set  # noqa: E402 - the benchmark's own matching rule

_MIN = (bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN)
DEVSET = Path(__file__).resolve().parents[1] / "benchmarks" / "realparts"


def _walls(part: CadPart) -> np.ndarray:
    g = build_face_graph(part)
    p = ExtractParams()
    blend = _blend_faces(g, p.blend_min_curvature, face_extents(g), p.blend_min_turn_deg, p.saddle_convex_ratio)
    return _thin_walls(g, (g.solid >= 0) & ~blend, blend, p)


def _plate_with_boss() -> bd.Part:
    plate = bd.Pos(0, 0, -8) * bd.Box(120, 80, 8, align=_MIN)
    part = plate + bd.Pos(20, 0, 0) * bd.Cylinder(10, 18, align=_MIN)
    feet = [e for e in part.edges() if abs(e.center().Z) < 1e-6 and e.geom_type == bd.GeomType.CIRCLE]
    return part.fillet(2.0, feet) - bd.Pos(20, 0, 0) * bd.Cylinder(4, 100)


def _boss_faces(part: CadPart) -> set[int]:
    return {int(r["name"][4:]) for r in face_table(part)
            if math.dist(r["centre_mm"][:2], (20.0, 0.0)) < 12.5 and r["centre_mm"][2] > -7.9}


def test_surface_model_gets_its_boss(tmp_path: Path) -> None:
    # the same part as an open shell (its underside missing): the sewn shell is the body its faces
    # belong to, so the boss is found as on the solid
    from OCP.BRep import BRep_Builder
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer
    from OCP.TopoDS import TopoDS_Shell

    solid = _plate_with_boss()
    builder, shell = BRep_Builder(), TopoDS_Shell()
    builder.MakeShell(shell)
    for f in solid.faces():
        if not (f.geom_type == bd.GeomType.PLANE and abs(f.center().Z + 8) < 1e-6):
            builder.Add(shell, f.wrapped)
    writer = STEPControl_Writer()
    writer.Transfer(shell, STEPControl_AsIs)
    writer.Write(str(tmp_path / "open.step"))
    part = load_part(tmp_path / "open.step")
    assert part.surface_model and part.n_solids == 0
    assert [tuple(sorted(f.faces)) for f in extract_features(part)] == [tuple(sorted(_boss_faces(part)))]


def test_tiny_part_gives_the_same_features() -> None:
    # a part whose unit was lost (1/40 of its size: 3 mm across) keeps its features: the smallest
    # feature extent scales with a part narrower than small_part_mm
    big = CadPart.from_shape(_plate_with_boss().wrapped)
    tiny = CadPart.from_shape(_plate_with_boss().scale(1 / 40).wrapped)
    want = [tuple(sorted(_boss_faces(big)))]
    assert [tuple(sorted(f.faces)) for f in extract_features(big)] == want
    assert [tuple(sorted(f.faces)) for f in extract_features(tiny)] == want
    assert extract_features(tiny, small_part_mm=1.0) == []  # the plain 3 mm floor drops it


def test_thin_walls_are_ribs_but_housing_walls_are_not() -> None:
    plate = bd.Pos(0, 0, -8) * bd.Box(160, 100, 8, align=_MIN)
    rib = bd.Pos(0, 0, 0) * bd.Box(100, 4, 20, align=_MIN)
    part = plate + rib
    part = part.fillet(1.5, [e for e in part.edges() if abs(e.center().Z) < 1e-6 and abs(e.center().Y) < 3])
    cad = CadPart.from_shape(part.wrapped)
    walls = _walls(cad)
    assert walls.max() == 1
    faces = {i + 1 for i in np.flatnonzero(walls)}
    sides = {int(r["name"][4:]) for r in face_table(cad)
             if r["surface"] == "plane" and abs(abs(r["centre_mm"][1]) - 2) < 1e-6}
    assert len(sides) == 2 and sides <= faces  # both walls, and the top and ends between them
    box = bd.Box(100, 80, 40, align=_MIN) - bd.Pos(0, 0, 3) * bd.Box(94, 74, 40, align=_MIN)
    assert _walls(CadPart.from_shape(box.wrapped)).max() == 0  # a housing wall stands on its floor inside only


def test_webs_of_a_fully_blended_cover_are_found() -> None:
    # OCCT's Top.brep (in the repository): the four webs run tangentially into the flange and the spout,
    # so only the thin-wall rule cuts them out; the funnel between them is body, not a feature
    fm = DEVSET / "OCCT__occ_Top.features.json"
    fmap = load_feature_map(fm)
    part = load_part(fmap.part_path())
    det = extract_with_detail(part)
    ribs = [f for f in fmap.features if f.label == "rib"]
    hit, _ = match_features(ribs, det.features)
    assert len(ribs) == 4 and all(hit)
    cone = [i for i, s in enumerate(det.graph.surface) if s == "cone" and det.graph.area[i] > 800
            and det.graph.geometry[i, 7] > 0]  # the funnel's outer skin, between the webs
    assert len(cone) >= 4 and det.base[cone].all()


@pytest.mark.parametrize("name", ["OCCT__iges_bearing"])
def test_surface_model_bracket_gets_its_ribs_and_bosses(name: str) -> None:
    # an IGES surface model (sewn, 25 free edges): fully blended, every edge tangent
    fmap = load_feature_map(DEVSET / f"{name}.features.json")
    part = load_part(fmap.part_path())
    assert part.surface_model
    found = extract_features(part)
    hit, _ = match_features(fmap.features, found)
    by_label = {lab: [h for f, h in zip(fmap.features, hit) if f.label == lab] for lab in ("rib", "boss")}
    assert all(by_label["rib"]) and sum(by_label["boss"]) >= 3


def test_a_corner_sliver_is_no_feature() -> None:
    # a 4 x 1 x 1 mm lip holds 13 mm2, less than two 3 mm squares: a sliver, not a feature; a 6 x 6 x 3 pad
    # next to it is one
    plate = bd.Pos(0, 0, -8) * bd.Box(120, 80, 8, align=_MIN)
    part = plate + bd.Pos(-20, 0, 0) * bd.Box(4, 1, 1, align=_MIN) + bd.Pos(20, 0, 0) * bd.Box(6, 6, 3, align=_MIN)
    cad = CadPart.from_shape(part.wrapped)
    pad = {int(r["name"][4:]) for r in face_table(cad) if r["centre_mm"][0] > 15 and r["centre_mm"][2] > 0}
    assert len(pad) == 5
    assert [tuple(sorted(f.faces)) for f in extract_features(cad)] == [tuple(sorted(pad))]
    assert len(extract_features(cad, min_area_factor=0.5)) == 2


def _plate() -> bd.Part:
    return bd.Pos(0, 0, -8) * bd.Box(200, 160, 8, align=_MIN)


def _faces_above(part: CadPart, z: float, xy: tuple[float, float], r: float) -> set[int]:
    return {int(row["name"][4:]) for row in face_table(part)
            if row["centre_mm"][2] > z and math.dist(row["centre_mm"][:2], xy) < r}


def test_stepped_pad_is_one_feature_but_a_boss_on_a_pad_is_not() -> None:
    # three low steps stacked (a machining seat): one feature; a tall boss beside it on a pad: two
    part = _plate() + bd.Pos(-50, 0, 0) * bd.Cylinder(30, 4, align=_MIN) + bd.Pos(-50, 0, 4) * bd.Cylinder(20, 3, align=_MIN) \
        + bd.Pos(-50, 0, 7) * bd.Cylinder(11, 2.5, align=_MIN)
    part = part + bd.Pos(50, 0, 0) * bd.Box(60, 60, 5, align=_MIN) + bd.Pos(50, 0, 5) * bd.Cylinder(8, 24, align=_MIN)
    cad = CadPart.from_shape(part.wrapped)
    found = {tuple(sorted(f.faces)) for f in extract_features(cad)}
    steps = _faces_above(cad, 0.1, (-50, 0), 31)
    boss = _faces_above(cad, 5.1, (50, 0), 9)
    pad = _faces_above(cad, 0.1, (50, 0), 45) - boss
    assert len(steps) == 6 and len(boss) == 2 and len(pad) == 5
    assert found == {tuple(sorted(steps)), tuple(sorted(boss)), tuple(sorted(pad))}


def _gusset(r_in: float, length: float, h_in: float, h_out: float, t: float, angle: float) -> bd.Part:
    tri = bd.Polygon((r_in, 0), (r_in + length, 0), (r_in + length, h_out), (r_in, h_in), align=None)
    return bd.Rot(0, 0, angle) * bd.extrude(bd.Plane.XZ * tri, t / 2, both=True)


def test_gusseted_boss_is_one_feature_and_a_rib_into_a_boss_is_not() -> None:
    # a screw boss braced by three triangular webs is one feature; a rib of constant height running
    # into another boss, just as short, stays a feature of its own
    screw = bd.Cylinder(8, 26, align=_MIN) + sum((_gusset(5, 14, 18, 1.5, 3, a) for a in (0, 120, 240)), bd.Part())
    screw = screw - bd.Pos(0, 0, 6) * bd.Cylinder(3, 30, align=_MIN)
    other = bd.Cylinder(8, 26, align=_MIN) + bd.Pos(12, 0, 0) * bd.Box(14, 3, 12, align=_MIN)
    part = _plate() + bd.Pos(-50, 0, 0) * screw + bd.Pos(40, 0, 0) * other
    cad = CadPart.from_shape(part.wrapped)
    found = {tuple(sorted(f.faces)) for f in extract_features(cad)}
    screw_faces = _faces_above(cad, 0.1, (-50, 0), 25)
    rib = {int(r["name"][4:]) for r in face_table(cad) if r["centre_mm"][2] > 0.1 and r["centre_mm"][0] > 48.5}
    boss = _faces_above(cad, 0.1, (40, 0), 30) - rib
    assert len(screw_faces) >= 3 + 3 * 3 and len(rib) == 4 and len(boss) == 2  # side pieces, top, hole; webs
    assert found == {tuple(sorted(screw_faces)), tuple(sorted(rib)), tuple(sorted(boss))}


def test_kinked_rib_is_one_feature() -> None:
    # a zigzag rib fused from three straight stretches (their tops one plane, split by seams): one rib
    pts = [(-60.0, 0.0), (-20.0, 15.0), (20.0, -15.0), (60.0, 0.0)]
    rib = bd.Part()
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        ln = math.hypot(x1 - x0, y1 - y0) + 3
        rib = rib + bd.Pos((x0 + x1) / 2, (y0 + y1) / 2, 0) * bd.Rot(0, 0, math.degrees(math.atan2(y1 - y0, x1 - x0))) \
            * bd.Box(ln, 3, 15, align=_MIN)
    cad = CadPart.from_shape((_plate() + rib).wrapped)
    want = {int(r["name"][4:]) for r in face_table(cad) if r["centre_mm"][2] > 0.1}
    assert [tuple(sorted(f.faces)) for f in extract_features(cad)] == [tuple(sorted(want))]


def test_both_eyes_of_a_link_heavier_than_its_arm_are_bosses() -> None:
    # a forged link: two cored eyes joined by a slender arm holding less area than either eye: both eyes
    # are bosses (not only the first one found)
    eye = bd.Cylinder(10, 10) - bd.Cylinder(5, 12)
    part = bd.Pos(-30, 0, 0) * eye + bd.Pos(30, 0, 0) * eye + bd.Box(44, 4, 4)
    cad = CadPart.from_shape(part.wrapped)
    rows = face_table(cad)
    eyes = [{int(r["name"][4:]) for r in rows if math.dist(r["centre_mm"][:2], (x, 0)) < 10.5 and r["surface"] != "plane"
             or (r["surface"] == "plane" and abs(abs(r["centre_mm"][2]) - 5) < 1e-6 and abs(r["centre_mm"][0] - x) < 11)}
            for x in (-30, 30)]
    assert all(len(e) == 4 for e in eyes)  # side, hole, two annular faces
    want = {tuple(sorted(e)) for e in eyes}
    assert want <= {tuple(sorted(f.faces)) for f in extract_features(cad)}
    # without the rule an eye outweighs the body left without it (the other eye) and is dropped
    assert len(want & {tuple(sorted(f.faces)) for f in extract_features(cad, eye_max_extent_fraction=0.0)}) < 2


def test_stepped_boss_is_one_feature() -> None:
    # a boss of two diameters (the upper step taller than half its width, so no low terrace) with a bore
    # through both: one boss; the same upper step off the axis is a boss on a pad, two features
    def stepped(dx: float) -> CadPart:
        part = _plate() + bd.Cylinder(15, 10, align=_MIN) + bd.Pos(dx, 0, 10) * bd.Cylinder(7, 16, align=_MIN)
        return CadPart.from_shape((part - bd.Pos(dx, 0, 4) * bd.Cylinder(3, 40, align=_MIN)).wrapped)

    cad = stepped(0.0)
    want = _faces_above(cad, 0.1, (0, 0), 16)
    assert [tuple(sorted(f.faces)) for f in extract_features(cad)] == [tuple(sorted(want))]
    assert len(extract_features(stepped(6.0))) == 2


def test_a_boss_on_a_coaxial_collar_keeps_its_own_foot_fillet() -> None:
    # a spout R10 standing on a collar R20 whose side runs on flush into the rounded end of the plate (so
    # the collar is found from its axis among the body's faces, rule 7): the fillet at the spout's foot is
    # on the collar's axis too, but it is the spout's (the narrower protrusion), not the collar's
    plate = bd.Pos(-10, 0, -8) * bd.Box(100, 40, 8, align=_MIN) + bd.Pos(40, 0, -8) * bd.Cylinder(20, 8, align=_MIN)
    part = plate + bd.Pos(40, 0, -8) * bd.Cylinder(20, 12, align=_MIN) + bd.Pos(40, 0, 4) * bd.Cylinder(10, 20, align=_MIN)
    feet = [e for e in part.edges() if e.geom_type == bd.GeomType.CIRCLE and abs(e.center().Z - 4) < 1e-6
            and abs(e.radius - 10) < 1e-6]
    part = part.fillet(2.0, feet) - bd.Pos(40, 0, 0) * bd.Cylinder(5, 100)
    cad = CadPart.from_shape(part.wrapped)
    rows = face_table(cad)

    def faces(surface: str, z_lo: float, z_hi: float, r_max: float) -> set[int]:
        return {int(r["name"][4:]) for r in rows if r["surface"] == surface and z_lo < r["centre_mm"][2] < z_hi
                and math.dist(r["centre_mm"][:2], (40.0, 0.0)) < r_max}

    spout_side, foot = faces("cylinder", 10, 20, 1), faces("torus", 4, 6, 1)
    collar_side = faces("cylinder", -8, 4, 20)
    assert len(spout_side) == len(foot) == len(collar_side) == 1
    groups = [set(f.faces) for f in extract_features(cad)]
    spout = next(g for g in groups if spout_side <= g)
    collar = next(g for g in groups if collar_side <= g)
    assert spout is not collar
    assert foot <= spout and not foot & collar


def test_coaxial_pieces_of_a_turned_body_are_not_proposed() -> None:
    # benchmarks/holdout3's valve body: a pipe whose coaxial pieces the sharp-junction split cut apart.
    # One of them touches the body as well as its coaxial neighbour; joined as steps of one turned
    # piece, they outweigh the base and are dropped as the body they are, so the proposals are the five
    # labelled features, face for face (one false proposal before)
    fmap = load_feature_map(Path(__file__).resolve().parents[1] / "benchmarks" / "holdout3" / "parts" / "h3_000.features.json")
    found = extract_features(load_part(fmap.part_path()))
    assert sorted(tuple(sorted(f.faces)) for f in found) == sorted(tuple(sorted(t.faces)) for t in fmap.features)


def test_hinge_lugs_pierced_by_one_pin_are_one_feature_but_pads_on_both_sides_of_a_wall_are_two() -> None:
    # a hinge on a plate: two lugs and the hub between them, one pin bore along the plate through all
    # three, is one feature; two coaxial pads on the two sides of the plate with one bore through both
    # (and the plate) are two: neither stands on the other, and the bore goes into the body
    lugs = sum((bd.Pos(x, 0, 0) * bd.Box(8, 24, 24, align=_MIN) for x in (-16, 16)), bd.Part())
    hinge = bd.Pos(-50, 0, 0) * (lugs + bd.Pos(0, 0, 14) * bd.Rot(0, 90, 0) * bd.Cylinder(8, 24))
    pin = bd.Pos(-50, 0, 14) * bd.Rot(0, 90, 0) * bd.Cylinder(4, 60)
    pads = bd.Pos(50, 0, 0) * bd.Cylinder(15, 6, align=_MIN) \
        + bd.Pos(50, 0, -8) * bd.Cylinder(12, 5, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MAX))
    cad = CadPart.from_shape((_plate() + hinge + pads - pin - bd.Pos(50, 0, 0) * bd.Cylinder(5, 60)).wrapped)
    rows = face_table(cad)
    hinge_faces = {int(r["name"][4:]) for r in rows if r["centre_mm"][2] > 0.1 and r["centre_mm"][0] < -20}
    top = {int(r["name"][4:]) for r in rows if r["centre_mm"][2] > 0.1 and r["centre_mm"][0] > 20}
    under = {int(r["name"][4:]) for r in rows if r["centre_mm"][2] < -8.1 and r["centre_mm"][0] > 20}
    bore = {int(r["name"][4:]) for r in rows if r["surface"] == "cylinder" and math.dist(r["centre_mm"][:2], (50, 0)) < 1e-3
            and -8 < r["centre_mm"][2] < 0}
    assert len(hinge_faces) == 12 and len(top) == len(under) == 2 and len(bore) == 1
    found = sorted(tuple(sorted(f.faces)) for f in extract_features(cad))
    pad_groups = sorted([tuple(sorted(top)), tuple(sorted(under | bore))])
    assert found == sorted([tuple(sorted(hinge_faces))] + pad_groups) \
        or found == sorted([tuple(sorted(hinge_faces)), tuple(sorted(top | bore)), tuple(sorted(under))])


def test_the_real_development_set_meets_the_recall_goal(realparts_dir: Path) -> None:
    # the goal of the extraction issue, scored as benchmarks/extraction.py scores it: at least 0.90 of
    # the hand-labelled features of benchmarks/realparts found (face Jaccard >= 0.5), every part read
    res = score_dev_set(DEVSET, realparts_dir)
    assert res is not None and not res["missing_parts"] and res["total"]["parts"] >= 12
    assert res["total"]["n_true"] >= 80 and res["total"]["recall"] >= 0.90, res["total"]


def test_a_countersunk_blind_hole_belongs_to_its_boss() -> None:
    # a boss with a countersunk, drilled blind hole: countersink, wall and drill point (met at sharp
    # edges, not tangent ones) are the boss's, down to the point; the plate keeps none of them
    depth, r = 12.0, 3.0
    point = r / math.tan(math.radians(59.0))  # 118 degree drill point
    hole = bd.Pos(0, 0, 18 - depth) * bd.Cylinder(r, depth, align=_MIN) \
        + bd.Pos(0, 0, 18 - depth - point) * bd.Cone(0.0, r, point, align=_MIN) \
        + bd.Pos(0, 0, 16) * bd.Cone(r, r + 2.0, 2.0, align=_MIN)
    part = _plate() + bd.Cylinder(10, 18, align=_MIN) - hole
    cad = CadPart.from_shape(part.wrapped)
    rows = face_table(cad)
    hole_faces = {int(r_["name"][4:]) for r_ in rows if r_["surface"] in ("cylinder", "cone")
                  and math.dist(r_["centre_mm"][:2], (0.0, 0.0)) < 1e-3 and r_["centre_mm"][2] < 18.0}
    boss = _faces_above(cad, 0.1, (0, 0), 11)
    assert len(hole_faces) >= 3 and hole_faces < boss
    assert [tuple(sorted(f.faces)) for f in extract_features(cad)] == [tuple(sorted(boss))]
