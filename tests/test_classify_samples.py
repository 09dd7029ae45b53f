"""``ffc classify`` on the bundled samples with the bundled model: real files, real subprocesses."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

from ffc_cad.cad.labels import read_face_labels
from ffc_cad.classes import colour_for
from ffc_cad.featuremap import load_feature_map, parse_face_name

SAMPLES = sorted((Path(__file__).resolve().parents[1] / "samples").glob("*.features.json"))
TIMINGS = {"tessellate", "keypoints", "pfh", "th", "shape", "casting", "bof", "classify"}


def ffc(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ffc_cad", *args], capture_output=True, text=True, timeout=600)


def test_there_are_samples():
    assert len(SAMPLES) >= 3


@pytest.mark.parametrize("fmap_path", SAMPLES, ids=[p.name.split(".")[0] for p in SAMPLES])
def test_sample_labels_and_write_back(tmp_path, fmap_path):
    fmap = load_feature_map(fmap_path)
    part = fmap.part_path()
    before = hashlib.sha256(part.read_bytes()).hexdigest()
    report_path, step_path = tmp_path / "r.json", tmp_path / "labeled.step"
    res = ffc("classify", str(part), "--features", str(fmap_path), "--report", str(report_path), "--out", str(step_path))
    assert res.returncode == 0, res.stderr
    assert hashlib.sha256(part.read_bytes()).hexdigest() == before, "input modified"

    report = json.loads(report_path.read_text())
    assert report["format"] == "ffc-report/1"
    assert report["model"]["source"] == "bundled"
    got = {f["id"]: f for f in report["features"]}
    expected = {f.id: f.label for f in fmap.features}
    assert {k: v["label"] for k, v in got.items()} == expected
    for f in report["features"]:
        assert set(f["timings_s"]) == TIMINGS
        # votes are class probabilities written with 4 decimals: each may be off by 0.5e-4
        assert 0 < f["confidence"] <= 1 and abs(sum(f["votes"].values()) - 1) <= 0.5e-4 * len(f["votes"]) + 1e-12
        assert f["votes"][f["label"]] == max(f["votes"].values())
        assert f["n_keypoints"] >= 10 and f["n_vertices"] > f["n_keypoints"]
        assert 0.35 < f["mean_edge_mm"] < 0.65  # near the 0.5 mm target
        assert f["id"] in res.stdout and f["label"] in res.stdout  # the table

    # names and colours read back from the labeled STEP, on exactly the features' faces
    attrs = read_face_labels(step_path)
    for feat in fmap.features:
        label = got[feat.id]["label"]
        for n in feat.faces:
            assert attrs[n].name == f"ffc:{label}:{feat.id}"
            assert attrs[n].rgb is not None
            assert all(abs(a - b) < 1 / 255 for a, b in zip(attrs[n].rgb, colour_for(label)))
    labelled = {n for f in fmap.features for n in f.faces}
    assert {n for n, a in attrs.items() if a.name} == labelled


def test_report_to_stdout(tmp_path):
    fmap_path = SAMPLES[0]
    part = load_feature_map(fmap_path).part_path()
    res = ffc("classify", str(part), "--features", str(fmap_path), "--report", "-")
    assert res.returncode == 0, res.stderr
    report = json.loads(res.stdout)  # stdout holds only the JSON; the table goes to stderr
    assert report["format"] == "ffc-report/1" and report["features"]
    assert all(parse_face_name(n) for f in report["features"] for n in f["faces"])


def test_model_command_shows_bundled_model():
    res = ffc("model")
    assert res.returncode == 0, res.stderr
    info = json.loads(res.stdout)
    assert {"boss", "rib", "other"} <= set(info["classes"])
    assert info["n_training_features"] >= 100
