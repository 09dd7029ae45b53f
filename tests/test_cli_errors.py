"""Every bad input to ``ffc classify`` / ``ffc train``: exit 2, one line ``error: ...`` naming the file,
no traceback, no output file left, the input untouched. Real subprocesses, real files."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

FFC = [sys.executable, "-m", "ffc_cad"]


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([*FFC, *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def part(tmp_path_factory) -> Path:
    """A plate with a boss; its map names the boss faces (faces above the plate top)."""
    from build123d import Align, Box, Cylinder, Pos, export_step

    from ffc_cad.cad.reader import load_part
    from ffc_cad.featuremap import make_feature_map, save_feature_map

    d = tmp_path_factory.mktemp("cli")
    solid = Box(80, 60, 10) + Pos(0, 0, 5) * Cylinder(9, 18, align=(Align.CENTER, Align.CENTER, Align.MIN))
    step = d / "plate.step"
    export_step(solid, str(step))
    cad = load_part(step)
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    boss = []
    tiny = []
    for i, f in enumerate(cad.faces, start=1):
        g = GProp_GProps()
        BRepGProp.SurfaceProperties_s(f, g)
        if g.CentreOfMass().Z() > 5.5:
            boss.append(i)
    assert boss, "fixture: no boss faces found"
    save_feature_map(make_feature_map("plate.step", [("boss-1", boss, None)]), d / "plate.features.json")
    return step


def assert_clean_error(res: subprocess.CompletedProcess, needle: str, path: object | None = None) -> None:
    assert res.returncode == 2, (res.returncode, res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("error: "), lines[0]
    assert "Traceback" not in res.stderr
    assert needle in lines[0], lines[0]
    if path is not None:
        assert str(path) in lines[0], lines[0]


def write_map(d: Path, features, part: str = "plate.step", name: str = "m.features.json") -> Path:
    p = d / name
    p.write_text(json.dumps({"format": "ffc-features/1", "part": part, "units": "mm", "features": features}))
    return p


def classify_fails(tmp_path: Path, part: Path, fmap: Path, needle: str, path: object | None, *extra: str) -> None:
    report = tmp_path / "out" / "r.json"
    labeled = tmp_path / "out" / "l.step"
    report.parent.mkdir(exist_ok=True)
    before = digest(part) if part.is_file() else None
    res = run("classify", str(part), "--features", str(fmap), "--report", str(report), "--out", str(labeled), *extra)
    assert_clean_error(res, needle, path)
    assert not report.exists() and not labeled.exists()
    assert list(report.parent.iterdir()) == [], "a temporary file was left behind"
    if before is not None:
        assert digest(part) == before, "the input was modified"


def test_missing_part(tmp_path, part):
    missing = tmp_path / "nope.step"
    classify_fails(tmp_path, missing, part.with_name("plate.features.json"), "not found", missing)


def test_empty_part(tmp_path, part):
    empty = tmp_path / "empty.step"
    empty.write_bytes(b"")
    classify_fails(tmp_path, empty, part.with_name("plate.features.json"), "empty", empty)


def test_not_a_step(tmp_path, part):
    bad = tmp_path / "notes.step"
    bad.write_text("this is not a STEP file\n" * 20)
    classify_fails(tmp_path, bad, part.with_name("plate.features.json"), "STEP", bad)


def test_truncated_step(tmp_path, part):
    bad = tmp_path / "cut.step"
    data = part.read_bytes()
    bad.write_bytes(data[: len(data) // 3])
    classify_fails(tmp_path, bad, part.with_name("plate.features.json"), "", bad)


def test_unsupported_suffix(tmp_path, part):
    bad = tmp_path / "part.iges"
    bad.write_text("x")
    classify_fails(tmp_path, bad, part.with_name("plate.features.json"), "unsupported", bad)


def test_no_solid_and_no_face(tmp_path, part):
    from build123d import Box, export_step

    edge_only = tmp_path / "edge.step"
    export_step(Box(20, 10, 5).edges()[0], str(edge_only))
    fmap = write_map(tmp_path, [{"id": "a", "faces": ["Face1"]}], part="edge.step")
    classify_fails(tmp_path, edge_only, fmap, "neither a solid nor a face", edge_only)


def test_unknown_face(tmp_path, part):
    fmap = write_map(tmp_path, [{"id": "a", "faces": ["Face999"]}])
    classify_fails(tmp_path, part, fmap, "Face999", fmap)


def test_bad_face_name(tmp_path, part):
    fmap = write_map(tmp_path, [{"id": "a", "faces": ["TopFace"]}])
    classify_fails(tmp_path, part, fmap, "bad face name", fmap)


def test_duplicate_face(tmp_path, part):
    fmap = write_map(tmp_path, [{"id": "a", "faces": ["Face1", "Face1"]}])
    classify_fails(tmp_path, part, fmap, "twice", fmap)


def test_face_in_two_features(tmp_path, part):
    fmap = write_map(tmp_path, [{"id": "a", "faces": ["Face1"]}, {"id": "b", "faces": ["Face1", "Face2"]}])
    classify_fails(tmp_path, part, fmap, "two features", fmap)


def test_empty_feature(tmp_path, part):
    fmap = write_map(tmp_path, [{"id": "a", "faces": []}])
    classify_fails(tmp_path, part, fmap, "empty", fmap)


def test_malformed_json(tmp_path, part):
    fmap = tmp_path / "bad.features.json"
    fmap.write_text('{"format": "ffc-features/1", "features": [')
    classify_fails(tmp_path, part, fmap, "malformed JSON", fmap)


def test_foreign_model(tmp_path, part):
    model = tmp_path / "model.npz"
    model.write_text("not a model")
    classify_fails(tmp_path, part, part.with_name("plate.features.json"), "", model, "--model", str(model))


def test_pickled_model_is_refused(tmp_path, part):
    import numpy as np

    model = tmp_path / "evil.npz"
    with zipfile.ZipFile(model, "w") as z:
        z.writestr("model.json", json.dumps({"format": "ffc-model", "schema_version": 1}))
        import io

        buf = io.BytesIO()
        np.save(buf, np.array([{"a": 1}], dtype=object), allow_pickle=True)
        z.writestr("codebook.npy", buf.getvalue())
    classify_fails(tmp_path, part, part.with_name("plate.features.json"), "", model, "--model", str(model))


def test_missing_model(tmp_path, part):
    model = tmp_path / "missing.npz"
    classify_fails(tmp_path, part, part.with_name("plate.features.json"), "", model, "--model", str(model))


def test_unwritable_output(tmp_path, part):
    target = tmp_path / "no-such-folder" / "r.json"
    res = run("classify", str(part), "--features", str(part.with_name("plate.features.json")), "--report", str(target))
    assert_clean_error(res, "does not exist", target)
    assert not target.parent.exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write into read-only folders")
def test_readonly_folder(tmp_path, part):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    res = run("classify", str(part), "--features", str(part.with_name("plate.features.json")), "--report", str(ro / "r.json"))
    assert_clean_error(res, "not writable", ro / "r.json")


def test_output_is_input(tmp_path, part):
    copy = tmp_path / "p.step"
    copy.write_bytes(part.read_bytes())
    res = run("classify", str(copy), "--features", str(part.with_name("plate.features.json")), "--out", str(copy))
    assert_clean_error(res, "input", copy)
    assert digest(copy) == digest(part)


def test_train_on_missing_folder(tmp_path):
    res = run("train", str(tmp_path / "none"), "--out", str(tmp_path / "m.npz"))
    assert_clean_error(res, "not found", tmp_path / "none")
    assert not (tmp_path / "m.npz").exists()


def test_train_on_unlabelled(tmp_path, part):
    d = tmp_path / "ds"
    d.mkdir()
    (d / "plate.step").write_bytes(part.read_bytes())
    (d / "plate.features.json").write_text(part.with_name("plate.features.json").read_text())
    res = run("train", str(d), "--out", str(tmp_path / "m.npz"), "--workers", "1")
    assert_clean_error(res, "no label", d / "plate.features.json")
    assert not (tmp_path / "m.npz").exists()
