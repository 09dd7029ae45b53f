"""``ffc mesh``: rules applied and measured on real written files (samples and a built plate with a
boss and a rib of known geometry), groups and element types of each format, bad input."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pytest

from ffc_cad.cad.femesh.check import Status
from ffc_cad.cad.femesh.features import group_name
from ffc_cad.cad.femesh.rules import load_rules, rules_from_dict
from ffc_cad.errors import InputError

FFC = [sys.executable, "-m", "ffc_cad"]
SAMPLES = Path(__file__).resolve().parents[1] / "samples"
SAMPLE_NAMES = ("bracket", "housing", "lever")


def ffc(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*FFC, *args], capture_output=True, text=True, timeout=600)


def assert_rules_met(check: dict) -> None:
    """Every boss circle step 15 +- 0.5 deg (or reported unmeetable with its steps); every rib convex
    edge spacing <= 3.0 mm; the check passes."""
    assert check["passed"], check
    circles = [r for r in check["rules"] if r["rule"] == "nodes_around_step_deg"]
    ridges = [r for r in check["rules"] if r["rule"] == "ridge_max_spacing_mm"]
    for r in circles:
        if r["status"] == Status.UNMEETABLE.value:
            assert "not a multiple of 15" in r["note"] and "steps of" in r["note"], r
        else:
            assert r["status"] == "ok", r
            assert abs(r["measured"] - 15.0) <= 0.5 and abs(r["min_measured"] - 15.0) <= 0.5, r
            assert r["nodes"] >= 2
    for r in ridges:
        assert r["status"] == "ok" and r["measured"] <= 3.0 + 1e-9, r


@pytest.mark.parametrize("name", SAMPLE_NAMES)
def test_samples_meet_the_rules(name: str, tmp_path: Path) -> None:
    out = tmp_path / f"{name}.inp"
    res = ffc("mesh", str(SAMPLES / f"{name}.step"), "--labels", str(SAMPLES / f"{name}.features.json"),
              "--out", str(out), "--check")
    assert res.returncode == 0, res.stderr + res.stdout
    assert "check: passed" in res.stdout
    check = json.loads((tmp_path / f"{name}.check.json").read_text())
    assert_rules_met(check)
    kinds = {r["rule"] for r in check["rules"]}
    assert kinds == {"nodes_around_step_deg", "ridge_max_spacing_mm"}  # every sample has a boss and a rib
    full = [r for r in check["rules"] if r["rule"] == "nodes_around_step_deg" and r["nodes"] == 24]
    assert full, "a boss rim is a full circle: 24 nodes at 15 degrees"


@pytest.fixture(scope="module")
def plate(tmp_path_factory) -> tuple[Path, Path]:
    """An 80 x 60 x 10 plate, a boss r = 9 at (-20, 0) with a hole r = 4, a 40 x 4 x 12 rib at y = 15."""
    from build123d import Align, Box, Cylinder, Pos, export_step

    from ffc_cad.cad.reader import load_part
    from ffc_cad.featuremap import make_feature_map, save_feature_map

    d = tmp_path_factory.mktemp("femesh")
    up = (Align.CENTER, Align.CENTER, Align.MIN)
    solid = (Box(80, 60, 10) + Pos(-20, 0, 5) * Cylinder(9, 18, align=up) - Pos(-20, 0, 5) * Cylinder(4, 18, align=up)
             + Pos(15, 15, 5) * Box(40, 4, 12, align=up))
    step = d / "plate.step"
    export_step(solid, str(step))
    cad = load_part(step)
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    boss, rib = [], []
    for i, f in enumerate(cad.faces, start=1):
        g = GProp_GProps()
        BRepGProp.SurfaceProperties_s(f, g)
        c = g.CentreOfMass()
        if c.Z() > 5.01:
            (boss if c.X() < -5 else rib).append(i)
    fmap = d / "plate.features.json"
    save_feature_map(make_feature_map("plate.step", [("boss-1", boss, "boss"), ("rib-1", rib, "rib")]), fmap)
    return step, fmap


def _nodes_on_circle(points: np.ndarray, centre, radius: float, z: float) -> np.ndarray:
    p = points[:, :2] - np.asarray(centre, dtype=float)
    on = (np.abs(points[:, 2] - z) < 1e-6) & (np.abs(np.hypot(p[:, 0], p[:, 1]) - radius) < 1e-6)
    return np.sort(np.degrees(np.arctan2(p[on, 1], p[on, 0])) % 360.0)


@pytest.mark.parametrize("volume", [False, True])
def test_known_boss_rings_and_rib_spacing(plate, tmp_path: Path, volume: bool) -> None:
    """Measured here independently of the check: rings of 24 nodes 15 degrees apart on the boss's
    known circles; the rib's top edges (40 mm, convex) with nodes <= 3 mm apart."""
    step, fmap = plate
    out = tmp_path / "plate.inp"
    args = ["mesh", str(step), "--labels", str(fmap), "--out", str(out), "--check"] + (["--volume"] if volume else [])
    res = ffc(*args)
    assert res.returncode == 0, res.stderr + res.stdout
    m = meshio.read(out)
    assert {c.type for c in m.cells} == ({"tetra"} if volume else {"triangle"})
    text = out.read_text()
    assert ("TYPE=C3D4" if volume else "TYPE=S3") in text and "CPS3" not in text
    for radius, z in ((9.0, 23.0), (4.0, 23.0), (9.0, 5.0)):  # top rim, hole rim, foot
        ang = _nodes_on_circle(m.points, (-20, 0), radius, z)
        assert len(ang) == 24, (radius, z, len(ang))
        steps = np.diff(np.append(ang, ang[0] + 360.0))
        assert np.all(np.abs(steps - 15.0) < 1e-6), steps
    top = m.points[(np.abs(m.points[:, 2] - 17.0) < 1e-6) & (np.abs(np.abs(m.points[:, 1] - 15.0) - 2.0) < 1e-6)]
    for side in (13.0, 17.0):
        x = np.sort(top[np.abs(top[:, 1] - side) < 1e-6, 0])
        assert x[0] == pytest.approx(-5.0) and x[-1] == pytest.approx(35.0)
        assert np.diff(x).max() <= 3.0 + 1e-9
    check = json.loads((tmp_path / "plate.check.json").read_text())
    assert_rules_met(check)
    assert {r["feature"] for r in check["rules"]} == {"BOSS_1", "RIB_1"}


def test_groups_in_every_format(plate, tmp_path: Path) -> None:
    step, fmap = plate
    outs = {s: tmp_path / f"plate{s}" for s in (".inp", ".msh", ".vtu")}
    for s, out in outs.items():
        res = ffc("mesh", str(step), "--labels", str(fmap), "--out", str(out))
        assert res.returncode == 0, res.stderr
    text = outs[".inp"].read_text()
    for name in ("BOSS_1", "RIB_1"):
        assert f"*ELSET, ELSET={name}\n" in text and f"*NSET, NSET={name}\n" in text
    assert "*NSET, NSET=PART\n" in text and "ELSET=PART" in text
    inp = meshio.read(outs[".inp"])
    boss_nodes = inp.point_sets["BOSS_1"]
    z = inp.points[boss_nodes, 2]
    assert z.min() >= 5.0 - 1e-9 and z.max() == pytest.approx(23.0)  # the boss's nodes only
    msh = meshio.read(outs[".msh"])
    assert {"BOSS_1", "RIB_1", "PART"} <= set(msh.field_data)
    vtu = meshio.read(outs[".vtu"])
    feature = np.concatenate(vtu.cell_data["feature"])
    assert set(np.unique(feature)) == {-1, 0, 1}
    n_el = sum(len(c.data) for c in vtu.cells)
    assert n_el == sum(len(c.data) for c in inp.cells)


def test_unmeetable_step_is_reported_not_dropped(plate, tmp_path: Path) -> None:
    """A 50-degree step cannot divide a full circle: every boss circle is reported with its steps."""
    step, fmap = plate
    rules = tmp_path / "rules.toml"
    rules.write_text("[boss]\nnodes_around_step_deg = 50\n[rib]\nridge_max_spacing_mm = 3.0\n")
    out = tmp_path / "m.inp"
    res = ffc("mesh", str(step), "--labels", str(fmap), "--out", str(out), "--rules", str(rules), "--check")
    assert res.returncode == 0, res.stderr
    check = json.loads((tmp_path / "m.check.json").read_text())
    circles = [r for r in check["rules"] if r["rule"] == "nodes_around_step_deg"]
    assert len(circles) >= 3 and all(r["status"] == "unmeetable" for r in circles)
    assert all(r["measured"] == pytest.approx(360 / 7, abs=1e-3) for r in circles if r["nodes"] == 7)
    assert "unmeetable: BOSS_1" in res.stdout


def test_any_class_can_have_a_size(plate, tmp_path: Path) -> None:
    """[rib] size_mm = 0.7 makes the rib's elements smaller; the plate stays at the global size."""
    step, fmap = plate
    rules = tmp_path / "rules.toml"
    rules.write_text("[rib]\nsize_mm = 0.7\n")
    out = tmp_path / "m.inp"
    assert ffc("mesh", str(step), "--labels", str(fmap), "--out", str(out), "--rules", str(rules)).returncode == 0
    m = meshio.read(out)
    tri = np.concatenate([c.data for c in m.cells])
    edges = np.linalg.norm(m.points[tri[:, 0]] - m.points[tri[:, 1]], axis=1)
    rib = np.zeros(len(m.points), bool)
    rib[m.point_sets["RIB_1"]] = True
    on_rib = rib[tri].all(axis=1)
    assert np.median(edges[on_rib]) < 0.9 < 1.5 < np.median(edges[~rib[tri].any(axis=1)])


def test_rules_file_validation(tmp_path: Path) -> None:
    r = load_rules()
    assert r.size_mm == 2.0 and r.for_class("boss").nodes_around_step_deg == 15.0
    assert r.for_class("rib").ridge_max_spacing_mm == 3.0 and r.for_class("pad").size_mm is None
    with pytest.raises(InputError, match="unknown key 'nodes_around' in \\[boss\\]"):
        rules_from_dict({"boss": {"nodes_around": 15}})
    with pytest.raises(InputError, match="unknown key 'size' in \\[default\\]"):
        rules_from_dict({"default": {"size": 2}})
    with pytest.raises(InputError, match="must be a number > 0"):
        rules_from_dict({"rib": {"ridge_max_spacing_mm": -1}})
    assert rules_from_dict({"pad": {"size_mm": 1}}).for_class("pad").size_mm == 1.0
    assert group_name("boss", "boss-1") == "BOSS_1" and group_name("other", "dome-1") == "OTHER_dome_1"


def test_bad_input_one_line_exit_2_nothing_written(plate, tmp_path: Path) -> None:
    step, fmap = plate
    bad_rules = tmp_path / "bad.toml"
    bad_rules.write_text("[boss]\nnodes_around_step = 15\n")
    unlabelled = tmp_path / "u.features.json"
    data = json.loads(fmap.read_text())
    data["part"] = str(step)
    for f in data["features"]:
        f.pop("label")
    unlabelled.write_text(json.dumps(data))
    not_toml = tmp_path / "x.toml"
    not_toml.write_text("[boss\n")
    out = tmp_path / "m.inp"
    cases = [
        (["--rules", str(bad_rules)], "unknown key 'nodes_around_step'"),
        (["--rules", str(not_toml)], "not a TOML rules file"),
        (["--labels", str(unlabelled)], "has no label"),
        (["--out", str(tmp_path / "m.stl")], "unsupported mesh type"),
        (["--size", "0"], "--size must be a number > 0"),
    ]
    for extra, needle in cases:
        args = ["mesh", str(step), "--labels", str(fmap), "--out", str(out), "--check", *extra]
        res = ffc(*args)
        assert res.returncode == 2, (extra, res.stderr)
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], (extra, res.stderr)
        assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml", "u.features.json", "x.toml"], extra


def test_api_mesh_part_with_a_report(plate, tmp_path: Path) -> None:
    """``mesh_part`` takes a classification report: the groups carry the predicted labels."""
    import ffc_cad
    from ffc_cad.api import mesh_part

    step, fmap = plate
    report = ffc_cad.classify(step, fmap)
    res = mesh_part(step, report, out=tmp_path / "m.vtu", check=True)
    labels = report.labels()
    assert sorted(res.groups) == sorted([group_name(labels[f], f) for f in labels] + ["PART"])
    assert res.check is not None and res.out.is_file() and res.n_nodes > 1000
    assert math.isfinite(res.seconds["total"])


def test_classify_then_mesh_in_one_run(plate, tmp_path: Path) -> None:
    """``ffc classify --mesh``: the mesh's groups carry the predicted labels of the report."""
    step, fmap = plate
    report, out = tmp_path / "r.json", tmp_path / "m.inp"
    res = ffc("classify", str(step), "--features", str(fmap), "--report", str(report), "--mesh", str(out))
    assert res.returncode == 0, res.stderr
    feats = json.loads(report.read_text())["features"]
    text = out.read_text()
    for f in feats:
        assert f"*NSET, NSET={group_name(f['label'], f['id'])}\n" in text
    assert "TYPE=S3" in text and f"mesh: {out}" in res.stdout
