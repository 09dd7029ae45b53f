"""Automatic feature extraction (ffc_cad.cad.extract) on handmade and synthetic parts."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import build123d as bd
import numpy as np
import pytest

from ffc_cad.cad.adjacency import CONCAVE, CONVEX, build_face_graph
from ffc_cad.cad.extract import extract_features, extract_with_detail
from ffc_cad.cad.reader import CadPart, face_table, load_part
from ffc_cad.errors import InputError
from ffc_cad.featuremap import load_feature_map

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from extraction import match_features  # noqa: E402 - the benchmark's own matching rule

_MIN = (bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN)
BOSS_XY, BOSS_R = (-45.0, 0.0), 12.0
RIB_X, RIB_Y, RIB_W = (-10.0, 50.0), -15.0, 6.0
DOME_XY, DOME_FOOT_R = (25.0, 28.0), 12.0  # sphere r 15 centred 9 below the top: foot radius 12
FOOT_R = 2.0


def _handmade() -> bd.Part:
    """Plate 160 x 100 x 10 (top at z = 0) with a drilled boss, a rib and a dome; tops and feet filleted."""
    plate = bd.Pos(0, 0, -5) * bd.Box(160, 100, 10)
    boss = bd.Pos(*BOSS_XY, 0) * bd.Cylinder(BOSS_R, 20, align=_MIN)
    rib = bd.Pos(sum(RIB_X) / 2, RIB_Y, 0) * bd.Box(RIB_X[1] - RIB_X[0], RIB_W, 15, align=_MIN)
    dome = (bd.Pos(*DOME_XY, -9) * bd.Sphere(15)) & (bd.Pos(*DOME_XY, -5) * bd.Box(40, 40, 15, align=_MIN))
    part = plate + boss + rib + dome
    part = part.fillet(1.5, [e for e in part.edges() if abs(e.center().Z - 20) < 1e-6])  # boss top
    part = part.fillet(1.0, [e for e in part.edges() if abs(e.center().Z - 15) < 1e-6])  # rib top
    feet = [e for e in part.edges()
            if abs(e.center().Z) < 1e-6 and abs(e.center().X) < 79 and abs(e.center().Y) < 49]
    part = part.fillet(FOOT_R, feet)  # blends at the feet of all three features
    return part - bd.Pos(*BOSS_XY, 0) * bd.Cylinder(5, 100)  # through hole, boss and plate


def _construction_groups(part: CadPart) -> tuple[set[int], dict[str, set[int]]]:
    """Plate faces and each feature's faces, decided from the construction's geometry alone.

    A face is the plate's when its centre lies on one of the plate's six planes; every other face is
    given to the feature whose footprint (grown by the foot fillet) holds its centre.
    """
    plate: set[int] = set()
    groups: dict[str, set[int]] = {"boss": set(), "rib": set(), "dome": set()}
    grow = FOOT_R + 0.5
    for row in face_table(part):
        n = int(row["name"][4:])
        x, y, z = row["centre_mm"]
        on_plate_plane = row["surface"] == "plane" and (
            abs(z) < 1e-6 or abs(z + 10) < 1e-6 or abs(abs(x) - 80) < 1e-6 or abs(abs(y) - 50) < 1e-6)
        if on_plate_plane:
            plate.add(n)
        elif math.dist((x, y), BOSS_XY) < BOSS_R + grow:
            groups["boss"].add(n)
        elif RIB_X[0] - grow < x < RIB_X[1] + grow and abs(y - RIB_Y) < RIB_W / 2 + grow:
            groups["rib"].add(n)
        elif math.dist((x, y), DOME_XY) < DOME_FOOT_R + grow:
            groups["dome"].add(n)
        else:
            raise AssertionError(f"construction: Face{n} at {row['centre_mm']} is on nothing")
    return plate, groups


@pytest.fixture(scope="module")
def handmade() -> CadPart:
    return CadPart.from_shape(_handmade().wrapped)


def test_graph_conventions() -> None:
    box = build_face_graph(CadPart.from_shape(bd.Box(20, 20, 20).wrapped))
    assert (box.kind == CONVEX).all() and len(box.edges) == 12
    boss = bd.Box(40, 40, 10) + bd.Pos(0, 0, 10) * bd.Cylinder(5, 10)
    g = build_face_graph(CadPart.from_shape((boss - bd.Cylinder(2, 100)).wrapped))
    cyl = [i for i, s in enumerate(g.surface) if s == "cylinder"]
    outer = max(cyl, key=lambda i: g.curvature[i, 1])
    hole = min(cyl, key=lambda i: g.curvature[i, 0])
    assert g.curvature[outer, 1] == pytest.approx(0.2, rel=1e-6)  # r 5, convex: positive
    assert g.curvature[hole, 0] == pytest.approx(-0.5, rel=1e-6)  # r 2 hole, concave: negative
    foot = [k for (a, b), k in zip(g.edges, g.kind) if outer in (a, b) and g.surface[a + b - outer] == "plane"
            and g.plane[a + b - outer, 2] > 0.99 and g.plane[a + b - outer, 3] < 5 + 1e-6]
    assert foot == [CONCAVE]


def test_handmade_groups_equal_construction(handmade: CadPart) -> None:
    plate, groups = _construction_groups(handmade)
    assert all(groups.values()) and len(groups["boss"]) >= 5  # wall, top, top round, foot blend, hole
    found = extract_features(handmade)
    assert sorted(tuple(sorted(f.faces)) for f in found) == sorted(tuple(sorted(g)) for g in groups.values())
    assert [f.id for f in found] == [f"feature-{i}" for i in range(1, len(found) + 1)]
    assert all(f.label is None and list(f.faces) == sorted(f.faces) for f in found)


def test_plate_never_in_a_group_and_no_face_twice(handmade: CadPart) -> None:
    plate, _ = _construction_groups(handmade)
    found = extract_features(handmade)
    faces = [n for f in found for n in f.faces]
    assert len(faces) == len(set(faces))
    assert not plate & set(faces)
    assert all(1 <= n <= handmade.n_faces for n in faces)


def test_deterministic(handmade: CadPart, tmp_path: Path) -> None:
    a = extract_features(handmade)
    b = extract_features(CadPart.from_shape(_handmade().wrapped))
    assert a == b
    bd.export_step(_handmade(), str(tmp_path / "hand.step"))
    c = extract_features(load_part(tmp_path / "hand.step"))
    d = extract_features(load_part(tmp_path / "hand.step"))
    assert c == d and len(c) == 3


def test_size_bounds(handmade: CadPart) -> None:
    # the rib is 60 mm long plus its blends: under a 50 mm cap it counts as body, boss and dome stay
    _, groups = _construction_groups(handmade)
    small = extract_with_detail(handmade, max_size_mm=50.0)
    assert sorted(f.faces for f in small.features) == sorted(tuple(sorted(groups[k])) for k in ("boss", "dome"))
    assert small.base[np.array(sorted(groups["rib"])) - 1].all()
    # the dome is 2 x (12 + 2) = 28 mm across: a 30 mm floor drops it
    big = extract_with_detail(handmade, min_size_mm=30.0)
    assert len(big.features) == 2 and [r[2] for r in big.rejected] == ["size"]
    with pytest.raises(InputError):
        extract_features(handmade, min_size_mm=10.0, max_size_mm=5.0)


def test_rib_running_into_a_boss_is_split() -> None:
    # a rib ends against the boss wall: two protrusions meeting along sharp concave edges
    plate = bd.Pos(0, 0, -5) * bd.Box(120, 80, 10)
    boss = bd.Cylinder(10, 20, align=_MIN)
    rib = bd.Pos(27.5, 0, 0) * bd.Box(45, 5, 12, align=_MIN)
    part = CadPart.from_shape((plate + boss + rib).wrapped)
    rows = face_table(part)
    wall = next(int(r["name"][4:]) for r in rows if r["surface"] == "cylinder")
    rib_top = next(int(r["name"][4:]) for r in rows if r["surface"] == "plane" and abs(r["centre_mm"][2] - 12) < 1e-6)
    found = extract_features(part)
    assert len(found) == 2
    assert sum(wall in f.faces for f in found) == 1 and sum(rib_top in f.faces for f in found) == 1
    assert not any(wall in f.faces and rib_top in f.faces for f in found)


def test_plain_block_has_no_feature() -> None:
    # a drilled, pocketed block: the pocket floor and the hole protrude nowhere
    block = bd.Box(60, 40, 20) - bd.Pos(10, 0, 5) * bd.Box(20, 20, 10) - bd.Pos(-15, 0, 0) * bd.Cylinder(4, 8)
    det = extract_with_detail(CadPart.from_shape(block.wrapped))
    assert det.features == []
    assert {r[2] for r in det.rejected} <= {"depression"}


@pytest.mark.slow
def test_synthetic_recall(tmp_path: Path) -> None:
    """Measured on 3 generated parts (seed 5, never used while tuning): recall and precision >= 0.85.

    The benchmark (benchmarks/extraction.py, docs/benchmarks/extraction.md) scores 40 parts of seeds
    11-55; 0.85 allows one miss here.
    """
    from ffc_cad.synth import generate_dataset

    generate_dataset(tmp_path, 3, seed=5)
    n_true = n_found = t_hit = f_hit = 0
    for fm in sorted(tmp_path.glob("part_*.features.json")):
        truth = load_feature_map(fm).features
        found = extract_features(load_part(fm.with_name(fm.name.replace(".features.json", ".step"))))
        th, fh = match_features(truth, found)
        n_true, n_found, t_hit, f_hit = n_true + len(truth), n_found + len(found), t_hit + sum(th), f_hit + sum(fh)
    assert n_true >= 6
    recall, precision = t_hit / n_true, f_hit / max(n_found, 1)
    assert recall >= 0.85, (recall, t_hit, n_true)
    assert precision >= 0.85, (precision, f_hit, n_found)


def test_realparts_run_and_are_sane(realparts_dir: Path) -> None:
    for p in sorted(realparts_dir.glob("*.st*p"))[:3]:
        part = load_part(p)
        det = extract_with_detail(part)
        faces = [n for f in det.features for n in f.faces]
        assert len(faces) == len(set(faces))
        assert not det.base[np.array(faces, dtype=int) - 1].any()
        assert int(det.base.sum()) > 0


def _faces_near_axis(part: CadPart, xy: tuple[float, float], r: float, skip_z: tuple[float, ...]) -> set[int]:
    """Faces whose centre lies within ``r`` of the vertical axis through ``xy``, except planes at ``skip_z``."""
    out = set()
    for row in face_table(part):
        x, y, z = row["centre_mm"]
        if math.dist((x, y), xy) < r and not (row["surface"] == "plane" and min(abs(z - s) for s in skip_z) < 1e-6):
            out.add(int(row["name"][4:]))
    return out


def test_bosses_against_walls_of_a_housing_are_found() -> None:
    # an open box (3 mm walls) with a cored screw boss run into a corner (merged with two walls) and a
    # free cored boss on the floor: neither may take a wall or the floor
    box = bd.Box(100, 80, 40, align=_MIN) - bd.Pos(0, 0, 3) * bd.Box(94, 74, 40, align=_MIN)
    corner, free = (42.0, 32.0), (-20.0, 0.0)
    part = box + bd.Pos(*corner, 0) * bd.Cylinder(6, 36, align=_MIN) + bd.Pos(*free, 0) * bd.Cylinder(5, 20, align=_MIN)
    for xy, z0 in ((corner, 10), (free, 8)):
        part = part - bd.Pos(*xy, z0) * bd.Cylinder(2, 40, align=_MIN)
    cad = CadPart.from_shape(part.wrapped)
    found = {tuple(sorted(f.faces)) for f in extract_features(cad)}
    want_corner = _faces_near_axis(cad, corner, 6.5, skip_z=(0.0, 3.0))
    want_free = _faces_near_axis(cad, free, 5.5, skip_z=(0.0, 3.0))
    assert len(want_corner) >= 4 and len(want_free) == 4  # side(s), top, hole, hole floor
    assert found == {tuple(sorted(want_free)), tuple(sorted(want_corner))}


def test_boss_on_a_pad_keeps_its_foot_blend() -> None:
    # a drilled boss stands on a raised pad with a 2 mm fillet at its foot: the fillet is the boss's
    # (the smaller of the two protrusions it joins), the pad is a feature of its own
    plate = bd.Pos(0, 0, -6) * bd.Box(200, 140, 6, align=_MIN)
    part = plate + bd.Box(80, 60, 8, align=_MIN) + bd.Pos(0, 0, 8) * bd.Cylinder(10, 25, align=_MIN)
    part = part.fillet(2.0, [e for e in part.edges() if abs(e.center().Z - 8) < 1e-6 and e.geom_type == bd.GeomType.CIRCLE])
    cad = CadPart.from_shape((part - bd.Cylinder(4, 100)).wrapped)
    rows = face_table(cad)
    boss = {int(r["name"][4:]) for r in rows if r["surface"] != "plane" or r["centre_mm"][2] > 30}
    pad = {int(r["name"][4:]) for r in rows if r["surface"] == "plane" and (
        abs(r["centre_mm"][2] - 8) < 1e-6 or (abs(r["centre_mm"][2] - 4) < 1e-6))}
    assert len(boss) == 4 and len(pad) == 5  # torus fillet, wall, hole, top / pad top and four sides
    assert sorted(tuple(sorted(f.faces)) for f in extract_features(cad)) == sorted([tuple(sorted(pad)), tuple(sorted(boss))])


def test_extract_cli_writes_an_empty_map_for_a_part_without_features(tmp_path: Path) -> None:
    import json
    import subprocess

    bd.export_step(bd.Box(40, 30, 20) - bd.Cylinder(5, 40), str(tmp_path / "block.step"))
    out = tmp_path / "block.features.json"
    res = subprocess.run([sys.executable, "-m", "ffc_cad", "extract", str(tmp_path / "block.step"), "--out", str(out)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "no protruding features found" in res.stderr
    assert json.loads(out.read_text())["features"] == []


def test_labelled_real_parts_are_found(realparts_dir: Path) -> None:
    """The committed hand-labelled real parts (benchmarks/holdout/realparts): recall >= 0.9 (Jaccard >= 0.5),
    every labelled part gets proposals, no face twice."""
    maps = sorted((Path(__file__).resolve().parents[1] / "benchmarks" / "holdout" / "realparts").glob("*.features.json"))
    assert len(maps) >= 6
    n_true = n_hit = 0
    for fm in maps:
        truth = load_feature_map(fm).features
        found = extract_features(load_part(realparts_dir / Path(load_feature_map(fm).part).name))
        faces = [n for f in found for n in f.faces]
        assert found and len(faces) == len(set(faces)), fm.name
        hit, _ = match_features(truth, found)
        n_true, n_hit = n_true + len(truth), n_hit + sum(hit)
    assert n_hit / n_true >= 0.9, (n_hit, n_true)
