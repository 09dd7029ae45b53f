"""One feature that cannot be classified does not sink the part: exit 3, the others labelled and written."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

FFC = [sys.executable, "-m", "ffc_cad"]


def _plate_with_boss_and_speck(d: Path) -> tuple[Path, Path, list[int], list[int]]:
    from build123d import Align, Box, Cylinder, Pos, export_step
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    from ffc_cad.cad.reader import load_part
    from ffc_cad.featuremap import make_feature_map, save_feature_map

    # a boss, and a 1 mm cube whose top face is far too small for key points
    solid = (Box(80, 60, 10) + Pos(0, 0, 5) * Cylinder(9, 18, align=(Align.CENTER, Align.CENTER, Align.MIN))
             + Pos(30, 20, 5.5) * Box(1, 1, 1))
    step = d / "plate.step"
    export_step(solid, str(step))
    boss, speck = [], []
    for i, f in enumerate(load_part(step).faces, start=1):
        g = GProp_GProps()
        BRepGProp.SurfaceProperties_s(f, g)
        c = g.CentreOfMass()
        if c.Z() > 5.5 and abs(c.X()) < 10 and abs(c.Y()) < 10:
            boss.append(i)
        elif abs(c.Z() - 6.0) < 1e-6 and g.Mass() < 2:
            speck.append(i)
    assert boss and len(speck) == 1
    fmap = d / "plate.features.json"
    save_feature_map(make_feature_map("plate.step", [("boss-1", boss, None), ("speck", speck, None)]), fmap)
    return step, fmap, boss, speck


def test_failed_feature_gets_null_label_and_the_others_are_written(tmp_path: Path) -> None:
    from ffc_cad.cad.labels import read_face_labels

    step, fmap, boss, speck = _plate_with_boss_and_speck(tmp_path)
    report, out = tmp_path / "r.json", tmp_path / "labeled.step"
    res = subprocess.run([*FFC, "classify", str(step), "--features", str(fmap), "--report", str(report),
                          "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 3, res.stderr
    assert "Traceback" not in res.stderr
    assert "warning: feature 'speck' not classified" in res.stderr and "too small" in res.stderr
    feats = {f["id"]: f for f in json.loads(report.read_text())["features"]}
    assert feats["boss-1"]["label"] == "boss" and "error" not in feats["boss-1"]
    assert feats["speck"]["label"] is None and "too small for key points" in feats["speck"]["error"]
    labels = read_face_labels(out)
    assert all(labels[n].name == "ffc:boss:boss-1" for n in boss)
    assert all(n not in labels for n in speck)  # left unnamed and uncoloured


def test_unknown_face_is_still_a_bad_input(tmp_path: Path) -> None:
    step, fmap, _, _ = _plate_with_boss_and_speck(tmp_path)
    data = json.loads(fmap.read_text())
    data["features"][0]["faces"].append("Face999")
    fmap.write_text(json.dumps(data))
    report = tmp_path / "r.json"
    res = subprocess.run([*FFC, "classify", str(step), "--features", str(fmap), "--report", str(report)],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 2 and res.stderr.startswith("error: ") and "Face999" in res.stderr
    assert not report.exists()
